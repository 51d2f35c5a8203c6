"""Routes of the study's robot pages, under /robot/ beside the robot layer's (namespace ``lab_robot``)."""
from django.urls import path

from study import views_robot

app_name = "lab_robot"
urlpatterns = [
    path("twin/", views_robot.twin, name="twin"),
    path("twin/state.json", views_robot.twin_state, name="twin_state"),
]
