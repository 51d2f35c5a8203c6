"""URL routes: participants under /p/, experimenters under /experimenter/, the robot viewer
under /robot/, the admin, and the landing page at /."""
from django.contrib import admin
from django.contrib.auth import views as auth_views
from django.urls import include, path

from study import beacon, views_site

urlpatterns = [
    path("admin/", admin.site.urls),
    path("experimenter/login/", auth_views.LoginView.as_view(), name="login"),
    path("experimenter/logout/", auth_views.LogoutView.as_view(next_page="login"), name="logout"),
    path("experimenter/", include("study.urls_experimenter")),
    path("p/<str:code>/visibility/", beacon.visibility, name="visibility_beacon"),
    path("robot/", include("study.urls_robot")),  # the twin view: it needs the experimenter's studies
    path("robot/", include("robot.urls")),
    path("favicon.ico", views_site.favicon, name="favicon"),
    path("", views_site.landing, name="landing"),
    path("", include("study.urls")),
]
