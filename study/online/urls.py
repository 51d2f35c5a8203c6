"""Routes of the online study: the open link (participants, namespace ``study``) and its settings
page (experimenters, namespace ``experimenter``), composed in ``study.urls``."""
from django.urls import path

from study.online import views

participant_urlpatterns = [
    path("s/<slug:name>/join/", views.join, name="join"),
]
experimenter_urlpatterns = [
    path("<slug:name>/online/", views.online_settings, name="online_settings"),
]
