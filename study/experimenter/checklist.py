"""An experimenter's first real study as a path: the eight steps from creating the study to
analysing it, each with its state read from the database and the page where it is done.

A step is ``done``, ``todo`` (the first of these is the one to do next), ``ready`` (possible now,
nothing records that it was done: the export and the analysis) or ``optional`` (a study may
skip it: online settings for a lab study)."""
from __future__ import annotations

from dataclasses import dataclass

from django.urls import reverse

from study.models import Participant, Study
from study.online import recruitment
from study.online.links import platform_of

PILOT_SIZE = 3  # launched: more people than a pilot's have started
MIN_ANALYSABLE = 2  # the analysis needs two complete participants (a paired test)


@dataclass
class Step:
    key: str
    title: str
    what: str
    state: str
    status: str  # done | todo | ready | optional
    url: str
    link_text: str
    next: bool = False


def first_study_steps(study: Study) -> list[Step]:
    """The study's path, in order, with the first step to do marked ``next``."""
    people = study.participants.real()
    started = people.exclude(status=Participant.Status.NEW).count()
    completed = people.filter(status=Participant.Status.COMPLETED).count()
    previews = study.participants.filter(kind=Participant.Kind.PREVIEW).count()
    page = lambda name: reverse(f"experimenter:{name}", kwargs={"name": study.name})  # noqa: E731
    online_state = "off: participants get links made for them (a lab study, or links sent by e-mail)"
    if study.open_link:
        slots = recruitment.slots(study)
        online_state = (f"open link on for {platform_of(study.id_parameters).title()}, {slots['cap']} places"
                        + (", with a completion URL" if study.completion_url else ", showing the completion code"))
    steps = [
        Step("create", "Create the study", "Name it (the name becomes its link), choose the robot, keep the paper's counts "
             "or set your own.", f"created: robot {study.robot_address}, seed {study.seed}, "
             f"library {study.library or 'the newest, set at the first start'}", "done", page("study_detail"), "the study's page"),
        Step("online", "Online settings", "Recruiting online: switch the open link on, choose the platform (Prolific, "
             "SONA, MTurk), the places and where participants go at the end, and any attention checks.",
             online_state, "done" if study.open_link else "optional", page("online_settings"), "online settings"),
        Step("wording", "Language and wording", "Choose the participants' language and put in your own wording where it "
             "must be exact (a validated translation of the Godspeed questionnaire).",
             f"{study.get_language_display()}, {len(study.wording)} text(s) of the study's own"
             + (" (frozen: participants have started)" if started else ""),
             "done" if (study.wording or study.language != "en" or started) else "optional",
             page("study_wording"), "language and wording"),
        Step("preview", "Preview", "Take the study yourself as a participant would, in each of its languages; a "
             "preview freezes nothing and stays out of the data.", f"{previews} preview(s) taken",
             "done" if previews else "todo", page("study_detail") + "#preview-form", "preview buttons"),
        Step("pilot", "Pilot", f"Run {PILOT_SIZE} people you know through the whole study, then read their pages and "
             "the export before anyone else takes part.", f"{completed} completed, {started - completed} in progress",
             "done" if completed else "todo", page("participant_links"), "participant links"),
        Step("launch", "Launch", "Give the platform the open link, or hand out the participants' links.",
             f"{started} people started" + (f" (more than the pilot's {PILOT_SIZE}: launched)" if started > PILOT_SIZE else ""),
             "done" if started > PILOT_SIZE else "todo",
             page("online_settings") if study.open_link else page("participant_links"),
             "the open link" if study.open_link else "participant links"),
        Step("export", "Export", "Download the data with its codebook, the protocol and every participant's plan.",
             f"{completed} complete participant(s) to export", "ready" if completed else "todo", page("export"),
             "export zip"),
        Step("analyse", "Analyse", f"Run python manage.py analyze --study {study.name} --out DIR: it writes the report "
             "(report.html), every table and figure, and every number (results.json).",
             f"{completed} complete participant(s)" + ("" if completed >= MIN_ANALYSABLE else
                                                       f"; the analysis needs at least {MIN_ANALYSABLE}"),
             "ready" if completed >= MIN_ANALYSABLE else "todo", page("study_detail"), "the dashboard"),
    ]
    first = next((s for s in steps if s.status == "todo"), None)
    if first is not None:
        first.next = True
    return steps
