"""What the dashboard's poll costs with active time and the quality flags: ``dashboard.json``
of a study with N finished participants (the paper's counts), and its parts alone.

    python bench/dashboard_poll.py [--participants 20 50] [--rounds 5]

Builds an in-memory SQLite test database with the paper's counts (18 Part B trials, 2 x 9
Godspeed animations per part, every play and answer stored, as tests/study/experimenter_helpers
writes them) and times, best of ``--rounds``: the whole poll through Django's test client, the
active time of every participant (``active_time.active_by_participant``) computed from the
stored moments (cold: cache cleared) and read back for finished participants (cached), and the
flags (``quality.study_flags``). Prints milliseconds per poll.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
os.environ.pop("DATABASE_URL", None)  # an in-memory SQLite test database

import django  # noqa: E402

django.setup()

from django.core.cache import cache  # noqa: E402
from django.db import connection  # noqa: E402
from django.test.utils import setup_test_environment  # noqa: E402

from study.experimenter import active_time, quality  # noqa: E402
from tests.study.experimenter_helpers import answered_participant, login_client  # noqa: E402
from tests.study.factories import create_stimuli, create_study  # noqa: E402


def best_ms(fn, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", type=int, nargs="+", default=[20, 50], help="study sizes to time")
    parser.add_argument("--rounds", type=int, default=5, help="timed rounds per figure (the best is printed)")
    args = parser.parse_args()
    setup_test_environment()
    connection.creation.create_test_db(verbosity=0)
    create_stimuli(n_frames=50, n_designed=36, longitudes=range(8))
    client = login_client("bench")
    print("participants  poll ms  active time ms (cold / cached)  flags ms")
    for n in args.participants:
        study = create_study(name=f"bench-{n}", owner_name="bench")
        for _ in range(n):
            answered_participant(study)
        poll = best_ms(lambda: client.get(f"/experimenter/{study.name}/dashboard.json"), args.rounds)
        cold = best_ms(lambda: (cache.clear(), active_time.active_by_participant(study.participants.all())),
                       args.rounds)
        cached = best_ms(lambda: active_time.active_by_participant(study.participants.all()), args.rounds)
        flags = best_ms(lambda: quality.study_flags(study), args.rounds)
        print(f"{n:12d}  {poll:7.1f}  {cold:15.1f} / {cached:6.1f}  {flags:8.1f}")


if __name__ == "__main__":
    main()
