"""Routes of the robot layer's pages (the virtual Pepper, the viewer); the twin view, which needs
studies, is routed by ``study.lab.urls``."""
from django.urls import path

from robot import views

app_name = "robot"
urlpatterns = [
    path("virtual/", views.virtual, name="virtual"),
    path("viewer/", views.viewer, name="viewer"),
    path("animations/<str:animation_id>.json", views.animation_json, name="animation_json"),
]
