"""Routes of the participant's pages, under /p/<code>/, and the open link /s/<study>/join/ (experimenter pages: study.urls_experimenter)."""
from django.urls import path

from study import views_participant, views_play, views_recruitment

app_name = "study"
urlpatterns = [
    path("p/<str:code>/", views_participant.page, name="participant"),
    path("p/<str:code>/start/", views_participant.start, name="start"),
    path("p/<str:code>/trial/<int:trial>/animation/<int:index>.json", views_play.animation, name="animation"),
    path("p/<str:code>/play/", views_play.play, name="play"),
    path("p/<str:code>/heartbeat/", views_play.heartbeat, name="heartbeat"),
    path("s/<slug:name>/join/", views_recruitment.join, name="join"),
]
