"""Simultaneous open-link arrivals in threads, each on its own database connection.

``race(study, ids)`` sends one arrival per entry of ``ids`` at once (a barrier releases them
together) through ``study.online.recruitment.arrive`` and returns what each got. The PostgreSQL tests
call it in-process; on SQLite (whose in-memory test database is one shared connection) the test
runs this file as a script on a scratch SQLite file in WAL mode, as the server uses it:

    SQLITE_PATH=/tmp/x.sqlite3 python tests/study/open_link_race.py CAP ID ID ...
    SQLITE_PATH=/tmp/x.sqlite3 python tests/study/open_link_race.py --bursts ROUNDS CAP ARRIVALS
    SQLITE_PATH=/tmp/x.sqlite3 python tests/study/open_link_race.py --names ROUNDS

``bursts(rounds, cap, arrivals)`` runs ``rounds`` bursts of ``arrivals`` first arrivals (distinct
ids), each on a fresh study whose counter row does not exist yet; ``name_races(rounds)`` has two
experimenters save the online settings of their same-name studies at once, ``rounds`` times.
"""
from __future__ import annotations

import json
import os
import sys
import threading
from pathlib import Path


def race(study, ids: list[str]) -> list[str]:
    """Each id arrives in a thread of its own, all at once; returns per arrival the participant
    code it got, ``full``, or ``error: ...``."""
    from django.db import connection

    from study.online import recruitment

    barrier, results = threading.Barrier(len(ids)), [None] * len(ids)

    def go(i: int, external_id: str) -> None:
        try:
            barrier.wait()
            # One Prolific session per id (its SESSION_ID): arrivals of one id are one person's
            # double open, which resumes (issue 21); an id alone would be refused as started.
            arrival = recruitment.Arrival("PROLIFIC_PID", external_id, {"SESSION_ID": f"session-{external_id}"})
            results[i] = recruitment.arrive(study, arrival).code
        except recruitment.JoinRefused as refusal:
            results[i] = refusal.reason
        except Exception as exc:  # reported to the test
            results[i] = f"error: {type(exc).__name__}: {exc}"
        finally:
            connection.close()

    threads = [threading.Thread(target=go, args=(i, e)) for i, e in enumerate(ids)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    return results


def bursts(rounds: int, cap: int, arrivals: int) -> list[dict]:
    """Per round: what each arrival got, and the study's participants, ids and counter."""
    from study.models import ExternalId, OpenLinkSlots, Participant
    from tests.study.factories import create_study

    out = []
    for r in range(rounds):
        study = create_study(name=f"burst-{r}", open_link=True, participant_cap=cap)
        results = race(study, [f"{r:04x}{i:020x}" for i in range(arrivals)])
        out.append({"results": results, "participants": Participant.objects.filter(study=study).count(),
                    "external_ids": ExternalId.objects.filter(study=study).count(),
                    "taken": OpenLinkSlots.objects.get(study=study).taken})
    return out


def name_races(rounds: int) -> list[dict]:
    """Per round: two experimenters' same-name studies, their online settings saved at the same
    moment (the settings form, each in its own thread and connection); what each save returned
    and how many of the two have an open link afterwards."""
    from django.contrib.auth import get_user_model
    from django.db import connection

    from study.models import Study
    from study.online.forms import OnlineSettingsForm

    data = {"open_link": "on", "participant_cap": 10, "preset": "prolific", "id_parameters": "",
            "abandon_after_minutes": 120, "completion_url": "", "completion_code": "", "attention_checks": 0}
    owners = [get_user_model().objects.get_or_create(username=f"race-owner-{i}")[0] for i in range(2)]
    out = []
    for r in range(rounds):
        studies = [Study.objects.create(name=f"same-name-{r}", owner=o, seed=1) for o in owners]
        barrier, saved = threading.Barrier(2, timeout=60), [None, None]

        def save(i: int) -> None:
            try:
                form = OnlineSettingsForm(data, instance=Study.objects.get(pk=studies[i].pk))
                valid = form.is_valid()
                barrier.wait()
                saved[i] = "saved" if valid and form.save_or_refuse() else "refused"
            except Exception as exc:  # reported to the test
                saved[i] = f"error: {type(exc).__name__}: {exc}"
            finally:
                connection.close()

        threads = [threading.Thread(target=save, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        out.append({"saved": saved, "open": Study.objects.filter(name=f"same-name-{r}", open_link=True).count()})
    return out


def main(argv: list[str]) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
    import django

    django.setup()
    from django.core.management import call_command

    from study.models import ExternalId, OpenLinkSlots, Participant
    from tests.study.factories import create_study

    call_command("migrate", verbosity=0)
    if argv[0] == "--bursts":
        print(json.dumps(bursts(int(argv[1]), int(argv[2]), int(argv[3]))))
        return
    if argv[0] == "--names":
        print(json.dumps(name_races(int(argv[1]))))
        return
    study = create_study(open_link=True, participant_cap=int(argv[0]))
    results = race(study, argv[1:])
    print(json.dumps({"results": results, "participants": Participant.objects.count(),
                      "external_ids": ExternalId.objects.count(),
                      "taken": OpenLinkSlots.objects.get(study=study).taken}))


if __name__ == "__main__":
    main(sys.argv[1:])
