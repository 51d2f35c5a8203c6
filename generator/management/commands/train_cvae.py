"""``python manage.py train_cvae``: train the paper's CVAE on REBL-Pepper and save a checkpoint."""
from django.core.management.base import BaseCommand, CommandError

from generator.dataset import DatasetError
from generator.split import SPLITS
from generator.train import train_cvae


class Command(BaseCommand):
    help = "Train the CVAE (the paper's settings by default) and write a self-describing checkpoint."

    def add_arguments(self, parser):
        parser.add_argument("--data", required=True, help="REBL-Pepper directory (holds original_animations/)")
        parser.add_argument("--out", required=True, help="checkpoint file to write, e.g. fixtures/cvae_rebl.pt")
        parser.add_argument("--epochs", type=int, default=None, help="epochs (default: the paper's 250)")
        parser.add_argument("--seed", type=int, default=0, help="seed of split, initialisation, dropout, batches")
        parser.add_argument("--split", choices=SPLITS, default="frames",
                            help="frames: the paper's shuffled 80%% split; animation: whole animations")
        parser.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda")
        parser.add_argument("--threads", type=int, default=None,
                            help="torch CPU threads (default: 1, or every core with --fast)")
        parser.add_argument("--fast", action="store_true",
                            help="the hand-written training step (generator/fast_step.py): same maths, "
                                 "another random stream for the dropout masks")
        parser.add_argument("--mirror-leds", action="store_true", help="also mirror the eye LEDs (off in the paper)")

    def handle(self, *args, **opts):
        try:
            _, meta = train_cvae(opts["data"], opts["out"], epochs=opts["epochs"], seed=opts["seed"],
                                 split=opts["split"], device=opts["device"], threads=opts["threads"],
                                 mirror_eye_leds=opts["mirror_leds"], fast=opts["fast"], progress=opts["verbosity"] > 0)
        except (DatasetError, ValueError, OSError) as exc:
            raise CommandError(str(exc)) from exc
        final = meta["final"]
        self.stdout.write(f"wrote {opts['out']}: validation loss {final['val_loss']:.6f}, "
                          f"reconstruction MSE {final['val_recon']:.6f}, KL {final['val_kl']:.4f}")
