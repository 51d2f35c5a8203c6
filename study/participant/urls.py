"""Routes of the participant's pages, under /p/<code>/ (namespace ``study``, composed in
``study.urls``; the visibility beacon is routed by ``config.urls``)."""
from django.urls import path

from study.participant import play_views, views

urlpatterns = [
    path("p/<str:code>/", views.page, name="participant"),
    path("p/<str:code>/start/", views.start, name="start"),
    path("p/<str:code>/trial/<int:trial>/animation/<int:index>.json", play_views.animation, name="animation"),
    path("p/<str:code>/play/", play_views.play, name="play"),
    path("p/<str:code>/heartbeat/", play_views.heartbeat, name="heartbeat"),
]
