"""Everything a new user needs to see the study run: database, stimuli, a demo study with links.

``prepare_demo`` migrates, imports the designed animations from ``REBL_DATA`` and the generated
library of the committed checkpoint (each only when missing), creates the experimenter account
and the study ``demo`` (virtual robot) with a few unused participant links, and returns what to
print. ``python manage.py quickstart`` then starts the development server.
"""
from __future__ import annotations

import secrets
from dataclasses import dataclass, field
from pathlib import Path

from django.conf import settings
from django.contrib.auth import get_user_model
from django.core.management import call_command

from study.models import Participant, Stimulus, Study
from study.plan import create_participants
from study.stimuli import import_designed, import_generated

DEMO_STUDY = "demo"
DEMO_SEED = 20210412
DEMO_USER = "experimenter"
DEMO_LINKS = 5
N_DESIGNED, N_GENERATED = 36, 216


class QuickstartError(Exception):
    """Something the user has to provide first (the dataset, a checkpoint)."""


@dataclass
class Demo:
    study: Study
    username: str
    password: str
    codes: list[str]
    notes: list[str] = field(default_factory=list)


def ensure_stimuli(data_dir: Path, checkpoint: str | Path | None = None) -> list[str]:
    """Import what is missing; returns notes on what was done. QuickstartError says how to get
    the dataset or the checkpoint."""
    from generator.dataset import DatasetError

    notes = []
    if Stimulus.objects.filter(kind="designed").count() < N_DESIGNED:
        if not (Path(data_dir) / "original_animations" / "data_raw.csv").exists():
            raise QuickstartError(
                f"The REBL-Pepper dataset was not found at {data_dir}.\n"
                "Get it (CC BY 4.0, github.com/minamar/rebl-pepper-data) with\n"
                "    python manage.py fetch_rebl            # downloads and verifies it\n"
                "    python manage.py fetch_rebl --from DIR # or takes a local copy\n"
                "or point REBL_DATA at your copy: REBL_DATA=/path/to/rebl-pepper-data python manage.py quickstart")
        try:
            notes.append(f"designed animations from {data_dir}: {import_designed(data_dir)}")
        except DatasetError as exc:
            raise QuickstartError(f"The dataset at {data_dir} is not valid: {exc}") from None
    if Stimulus.objects.filter(kind="generated").count() < N_GENERATED:
        from generator.checkpoint import DEFAULT_CHECKPOINT, CheckpointError  # imports torch: only when needed

        try:
            notes.append(f"generated library from {checkpoint or DEFAULT_CHECKPOINT}: {import_generated(checkpoint)}")
        except CheckpointError as exc:
            raise QuickstartError(
                f"Cannot build the stimulus library: {exc}\n"
                "Train the generator first: python manage.py train_cvae (see README).") from None
    return notes


def prepare_demo(data_dir: Path | None = None, checkpoint: str | Path | None = None, links: int = DEMO_LINKS) -> Demo:
    """Migrate, import the stimuli, create the experimenter and the demo study with ``links`` unused links."""
    call_command("compile_translations", verbosity=0)  # the .mo files of the participant's languages
    call_command("migrate", verbosity=0, interactive=False)
    notes = ensure_stimuli(Path(data_dir or settings.REBL_DATA), checkpoint)
    user, _ = get_user_model().objects.get_or_create(username=DEMO_USER, defaults={"is_staff": True})
    # A fresh password on every run: the one printed is always the one that works.
    password = secrets.token_urlsafe(9)
    user.set_password(password)
    user.is_staff = True
    user.save()
    study, _ = Study.objects.get_or_create(name=DEMO_STUDY, defaults={"owner": user, "seed": DEMO_SEED, "robot_address": "virtual"})
    unused = list(study.participants.filter(status=Participant.Status.NEW).order_by("created_at", "id"))
    if len(unused) < links:
        unused += create_participants(study, links - len(unused))
    return Demo(study, DEMO_USER, password, [p.code for p in unused[:links]], notes)
