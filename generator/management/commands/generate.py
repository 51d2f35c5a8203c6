"""``python manage.py generate``: one animation for any valence and radius, or a seeded random walk."""
from django.core.management.base import BaseCommand, CommandError

from generator.checkpoint import CheckpointError
from generator.export import ExportError
from generator.generate import generate
from generator.torus import AXES, SamplingError
from robot.animation import AnimationError


class Command(BaseCommand):
    help = ("Generate one animation: a horn-torus longitude (or, with --random, a seeded Gaussian random walk) "
            "decoded with the valence label. Writes CSV, JSON or Choregraphe .xar to --out or standard output.")

    def add_arguments(self, parser):
        parser.add_argument("--valence", type=float, required=True,
                            help="valence label c in [0, 1] (0 negative, 0.5 neutral, 1 positive)")
        parser.add_argument("--radius", type=float, required=True,
                            help="sampling radius > 0 (3 low, 4 medium, 5 high arousal); std of the random walk")
        parser.add_argument("--axis", default="LD1", help=f"torus axis, one of {', '.join(AXES)} (default LD1)")
        parser.add_argument("--longitude", type=int, default=0, help="torus longitude 0-7 (default 0)")
        parser.add_argument("--random", action="store_true", help="random-trajectory mode instead of the torus")
        parser.add_argument("--seed", type=int, default=0, help="seed of the random walk (default 0)")
        parser.add_argument("--points", type=int, default=20, help="latent points of the random walk (default 20)")
        parser.add_argument("--format", choices=("csv", "json", "xar"), default=None,
                            help="output format (default: from the --out suffix, else json)")
        parser.add_argument("--checkpoint", default=None, help="CVAE checkpoint (default: fixtures/cvae_rebl.pt)")
        parser.add_argument("--out", default=None, help="output file (default: standard output)")

    def handle(self, *args, **o):
        try:
            text, path = generate(o["valence"], o["radius"], axis=o["axis"], longitude=o["longitude"],
                                  random=o["random"], seed=o["seed"], points=o["points"], fmt=o["format"],
                                  checkpoint=o["checkpoint"], out=o["out"])
        except (SamplingError, CheckpointError, ExportError, AnimationError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(f"wrote {path}" if path else text, ending="" if not path else "\n")
