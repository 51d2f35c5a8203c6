"""Routes of the robot layer's pages (the virtual Pepper viewer)."""
from django.urls import path

app_name = "robot"
urlpatterns: list = []
