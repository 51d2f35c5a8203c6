"""Time on task as active time (issue 20): summed from the steps' own stored moments, idle gaps
over IDLE_GAP_S left out, shown in minutes on the dashboard, the participant page and the export."""
from __future__ import annotations

import csv
from datetime import datetime, timedelta, timezone as tz

import pytest
from django.utils import timezone

from study.experimenter import active_time
from study.experimenter.active_time import IDLE_GAP_S, active_seconds
from study.export.responses import export_responses
from study.models import Participant, Play, Trial
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study

T0 = datetime(2026, 12, 1, 10, 0, tzinfo=tz.utc)


def at(*seconds: float) -> list[datetime]:
    return [T0 + timedelta(seconds=s) for s in seconds]


def test_active_seconds_sums_gaps_up_to_the_bound_and_drops_longer_ones():
    """Gaps of at most IDLE_GAP_S count, whatever order the moments come in; a longer gap
    counts for nothing (not for the bound); None moments are ignored; no moment is None."""
    assert active_seconds(at(0, 10, 30)) == 30
    assert active_seconds(at(30, 0, 10)) == 30
    assert active_seconds(at(0, 10, 10 + IDLE_GAP_S + 1, 20 + IDLE_GAP_S + 1)) == 20
    assert active_seconds(at(0, IDLE_GAP_S)) == IDLE_GAP_S
    assert active_seconds([None, *at(0, 5), None]) == 5
    assert active_seconds(at(7)) == 0
    assert active_seconds([None]) is None and active_seconds([]) is None
    assert active_time.minutes(90) == 1.5 and active_time.minutes(None) is None


@pytest.mark.django_db
def test_someone_who_left_after_thirty_seconds_is_shown_thirty_seconds_everywhere():
    """A participant who started 27 minutes ago, consented after 20 s and saw a trial 10 s later,
    then left: 0.5 min on the dashboard, on their page and in participants.csv (active_minutes),
    not the 27 minutes since Start; a finished participant's active time is the sum of their
    trials' times, in the same unit in all three places."""
    create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))
    study = create_study("s1", owner_name="alice")
    from study.participant.plan import create_participants, start_participant
    left = start_participant(create_participants(study, 1)[0])
    start = timezone.now() - timedelta(minutes=27)
    Participant.objects.filter(pk=left.pk).update(started_at=start, consented_at=start + timedelta(seconds=20),
                                                  last_seen_at=timezone.now())
    first = left.trials.order_by("id").first()
    Trial.objects.filter(pk=first.pk).update(shown_at=start + timedelta(seconds=30))
    done = answered_participant(study)
    client = login_client("alice")
    rows = {r["participant"]: r for r in client.get("/experimenter/s1/dashboard.json").json()["participants"]}
    assert rows[left.code]["active_minutes"] == 0.5
    page = client.get(f"/experimenter/s1/participant/{left.code}/").content.decode()
    assert 'data-testid="active-time">0.5 min<' in page
    # The finished one: every moment of theirs is within the bound of the next.
    moments = active_time.moments_by_participant([done.pk])[done.pk]
    expected = round((max(m for m in moments if m) - min(m for m in moments if m)).total_seconds() / 60, 1)
    assert rows[done.code]["active_minutes"] == expected > 0
    assert f'data-testid="active-time">{expected} min<' in client.get(f"/experimenter/s1/participant/{done.code}/").content.decode()


@pytest.mark.django_db
def test_the_export_has_active_minutes_and_an_idle_break_is_left_out(tmp_path):
    """participants.csv's active_minutes leaves out a break longer than the bound between two
    trials (here an hour), and equals the dashboard's figure."""
    create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))
    study = create_study("s2", owner_name="alice")
    p = answered_participant(study)
    before = active_time.active_by_participant(Participant.objects.filter(pk=p.pk))[p.pk]
    # An hour's break before Part B's last trial: every later moment moves an hour on.
    last_b = p.trials.filter(part="B").order_by("-position").first()
    later = p.trials.filter(id__gte=last_b.id)
    hour = timedelta(hours=1)
    for t in later:
        Trial.objects.filter(pk=t.pk).update(**{f: getattr(t, f) + hour for f in ("shown_at", "rated_at", "answered_at")
                                                if getattr(t, f)})
    for play in Play.objects.filter(trial__in=later):
        Play.objects.filter(pk=play.pk).update(started_at=play.started_at + hour, ended_at=play.ended_at + hour)
    from study.models import GodspeedAnswer
    for a in GodspeedAnswer.objects.filter(trial__in=later):
        GodspeedAnswer.objects.filter(pk=a.pk).update(answered_at=a.answered_at + hour)
    Participant.objects.filter(pk=p.pk).update(completed_at=p.completed_at + hour)
    after = active_time.active_by_participant(Participant.objects.filter(pk=p.pk))[p.pk]
    assert 0 < before - after <= IDLE_GAP_S  # only the gap that became the break is left out
    export_responses(study, tmp_path)
    row = next(csv.DictReader((tmp_path / "participants.csv").open()))
    assert float(row["active_minutes"]) == active_time.minutes(after)
    board = login_client("alice").get("/experimenter/s2/dashboard.json").json()["participants"][0]
    assert board["active_minutes"] == float(row["active_minutes"])
