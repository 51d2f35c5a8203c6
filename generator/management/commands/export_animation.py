"""``python manage.py export_animation``: any animation, designed or generated, as CSV, JSON or .xar."""
from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.dataset import DatasetError
from generator.export import ExportError, export_animation, resolve_animation
from generator.library_key import STEPS
from generator.xar import MAX_ERROR_DEG
from robot.animation import AnimationError
from robot.catalogue import CatalogueError, find_animation, study_library
from robot.safety import UnsafeAnimationError, make_safe


class Command(BaseCommand):
    help = ("Export an animation (a .csv/.json/.xar file, a library id such as gen_neutral_high_LD3_5, or a "
            "designed id such as Happy_4) as CSV (dataset layout), JSON (players) or a Choregraphe .xar timeline. "
            "With --study or --library, an id is the stimulus that study's library version holds (what it plays); "
            "a .xar goes through the robot's safety layer, as play does, unless --raw.")

    def add_arguments(self, parser):
        parser.add_argument("animation", help="file, library stimulus id or designed animation id")
        parser.add_argument("--out", required=True, help="output file; .csv, .json or .xar sets the format")
        parser.add_argument("--format", choices=("csv", "json", "xar"), default=None,
                            help="output format (default: from the --out suffix)")
        parser.add_argument("--max-error", type=float, default=MAX_ERROR_DEG,
                            help=f".xar keyframe tolerance in degrees (default {MAX_ERROR_DEG})")
        parser.add_argument("--study", default=None,
                            help="take the stimulus from this study's library version (its steps and frames)")
        parser.add_argument("--owner", default=None, help="the study's experimenter (username), when several have a study of that name")
        parser.add_argument("--library", type=int, default=None,
                            help="take the stimulus from this library version (its key, as the robot viewer lists them)")
        parser.add_argument("--checkpoint", default=None, help="CVAE checkpoint for library ids without --study/--library "
                            "(default: fixtures/cvae_rebl.pt)")
        parser.add_argument("--steps", choices=STEPS, default="radius",
                            help="time base of a library id decoded from --checkpoint (default: radius, the paper's)")
        parser.add_argument("--raw", action="store_true",
                            help=".xar: the frames as they are, without the safety layer (clamping, local slowing)")

    def handle(self, *args, **o):
        if o["study"] and o["library"] is not None:
            raise CommandError("give --study or --library, not both")
        try:
            if o["study"] or o["library"] is not None:
                library = study_library(o["study"], o["owner"]) if o["study"] else o["library"]
                animation = find_animation(o["animation"], library)
            else:
                animation = resolve_animation(o["animation"], data_dir=settings.REBL_DATA, checkpoint=o["checkpoint"],
                                              steps=o["steps"])
            path = export_animation(animation, o["out"], o["format"], max_error_deg=o["max_error"], raw=o["raw"])
            if path.suffix.lower() == ".xar" or o["format"] == "xar":
                for warning in ([] if o["raw"] else make_safe(animation).warnings):
                    self.stdout.write(f"safety layer: {warning}")
        except (ExportError, AnimationError, CatalogueError, CheckpointError, DatasetError, UnsafeAnimationError,
                LookupError, ValueError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(f"wrote {path} ({animation.n_frames} frames)")
