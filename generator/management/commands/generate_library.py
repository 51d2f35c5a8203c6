"""``python manage.py generate_library``: the 216-animation stimulus library as CSV files and an index."""
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.library import build_library, write_library


class Command(BaseCommand):
    help = ("Decode the paper's 216 generated animations (8 longitudes x 3 radii x 3 axes x 3 valence labels) "
            "and write one CSV each, in the dataset's layout, plus index.csv with the stimuli.csv columns.")

    def add_arguments(self, parser):
        parser.add_argument("--checkpoint", default=None,
                            help="CVAE checkpoint file (default: the committed fixtures/cvae_rebl.pt)")
        parser.add_argument("--out", default="library", help="output directory (default: ./library)")

    def handle(self, *args, **options):
        try:
            items = build_library(options["checkpoint"])
        except CheckpointError as exc:
            raise CommandError(str(exc)) from None
        index = write_library(items, options["out"])
        self.stdout.write(f"{len(items)} animations, index: {index}")
