"""``python manage.py generate_library``: the 216-animation stimulus library as CSV files and an index."""
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.library import build_library, write_library
from generator.library_key import STEPS
from generator.torus import SamplingError


class Command(BaseCommand):
    help = ("Decode the paper's 216 generated animations (8 longitudes x 3 radii x 3 axes x 3 valence labels) "
            "and write one CSV each, in the dataset's layout, plus index.csv with the stimuli.csv columns.")

    def add_arguments(self, parser):
        parser.add_argument("--checkpoint", default=None,
                            help="CVAE checkpoint file (default: the committed fixtures/cvae_rebl.pt)")
        parser.add_argument("--out", default="library", help="output directory (default: ./library)")
        parser.add_argument("--steps", choices=STEPS, default="radius",
                            help="time base: radius (the paper's 15/20/25 interpolation steps per segment for "
                                 "radius 3/4/5, default) or constant (20 at every radius: larger radii move faster)")

    def handle(self, *args, **options):
        try:
            items = build_library(options["checkpoint"], steps=options["steps"])
        except (CheckpointError, SamplingError) as exc:
            raise CommandError(str(exc)) from None
        index = write_library(items, options["out"])
        self.stdout.write(f"{len(items)} animations ({options['steps']} steps), index: {index}")
