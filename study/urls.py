"""Routes of the study: participant pages under /p/<code>/, experimenter pages under /experimenter/."""
from django.urls import path

app_name = "study"
urlpatterns: list = []
