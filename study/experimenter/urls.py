"""Routes of the experimenter's own pages, under /experimenter/ (namespace ``experimenter``,
composed in ``study.urls`` with the online and wording pages)."""
from django.urls import path

from study.experimenter import views

urlpatterns = [
    path("", views.study_list, name="study_list"),
    path("new/", views.study_create, name="study_create"),
    path("<slug:name>/", views.study_detail, name="study_detail"),
    path("<slug:name>/dashboard.json", views.dashboard_json, name="dashboard_json"),
    path("<slug:name>/plots/<slug:kind>.svg", views.dashboard_plot, name="dashboard_plot"),
    path("<slug:name>/participants/", views.participants_create, name="participants_create"),
    path("<slug:name>/links/", views.participant_links, name="participant_links"),
    path("<slug:name>/participant/<str:code>/", views.participant_detail, name="participant_detail"),
    path("<slug:name>/preview/", views.preview, name="preview"),
    path("<slug:name>/test-participants/delete/", views.delete_test_participants, name="delete_test_participants"),
    path("<slug:name>/export.zip", views.export, name="export"),
    path("<slug:name>/robot/test-play/", views.robot_test_play, name="robot_test_play"),
]
