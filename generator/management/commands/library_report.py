"""``python manage.py library_report``: does the conditioning do what the paper claims?"""
from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.conditioning_report import library_report
from generator.dataset import DatasetError


class Command(BaseCommand):
    help = ("Measure amplitude, angular speed, jerk and eye-LED hue/brightness per a_cond and v_cond level of the "
            "generated library, the paper's 18 generated and the 36 designed animations, and the designed "
            "animations' reconstruction error; and the library's fidelity (both steps variants) against the "
            "designed animations and the paper's 18: distinct count, range, speed, head yaw, arm asymmetry, "
            "HeadPitch, ShoulderPitch, eye colour, peak velocity and how many the robot must slow. "
            "Writes CSV and Markdown tables and PNG/SVG figures.")

    def add_arguments(self, parser):
        parser.add_argument("--checkpoint", default=None,
                            help="CVAE checkpoint file (default: the committed fixtures/cvae_rebl.pt)")
        parser.add_argument("--out", default="library_report", help="output directory (default: ./library_report)")

    def handle(self, *args, **options):
        try:
            report = library_report(options["checkpoint"], settings.REBL_DATA, options["out"])
        except (CheckpointError, DatasetError, FileNotFoundError) as exc:
            raise CommandError(str(exc)) from None
        for path in report.files:
            self.stdout.write(str(path))
