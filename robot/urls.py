"""Routes of the robot layer's pages (the virtual Pepper, the viewer, the twin view)."""
from django.urls import path

from robot import views

app_name = "robot"
urlpatterns = [
    path("virtual/", views.virtual, name="virtual"),
]
