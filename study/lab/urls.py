"""Routes of the study's robot pages, under /robot/ beside the robot layer's (namespace ``lab_robot``)."""
from django.urls import path

from study.lab import views

app_name = "lab_robot"
urlpatterns = [
    path("twin/", views.twin, name="twin"),
    path("twin/state.json", views.twin_state, name="twin_state"),
]
