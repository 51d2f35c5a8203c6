"""The experimenter's page for a study's online settings (open link, platform, cap, abandonment,
completion, attention checks), behind the login and owner-scoped like every experimenter page."""
from __future__ import annotations

from django.contrib import messages
from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.views.decorators.http import require_http_methods

from study import recruitment
from study.forms_online import OnlineSettingsForm
from study.views_experimenter import owned_study


@login_required
@require_http_methods(["GET", "POST"])
def online_settings(request: HttpRequest, name: str) -> HttpResponse:
    study = owned_study(request, name)
    form = OnlineSettingsForm(request.POST or None, instance=study)
    if request.method == "POST" and form.is_valid():
        form.save()
        messages.success(request, f"Online settings of {study.name} saved.")
        return redirect("experimenter:online_settings", name=study.name)
    return render(request, "study/experimenter/online_settings.html", {
        "study": study, "form": form, "slots": recruitment.slots(study),
        "join_url": request.build_absolute_uri(f"/s/{study.name}/join/"),
    })
