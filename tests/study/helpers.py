"""Walking a participant through the flow with Django's test client (and a free loopback port for
a server a test starts)."""
from __future__ import annotations

import socket

from django.test import Client

from study import protocol
from study.models import Participant, Play
from study.participant.steps import trial_of


def free_port() -> int:
    """A loopback port no one listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def url(participant: Participant) -> str:
    return f"/p/{participant.code}/"


def play_all(participant: Participant, trial, phase: str) -> None:
    """Record completed virtual plays of every animation of ``trial`` (what the page does)."""
    from django.utils import timezone

    for i, stimulus in enumerate(trial.stimuli()):
        Play.objects.create(participant=participant, trial=trial, stimulus=stimulus, phase=phase, index=i,
                            robot="virtual", started_at=timezone.now(), ended_at=timezone.now(), completed=True)


def answer_data(participant: Participant, step: dict, trial) -> dict:
    """A valid POST's fields for ``step`` (``trial``: its trial or None), without recording plays."""
    data = {"step": participant.step, "trial": trial.pk if trial else ""}
    kind = step["kind"]
    if kind == "consent":
        data["agree"] = "on"
    elif kind == "demographics":
        data.update(age=30, sex="F", robot_experience=4)
    elif kind == "godspeed":
        data.update({f"{s}__{i}": 3 for s, items in protocol.GODSPEED_SCALES.items() for i, _, _ in items})
    elif kind == "rate":
        for name, _, _ in protocol.SLIDERS:
            data.update({name: 0.42, f"{name}_first": 0.5, f"{name}_touch_ms": 1500})
    elif kind == "likert":
        data.update(attention=4, emotion=2)
    return data


def answers_for(participant: Participant, **overrides) -> dict:
    """A valid POST for the participant's current step (plays recorded first where needed)."""
    participant.refresh_from_db()
    step = participant.current_step
    trial = trial_of(participant, step)
    if step["kind"] in ("watch", "rate"):
        play_all(participant, trial, "watch" if step["kind"] == "watch" else "rating")
    return {**answer_data(participant, step, trial), **overrides}


def advance(client: Client, participant: Participant, **overrides):
    """Show the current step (as a browser does after each redirect), answer it; returns the
    response to the POST."""
    page = client.get(url(participant))
    assert page.status_code == 200, page.content.decode()[:2000]
    return client.post(url(participant), answers_for(participant, **overrides))


def run_to(client: Client, participant: Participant, kind: str, part: str | None = None) -> None:
    """Answer steps until the current one is of ``kind`` (and ``part``)."""
    for _ in range(500):
        participant.refresh_from_db()
        step = participant.current_step
        if step["kind"] == kind and (part is None or step.get("part") == part):
            return
        response = advance(client, participant)
        assert response.status_code == 302, response.content.decode()[:2000]
    raise AssertionError(f"never reached {kind}")
