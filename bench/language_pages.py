"""What the participant's language costs a page: the same pages of an English study, a German
study and a German study with its own wording, rendered in one process, alternating.

    python bench/language_pages.py [--rounds 5] [--pages 100]

Builds an in-memory SQLite test database, small stimuli and one participant per study on each
measured step (consent, godspeed, rate), and GETs each page ``--pages`` times per round with
Django's test client (the whole request: middleware, the participant's query, the translation
override, the wording, the template). Prints ms per page (best round) and the ratio to English,
and what resolving the wording alone (``Wording.tree`` and the script's words) takes per page.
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

from django.conf import settings  # noqa: E402
from django.db import connection  # noqa: E402
from django.test import Client  # noqa: E402
from django.test.utils import setup_test_environment  # noqa: E402
from django.utils import translation  # noqa: E402
from tqdm import tqdm  # noqa: E402

from study.participant.plan import create_participants, start_participant  # noqa: E402
from study.wording.catalogues import compile_all  # noqa: E402
from study.participant.views import js_text  # noqa: E402
from study.wording.texts import for_study  # noqa: E402
from tests.study.factories import create_stimuli, create_study  # noqa: E402
from tests.study.helpers import run_to, url  # noqa: E402

SMALL = {"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}
STEPS = ("consent", "godspeed", "rate")
OVERRIDES = {"godspeed.animacy.dead_alive.left": "Leblos", "godspeed.animacy.dead_alive.right": "Lebendig",
             "slider.valence.left": "Missmutig", "likert.attention": "Das fesselt mich",
             "button.continue": "Weiter →", "intro.A.title": "Erster Teil"}


def setup() -> dict[str, dict[str, str]]:
    """Per variant, per step, the page's address."""
    compile_all(settings.LOCALE_PATHS[0])
    setup_test_environment()
    connection.creation.create_test_db(verbosity=0)
    create_stimuli(n_frames=8, n_designed=6, longitudes=range(1))
    variants = {"en": create_study(name="en", counts=SMALL),
                "de": create_study(name="de", counts=SMALL, language="de"),
                "de + own wording": create_study(name="de-own", counts=SMALL, language="de", wording=OVERRIDES)}
    pages: dict[str, dict[str, str]] = {}
    client = Client()
    for name, study in variants.items():
        pages[name] = {}
        for step in STEPS:
            participant = start_participant(create_participants(study, 1)[0])
            run_to(client, participant, step)
            pages[name][step] = url(participant)
    return pages


def time_pages(client: Client, address: str, n: int) -> float:
    start = time.perf_counter()
    for _ in range(n):
        response = client.get(address)
        if response.status_code != 200:
            raise SystemExit(f"GET {address} answered {response.status_code}")
    return (time.perf_counter() - start) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="Alternating rounds; the best is reported.")
    parser.add_argument("--pages", type=int, default=100, help="GETs of each page per round.")
    args = parser.parse_args()
    pages = setup()
    client = Client()
    best: dict[tuple[str, str], float] = {}
    for _ in tqdm(range(args.rounds), desc="rounds"):
        for step in STEPS:
            for variant, addresses in pages.items():
                t = time_pages(client, addresses[step], args.pages)
                best[variant, step] = min(best.get((variant, step), float("inf")), t)
    print(f"ms per page (best of {args.rounds} rounds of {args.pages} GETs; ratio to English):")
    print(f"{'step':10s}" + "".join(f"{v:>24s}" for v in pages))
    for step in STEPS:
        en = best["en", step]
        print(f"{step:10s}" + "".join(f"{best[v, step] * 1e3:14.2f} ({best[v, step] / en:4.2f}x)" for v in pages))
    from study.models import Study

    study = Study.objects.get(name="de-own")
    with translation.override("de"):
        n = 2000
        start = time.perf_counter()
        for _ in range(n):
            wording = for_study(study)
            wording.tree()
            js_text(wording)
        per = (time.perf_counter() - start) / n
    print(f"resolving the wording alone (Wording.tree + the script's words, de, own wording): {per * 1e3:.3f} ms per page")


if __name__ == "__main__":
    main()
