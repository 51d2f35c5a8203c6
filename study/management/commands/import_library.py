"""python manage.py import_library [--checkpoint FILE] [--steps radius|constant]"""
from pathlib import Path

from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from generator.library_key import STEPS
from study.models import LibraryVersion, Stimulus
from study.stimuli.importer import StimulusError, import_designed, import_generated

DESIGNED_FILE = Path("original_animations") / "data_raw.csv"


class Command(BaseCommand):
    help = ("Import the generated library of a checkpoint as a library version (once: again, nothing "
            "changes), and the designed animations it shows (glitches repaired) from REBL_DATA when they are "
            "missing. New studies get the newest version with the paper's steps; existing studies keep theirs.")

    def add_arguments(self, parser):
        parser.add_argument("--checkpoint", default=None,
                            help="Generator checkpoint (default: the committed fixtures/cvae_rebl.pt).")
        parser.add_argument("--steps", choices=STEPS, default="radius",
                            help="Interpolation steps: 'radius' (the paper's 15/20/25 for radius 3/4/5, default) "
                                 "or 'constant' (the same at every radius, so larger radii move faster).")

    def handle(self, *args, **options):
        from generator.checkpoint import CheckpointError
        from generator.dataset import DatasetError

        data_dir = Path(settings.REBL_DATA)
        try:
            report = import_generated(options["checkpoint"], steps=options["steps"])
            # The version shows the repaired designed set: stored once (nothing changes after).
            designed = import_designed(data_dir, progress=False) if (data_dir / DESIGNED_FILE).exists() else None
        except (StimulusError, CheckpointError, DatasetError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(str(report))
        if designed is not None:
            self.stdout.write(f"designed stimuli (glitches repaired) from {data_dir}: {designed}")
        elif not Stimulus.objects.filter(kind="designed", library__isnull=True, glitch_repair=True).exists():
            self.stdout.write(f"No REBL-Pepper dataset at {data_dir} (REBL_DATA): the designed stimuli this version "
                              "shows are not stored yet; set REBL_DATA and import again, or run quickstart.")
        default = LibraryVersion.objects.for_new_study()
        self.stdout.write(f"New studies get: {default.label if default else 'no library'}")
