"""The open link under concurrency, enforced by the database (issue 21): a burst of first
arrivals fills every place and none over, and two experimenters cannot open one name's link at
once. Each race runs in threads, each on its own connection, many times: in-process on
PostgreSQL (DATABASE_URL), on a scratch SQLite file in WAL mode otherwise (the in-memory test
database is one shared connection), through tests/study/open_link_race.py."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from django.db import IntegrityError, connection, transaction

from study.models import OpenLinkSlots, Study
from tests.study import open_link_race
from tests.study.factories import create_study, second_owner_study

ROOT = Path(__file__).resolve().parents[2]
ROUNDS = 8  # the PostgreSQL fault showed in 4 of 7 bursts of 30 and the name race in 3 of 6 tries


def on_sqlite_file(tmp_path, *args: str) -> list[dict]:
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"}
    env["SQLITE_PATH"] = str(tmp_path / "race.sqlite3")
    out = subprocess.run([sys.executable, str(ROOT / "tests" / "study" / "open_link_race.py"), *args],
                         env=env, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def bursts(tmp_path, rounds: int, cap: int, arrivals: int) -> list[dict]:
    if connection.vendor == "postgresql":
        return open_link_race.bursts(rounds, cap, arrivals)
    return on_sqlite_file(tmp_path, "--bursts", str(rounds), str(cap), str(arrivals))


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_a_burst_of_first_arrivals_fills_every_place(tmp_path):
    """30 first arrivals at one moment against a cap of 30, on a study whose slot counter does
    not exist yet (a Prolific launch): every one gets a participant of its own, none is told
    "full", the counter says 30; eight bursts in a row."""
    for n, got in enumerate(bursts(tmp_path, ROUNDS, cap=30, arrivals=30)):
        assert not [r for r in got["results"] if r.startswith("error")], (n, got["results"])
        assert got["results"].count("full") == 0, f"burst {n}: {got['results'].count('full')} of 30 told full"
        assert len(set(got["results"])) == 30
        assert (got["participants"], got["external_ids"], got["taken"]) == (30, 30, 30), n


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_a_burst_past_the_cap_admits_exactly_the_cap(tmp_path):
    """36 first arrivals at one moment against a cap of 30: exactly 30 participants (each its
    own), 6 "full", the counter 30, never more; eight bursts in a row."""
    for n, got in enumerate(bursts(tmp_path, ROUNDS, cap=30, arrivals=36)):
        assert not [r for r in got["results"] if r.startswith("error")], (n, got["results"])
        codes = [r for r in got["results"] if r != "full"]
        assert len(codes) == 30 and len(set(codes)) == 30 and got["results"].count("full") == 6, n
        assert (got["participants"], got["external_ids"], got["taken"]) == (30, 30, 30), n


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_two_experimenters_cannot_open_one_name_at_once(tmp_path):
    """Two experimenters' studies of one name, their online settings saved at the same moment
    (both pass the form's check, neither being open yet): one link is opened, the other save is
    refused with the form's error and stores nothing; eight times in a row."""
    if connection.vendor == "postgresql":
        got = open_link_race.name_races(ROUNDS)
    else:
        got = on_sqlite_file(tmp_path, "--names", str(ROUNDS))
    for n, race in enumerate(got):
        assert race["open"] == 1, f"round {n}: {race}"
        assert sorted(race["saved"]) == ["refused", "saved"], f"round {n}: {race}"


@pytest.mark.django_db
def test_one_open_link_per_name_is_a_database_constraint(stimuli):
    """Past the form, the database itself refuses a second study of the same name with an open
    link; a second one without an open link, or with another name, is fine."""
    study = create_study(name="shared-name", open_link=True, participant_cap=5)
    other = second_owner_study(study)
    other.open_link = True
    with pytest.raises(IntegrityError), transaction.atomic():
        other.save()
    other.refresh_from_db()
    assert not other.open_link
    create_study(name="another-name", owner_name="third", open_link=True, participant_cap=5)
    assert Study.objects.filter(open_link=True).count() == 2


@pytest.mark.django_db
def test_opening_the_link_makes_its_slot_counter(study):
    """Saving the online settings with the open link on makes the study's slot counter (zero
    taken), before any arrival races to make it."""
    from tests.study.experimenter_helpers import login_client

    data = {"open_link": "on", "participant_cap": 30, "preset": "prolific", "id_parameters": "",
            "abandon_after_minutes": 120, "completion_url": "", "completion_code": "", "attention_checks": 0}
    assert not OpenLinkSlots.objects.filter(study=study).exists()
    assert login_client(study.owner.username).post(f"/experimenter/{study.name}/online/", data).status_code == 302
    assert OpenLinkSlots.objects.get(study=study).taken == 0
