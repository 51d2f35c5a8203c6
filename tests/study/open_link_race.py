"""Simultaneous open-link arrivals in threads, each on its own database connection.

``race(study, ids)`` sends one arrival per entry of ``ids`` at once (a barrier releases them
together) through ``study.online.recruitment.arrive`` and returns what each got. The PostgreSQL tests
call it in-process; on SQLite (whose in-memory test database is one shared connection) the test
runs this file as a script on a scratch SQLite file in WAL mode, as the server uses it:

    SQLITE_PATH=/tmp/x.sqlite3 python tests/study/open_link_race.py CAP ID ID ...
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


def main(argv: list[str]) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
    import django

    django.setup()
    from django.core.management import call_command

    from study.models import ExternalId, OpenLinkSlots, Participant
    from tests.study.factories import create_study

    call_command("migrate", verbosity=0)
    study = create_study(open_link=True, participant_cap=int(argv[0]))
    results = race(study, argv[1:])
    print(json.dumps({"results": results, "participants": Participant.objects.count(),
                      "external_ids": ExternalId.objects.count(),
                      "taken": OpenLinkSlots.objects.get(study=study).taken}))


if __name__ == "__main__":
    main(sys.argv[1:])
