"""``python manage.py simulate_study``: a synthetic study in the export format."""
from django.core.management.base import BaseCommand, CommandError

from analysis.simulate import write_simulated_study


class Command(BaseCommand):
    help = ("Simulate a study with the paper's reported effects and participant-level variation, and "
            "write it in the study data format; every file is marked simulated = true.")

    def add_arguments(self, parser):
        parser.add_argument("--participants", type=int, required=True, help="number of participants")
        parser.add_argument("--seed", type=int, default=0, help="random seed: the same seed gives the same files")
        parser.add_argument("--out", required=True, help="directory to write the CSV files into")

    def handle(self, *args, **o):
        try:
            path = write_simulated_study(o["participants"], o["seed"], o["out"])
        except ValueError as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(f"wrote a simulated study of {o['participants']} participants "
                          f"(seed {o['seed']}) to {path}")
