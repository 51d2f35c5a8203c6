"""Routes of a study's language and wording page, under /experimenter/ (namespace
``experimenter``, composed in ``study.urls``)."""
from django.urls import path

from study.wording import views

experimenter_urlpatterns = [
    path("<slug:name>/wording/", views.study_wording, name="study_wording"),
]
