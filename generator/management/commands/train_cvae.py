"""``python manage.py train_cvae``: train the paper's CVAE on REBL-Pepper and save a checkpoint."""
from django.core.management.base import BaseCommand, CommandError

from generator.dataset import DatasetError
from generator.split import SPLITS
from generator.train import DEFAULT_DEVICE, parse_seeds, seed_table, train_best_seed


class Command(BaseCommand):
    help = "Train the CVAE (the paper's effective settings by default) and write a self-describing checkpoint."

    def add_arguments(self, parser):
        parser.add_argument("--data", required=True, help="REBL-Pepper directory (holds original_animations/)")
        parser.add_argument("--out", required=True, help="checkpoint file to write, e.g. fixtures/cvae_rebl.pt")
        parser.add_argument("--epochs", type=int, default=None, help="epochs (default: the paper's 250)")
        seeds = parser.add_mutually_exclusive_group()
        seeds.add_argument("--seed", type=int, default=None,
                           help="seed of split, initialisation, noise, batches (default 0)")
        seeds.add_argument("--seeds", default=None,
                           help="comma-separated seeds, e.g. 0,1,2: train one model per seed, keep the one with "
                                "every latent dimension active and the lowest validation loss, print a table")
        parser.add_argument("--dropout", type=float, default=None,
                            help="train with real dropout of this rate in [0, 1) (default 0: the paper's "
                                 "effective model, whose TensorFlow dropout was never applied)")
        parser.add_argument("--split", choices=SPLITS, default="frames",
                            help="frames: the paper's shuffled 80%% split; animation: whole animations")
        parser.add_argument("--device", default=DEFAULT_DEVICE,
                            help="cpu (default: the paper's configuration, as the committed checkpoint was trained), "
                                 "cuda, or auto (CUDA when present); another device trains a statistically "
                                 "equivalent model, not the same bytes")
        parser.add_argument("--threads", type=int, default=None,
                            help="torch CPU threads (default 1: results independent of the core count; reproducible per seed and thread count)")
        parser.add_argument("--reference-loop", action="store_true",
                            help="train with autograd and torch.optim.Adam instead of the hand-written step "
                                 "(generator/fast_step.py); the same maths, slower")
        parser.add_argument("--mirror-leds", action="store_true", help="also mirror the eye LEDs (off in the paper)")

    def handle(self, *args, **opts):
        try:
            seeds = parse_seeds(opts["seeds"]) if opts["seeds"] is not None else [opts["seed"] or 0]
            _, meta = train_best_seed(opts["data"], opts["out"], seeds, epochs=opts["epochs"],
                                      dropout=opts["dropout"], split=opts["split"], device=opts["device"],
                                      threads=opts["threads"], mirror_eye_leds=opts["mirror_leds"],
                                      reference_loop=opts["reference_loop"], progress=opts["verbosity"] > 0)
        except (DatasetError, ValueError, OSError) as exc:
            raise CommandError(str(exc)) from exc
        if "seed_selection" in meta:
            self.stdout.write(seed_table(meta["seed_selection"]["seeds"]))
        for warning in meta["warnings"]:
            self.stderr.write(self.style.ERROR(warning))
        final = meta["final"]
        self.stdout.write(f"wrote {opts['out']} (seed {meta['seed']}): validation loss {final['val_loss']:.6f}, "
                          f"reconstruction MSE {final['val_recon']:.6f}, KL {final['val_kl']:.4f}")
