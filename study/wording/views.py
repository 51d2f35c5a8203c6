"""The experimenter's page for a study's language and wording: ``/experimenter/<study>/wording/``
(behind login, owner-scoped like every experimenter page). Once a participant has started, both
are frozen, as the seed, counts and consent text are: the export states the wording every
participant read (wording.csv), which holds only while it does not change under them."""
from __future__ import annotations

from django.conf import settings
from django.contrib import messages
from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.views.decorators.http import require_http_methods

from study.experimenter.access import owned_study
from study.wording.forms import StudyWordingForm


@login_required
@require_http_methods(["GET", "POST"])
def study_wording(request: HttpRequest, name: str) -> HttpResponse:
    """Show and change the study's language and its own wording of the protocol's strings."""
    study = owned_study(request, name)
    started = study.started_participants().count()  # previews and bots freeze nothing
    form = StudyWordingForm(request.POST or None, study=study, frozen=bool(started))
    if request.method == "POST" and started:
        # Refused (409: the study's state forbids it), the page shown again with the reason.
        messages.error(request, f"Nothing saved: {started} participant(s) of study {study.name} have started, so its "
                                f"language and wording are frozen. Create a new study to change them.")
        return render(request, "study/experimenter/wording.html",
                      {"study": study, "form": StudyWordingForm(study=study, frozen=True), "started": started,
                       "languages": settings.LANGUAGES}, status=409)
    if request.method == "POST" and form.is_valid():
        study.language = form.cleaned_data["language"]
        study.wording = form.cleaned_data["wording"]
        study.full_clean(validate_unique=False)
        study.save(update_fields=["language", "wording"])
        messages.success(request, f"Language {study.get_language_display()} and {len(study.wording)} "
                                  f"wording override(s) saved for study {study.name}.")
        return redirect("experimenter:study_wording", name=study.name)
    return render(request, "study/experimenter/wording.html",
                  {"study": study, "form": form, "started": started, "languages": settings.LANGUAGES},
                  status=400 if form.errors else 200)
