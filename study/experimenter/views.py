"""The experimenter's pages, behind Django's login: studies, participant links, the live
dashboard, data-quality flags and exclusions, the export zip and the robot's test play.

Owner scoping: every view finds the study among ``request.user``'s own (``owned_study``), so
another experimenter's study is a 404, the same as one that does not exist.
"""
from __future__ import annotations

from django.conf import settings
from django.contrib import messages
from django.contrib.auth.decorators import login_required
from django.db import transaction
from django.http import Http404, HttpRequest, HttpResponse, HttpResponseBadRequest, JsonResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_GET, require_http_methods, require_POST

from study import protocol
from study.experimenter import active_time, dashboard, participant_report, plots, quality
from study.experimenter.access import owned_study
from study.experimenter.checklist import first_study_steps
from study.experimenter.forms import (DeleteTestParticipantsForm, ExclusionForm, ParticipantBatchForm, PreviewForm,
                                     StudyForm)
from study.export import archive
from study.export.responses import parse_include
from study.lab import robot as lab_robot
from study.models import Participant, Study
from study.participant import plan


PLOT_CAPTIONS = [("completion", "Participants started and completed over time"),
                 ("part-times", "Median time per part"),
                 ("interim", "Interim mean valence and arousal ratings per condition")]


def dashboard_context(study: Study) -> dict:
    """What the dashboard page shows besides its forms."""
    return {"dashboard": dashboard.study_dashboard(study), "stimuli": lab_robot.test_play_choices(study.library_id),
            "languages": settings.LANGUAGES,
            "plots": PLOT_CAPTIONS, "min_interim_n": plots.MIN_INTERIM_N}


@login_required
@require_GET
def study_list(request: HttpRequest) -> HttpResponse:
    studies = Study.objects.filter(owner=request.user).order_by("-created_at")
    return render(request, "study/experimenter/study_list.html", {"studies": studies})


@login_required
@require_http_methods(["GET", "POST"])
def study_create(request: HttpRequest) -> HttpResponse:
    # The owner first: the form compares the name with the owner's own studies only.
    form = StudyForm(request.POST or None, instance=Study(owner=request.user))
    if request.method == "POST" and form.is_valid():
        study = form.save()
        messages.success(request, f"Study {study.name} created. Add participant links below.")
        return redirect("experimenter:study_detail", name=study.name)
    # An invalid post answers 400 (the form with its errors), so a client can tell it was refused.
    return render(request, "study/experimenter/study_form.html", {"form": form}, status=400 if form.errors else 200)


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_GET
def study_detail(request: HttpRequest, name: str) -> HttpResponse:
    """The live dashboard page (it polls ``dashboard_json``) and the forms that act on the study."""
    study = owned_study(request, name)
    return render(request, "study/experimenter/study_detail.html", {
        "study": study, "batch_form": ParticipantBatchForm(),
        **dashboard_context(study),
    })


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_GET
def dashboard_plot(request: HttpRequest, name: str, kind: str) -> HttpResponse:
    """One of the dashboard's summary plots as SVG (``study.experimenter.plots.PLOTS``)."""
    study = owned_study(request, name)
    if kind not in plots.PLOTS:
        raise Http404(f"no plot {kind!r}: expected one of {sorted(plots.PLOTS)}")
    response = HttpResponse(plots.PLOTS[kind](study), content_type="image/svg+xml; charset=utf-8")
    response["Cache-Control"] = "no-store"
    return response


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_GET
def dashboard_json(request: HttpRequest, name: str) -> JsonResponse:
    """What the dashboard page polls: every participant's position and the robot's state."""
    return JsonResponse(dashboard.study_dashboard(owned_study(request, name)))


@login_required
@require_POST
def participants_create(request: HttpRequest, name: str) -> HttpResponse:
    study = owned_study(request, name)
    form = ParticipantBatchForm(request.POST)
    if not form.is_valid():
        return render(request, "study/experimenter/study_detail.html", {
            "study": study, "batch_form": form, **dashboard_context(study)}, status=400)
    with transaction.atomic():  # all the links or none
        # Codes and completion codes come from the model's defaults (``secrets``).
        created = plan.create_participants(study, form.cleaned_data["number"])
    messages.success(request, f"{len(created)} participant links created.")
    return redirect("experimenter:participant_links", name=study.name)


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_GET
def participant_links(request: HttpRequest, name: str) -> HttpResponse:
    """Every link with its completion code: a page to print, a list to paste, or ``?format=csv``."""
    study = owned_study(request, name)
    participants = study.participants.real().order_by("created_at", "id")  # previews and bots are not links to hand out
    base = request.build_absolute_uri("/")[:-1]
    rows = [(p, f"{base}/p/{p.code}/") for p in participants]
    if request.GET.get("format") == "csv":
        lines = ["participant,link,completion_code"] + [f"{p.code},{url},{p.completion_code}" for p, url in rows]
        response = HttpResponse("\n".join(lines) + "\n", content_type="text/csv; charset=utf-8")
        response["Content-Disposition"] = f'attachment; filename="{study.name}-links.csv"'
        return response
    return render(request, "study/experimenter/participant_links.html", {
        "study": study, "rows": rows, "pasteable": "\n".join(url for _, url in rows),
    })


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_http_methods(["GET", "POST"])
def participant_detail(request: HttpRequest, name: str, code: str) -> HttpResponse:
    """One participant: position, plan (a table), every answer so far, quality flags and the
    exclusion form; ``?format=csv`` downloads their answers (``participant_report.answers_csv``)."""
    study = owned_study(request, name)
    participant = get_object_or_404(Participant, study=study, code=code)
    if request.method == "GET" and request.GET.get("format") == "csv":
        response = HttpResponse(participant_report.answers_csv(participant), content_type="text/csv; charset=utf-8")
        response["Content-Disposition"] = f'attachment; filename="{study.name}-{participant.code}.csv"'
        return response
    form = ExclusionForm(request.POST or None, instance=participant)
    if request.method == "POST" and form.is_valid():
        form.save()
        state = f"excluded ({participant.exclusion_reason})" if participant.excluded else "included"
        messages.success(request, f"Participant {participant.code} is now {state}.")
        return redirect("experimenter:participant_detail", name=study.name, code=participant.code)
    flags = quality.participant_flags(participant)
    return render(request, "study/experimenter/participant_detail.html", status=400 if form.errors else 200, context={
        "study": study, "participant": participant, "form": form, "flags": flags,
        "one_click": quality.one_click_trials(participant),
        "row": dashboard.participant_row(participant, flags, plays=participant.plays.count(),
                                         last_play=tuple(Participant.objects.filter(pk=participant.pk)
                                                         .aggregate(**dashboard.LAST_PLAY).values()),
                                         active_s=active_time.active_by_participant(
                                             Participant.objects.filter(pk=participant.pk))[participant.pk]),
        "plan_rows": participant_report.plan_rows(participant),
        "godspeed": participant_report.godspeed_table(participant),
        "ratings": participant_report.rating_rows(participant),
        "sliders": protocol.SLIDERS, "likert_items": protocol.LIKERT_ITEMS,
        "order": participant.plan.get("order", {}), "idle_gap_min": round(active_time.IDLE_GAP_S / 60),
    })


@login_required
@require_POST
def preview(request: HttpRequest, name: str) -> HttpResponse:
    """Open a preview of the study in one of its languages: a participant of kind ``preview``
    (it freezes nothing, counts against no cap, and is left out of the plots, export and analysis)."""
    study = owned_study(request, name)
    form = PreviewForm(request.POST)
    if not form.is_valid():  # only a hand-made request: the buttons post the site's languages
        return HttpResponseBadRequest("No preview: choose one of the languages offered ("
                                      + ", ".join(label for _, label in settings.LANGUAGES) + ").",
                                      content_type="text/plain; charset=utf-8")
    participant = plan.create_preview(study, form.cleaned_data["language"])
    return redirect("study:participant", code=participant.code)


@never_cache
@login_required
@require_http_methods(["GET", "POST"])
def delete_test_participants(request: HttpRequest, name: str) -> HttpResponse:
    """Ask, then delete the study's previews and bots (the kinds ticked), with everything they
    stored; people are never touched (the query names the kinds)."""
    study = owned_study(request, name)
    tests = study.participants.test_traffic()
    form = DeleteTestParticipantsForm(request.POST or None)
    if request.method == "POST" and form.is_valid():
        kinds = form.cleaned_data["kinds"]
        with transaction.atomic():  # all of them or none
            deleted = tests.filter(kind__in=kinds).delete()[1].get("study.Participant", 0)
        names = " and ".join(label for kind, label in DeleteTestParticipantsForm.KINDS if kind in kinds)
        messages.success(request, f"Deleted {deleted} {names} of study {study.name}: previews and bots, never people.")
        return redirect("experimenter:study_detail", name=study.name)
    counts = {k: tests.filter(kind=k).count() for k, _ in DeleteTestParticipantsForm.KINDS}
    return render(request, "study/experimenter/delete_test_participants.html",
                  {"study": study, "form": form, "counts": counts}, status=400 if form.errors else 200)


@never_cache  # no-store: participant codes and answers are kept by no cache (issue 13)
@login_required
@require_GET
def export(request: HttpRequest, name: str) -> HttpResponse:
    """The study's data as one zip: the CSVs, the codebook, the protocol, every plan; people only,
    or with the previews and/or bots ``?include=bots,preview`` names."""
    study = owned_study(request, name)
    try:
        include = parse_include(request.GET.get("include"))
    except ValueError as exc:
        return HttpResponse(str(exc).replace("--include", "include"), status=400, content_type="text/plain; charset=utf-8")
    response = HttpResponse(archive.study_zip_bytes(study, include), content_type="application/zip")
    suffix = "-with-" + "-".join(sorted(include)) if include else ""
    response["Content-Disposition"] = f'attachment; filename="{study.name}-export{suffix}.zip"'
    return response


@login_required
@require_POST
def robot_test_play(request: HttpRequest, name: str) -> JsonResponse:
    """Play one animation on the study's robot now (when no participant's play holds it)."""
    study = owned_study(request, name)
    result = lab_robot.test_play(study, request.POST.get("animation", ""))
    status = 200 if result["ok"] else 400 if result.get("refused") else 409 if result.get("busy") else 502
    return JsonResponse(result, status=status)


@login_required
@require_GET
def checklist(request: HttpRequest, name: str) -> HttpResponse:
    """The study's path from creation to analysis, each step with its state and its page."""
    study = owned_study(request, name)
    return render(request, "study/experimenter/checklist.html", {"study": study, "steps": first_study_steps(study)})
