"""Participants with answers written straight to the database, for the experimenter tests
(quality flags, dashboard, export): what a run through the participant views would store."""
from __future__ import annotations

from datetime import datetime, timedelta

from django.contrib.auth import get_user_model
from django.test import Client
from django.utils import timezone

from study import protocol
from study.models import GodspeedAnswer, Participant, Play, Trial
from study.participant.plan import create_participants, start_participant

def login_client(username: str, **client_options) -> Client:
    """A test client logged in as experimenter ``username`` (created if new). ``force_login``
    skips the password hasher's deliberate slowness; test_security logs in through the form."""
    user, _ = get_user_model().objects.get_or_create(username=username)
    client = Client(**client_options)
    client.force_login(user)
    return client


def answered_participant(study, *, start: datetime | None = None, rate_after_s: float | None = None,
                         straightline: bool = False, first_touch: bool = False, hidden_play: bool = False,
                         godspeed_score=None) -> Participant:
    """A participant of ``study`` who went through every trial. ``rate_after_s``: seconds from a
    rating trial's first play to its submit (default: the animation's duration + 1 s);
    ``straightline``: every Godspeed answer 3; ``first_touch``: sliders left at the first touch;
    ``hidden_play``: the tab was hidden during the first Part B play."""
    participant = start_participant(create_participants(study, 1)[0])
    t = t0 = start or timezone.now() - timedelta(hours=1)
    k = 0
    plays, answers = [], []
    for trial in participant.trials.select_related("stimulus").order_by("id"):
        k += 1
        trial.shown_at = t
        if trial.kind == Trial.Kind.GODSPEED:
            for i, stimulus in enumerate(trial.stimuli()):
                plays.append(Play(participant=participant, trial=trial, stimulus=stimulus, phase="watch", index=i,
                                  robot=study.robot_address, started_at=t, ended_at=t + timedelta(seconds=stimulus.duration),
                                  completed=True))
                t += timedelta(seconds=stimulus.duration)
            items = [(scale, code) for scale, rows in protocol.GODSPEED_SCALES.items() for code, _, _ in rows]
            for j, (scale, code) in enumerate(items):
                score = 3 if straightline else (godspeed_score(j) if godspeed_score else 1 + (j + k) % 5)
                answers.append(GodspeedAnswer(trial=trial, scale=scale, item=code, score=score, answered_at=t))
            trial.answered_at = t
        else:
            d = trial.stimulus.duration
            plays.append(Play(participant=participant, trial=trial, stimulus=trial.stimulus, phase="rating",
                              robot=study.robot_address, started_at=t, ended_at=t + timedelta(seconds=d), completed=True,
                              tab_hidden=hidden_play and trial.part == "B" and trial.position == 1))
            trial.rated_at = t + timedelta(seconds=d + 1.0 if rate_after_s is None else rate_after_s)
            for n, s in enumerate(("valence", "arousal", "dominance")):
                value = round(((k * 7 + n * 13) % 100) / 99, 2)
                setattr(trial, s, value)
                setattr(trial, f"{s}_first", value if first_touch else round(1 - value, 2) if value != 0.5 else 0.1)
                setattr(trial, f"{s}_touch_ms", 400 + 100 * n)
            trial.attention, trial.emotion = 1 + k % 5, 1 + (k + 2) % 5
            trial.plays_rating, trial.plays_likert = 1, 0
            t = trial.rated_at + timedelta(seconds=2)
            trial.answered_at = t
        trial.save()
        t += timedelta(seconds=1)
    Play.objects.bulk_create(plays)
    GodspeedAnswer.objects.bulk_create(answers)
    participant.status = Participant.Status.COMPLETED
    participant.step = len(participant.steps) - 1
    participant.started_at = start or t0
    participant.completed_at = participant.last_seen_at = t
    participant.sex, participant.age, participant.robot_experience = "F", 30, 4
    participant.save()
    return participant
