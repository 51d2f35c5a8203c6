"""URL routes: participants under /p/, experimenters under /experimenter/, the robot viewer
under /robot/, the admin, and the landing page at /."""
from django.contrib import admin
from django.contrib.auth import views as auth_views
from django.urls import include, path

from study import site, urls as study_urls
from study.experimenter.accounts import LoginView
from study.participant import beacon

urlpatterns = [
    path("admin/", admin.site.urls),
    path("experimenter/login/", LoginView.as_view(), name="login"),
    path("experimenter/logout/", auth_views.LogoutView.as_view(next_page="login"), name="logout"),
    path("experimenter/", include(study_urls.experimenter_urls)),
    path("p/<str:code>/visibility/", beacon.visibility, name="visibility_beacon"),
    path("robot/", include("study.lab.urls")),  # the twin view: it needs the experimenter's studies
    path("robot/", include("robot.urls")),
    path("favicon.ico", site.favicon, name="favicon"),
    path("", site.landing, name="landing"),
    path("", include(study_urls.participant_urls)),
]
