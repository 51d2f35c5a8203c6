"""URL routes: participants under /p/, experimenters under /experimenter/, the robot viewer
under /robot/, and the admin."""
from django.contrib import admin
from django.urls import include, path

urlpatterns = [
    path("admin/", admin.site.urls),
    path("robot/", include("robot.urls")),
    path("", include("study.urls")),
]
