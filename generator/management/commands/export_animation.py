"""``python manage.py export_animation``: any animation, designed or generated, as CSV, JSON or .xar."""
from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.dataset import DatasetError
from generator.export import ExportError, export_animation, resolve_animation
from generator.xar import MAX_ERROR_DEG
from robot.animation import AnimationError


class Command(BaseCommand):
    help = ("Export an animation (a .csv/.json/.xar file, a library id such as gen_neutral_high_LD3_5, or a "
            "designed id such as Happy_4) as CSV (dataset layout), JSON (players) or a Choregraphe .xar timeline.")

    def add_arguments(self, parser):
        parser.add_argument("animation", help="file, library stimulus id or designed animation id")
        parser.add_argument("--out", required=True, help="output file; .csv, .json or .xar sets the format")
        parser.add_argument("--format", choices=("csv", "json", "xar"), default=None,
                            help="output format (default: from the --out suffix)")
        parser.add_argument("--max-error", type=float, default=MAX_ERROR_DEG,
                            help=f".xar keyframe tolerance in degrees (default {MAX_ERROR_DEG})")
        parser.add_argument("--checkpoint", default=None, help="CVAE checkpoint for library ids "
                            "(default: fixtures/cvae_rebl.pt)")

    def handle(self, *args, **o):
        try:
            animation = resolve_animation(o["animation"], data_dir=settings.REBL_DATA, checkpoint=o["checkpoint"])
            path = export_animation(animation, o["out"], o["format"], max_error_deg=o["max_error"])
        except (ExportError, AnimationError, CheckpointError, DatasetError, ValueError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(f"wrote {path} ({animation.n_frames} frames)")
