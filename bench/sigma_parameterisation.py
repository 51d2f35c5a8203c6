"""Does the paper's parameterisation of sigma matter? Train both on the same data, seeds and loop.

TFModelLib (the paper's CVAE code, ``tfmodellib/vae.py``, ``build_vae_latent_layers``) maps the
encoder output linearly onto sigma itself, uses |sigma| as the standard deviation
(z = mu + |sigma| eps) and computes log(sigma^2 + 1e-20) for the KL term. This project's encoder
outputs logvar = log(sigma^2) (the usual parameterisation, pytorch/examples' VAE). This script
trains the paper's settings (frames split, 250 epochs, no dropout, the autograd loop on one
thread) once with each, per seed, and prints validation loss, reconstruction MSE and KL per
latent dimension (the collapse report: KL < 0.01 nats = inactive).

    python bench/sigma_parameterisation.py [--seeds 0] [--epochs 250] [--variants logvar,tf] [--data DIR]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator.augment import mirror  # noqa: E402
from generator.dataset import load_rebl  # noqa: E402
from generator.model import CVAE, CVAEConfig  # noqa: E402
from generator.split import make_split  # noqa: E402
from generator.train import _loop, autograd_step, model_inputs, parse_seeds  # noqa: E402

TF_EPSILON = 1e-20  # TFModelLib's small_constant_for_numerical_stability


class SigmaCVAE(CVAE):
    """The CVAE with TFModelLib's latent layer: the ``logvar`` layer's output is sigma (linear),
    the noise is scaled by |sigma|, and logvar = log(sigma^2 + 1e-20) feeds the KL term."""

    def encode(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, sigma = super().encode(x)
        return mu, torch.log(sigma.square() + TF_EPSILON)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        h = self.encoder(x)
        mu, sigma = self.mu(h), self.logvar(h)
        logvar = torch.log(sigma.square() + TF_EPSILON)
        z = mu + sigma.abs() * torch.randn_like(mu) if self.training else mu
        return self.decode(z, x[:, self.config.n_features:]), mu, logvar


def train(model_class: type[CVAE], x_train, x_val, config: CVAEConfig, seed: int):
    torch.manual_seed(seed)
    model = model_class(config)
    return _loop(model, autograd_step(model, config), x_train, x_val, config, seed, torch.device("cpu"), progress=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0", help="comma-separated seeds (each also seeds the split)")
    parser.add_argument("--epochs", type=int, default=250, help="epochs per run (the paper's 250)")
    parser.add_argument("--variants", default="logvar,tf",
                        help="comma-separated: logvar (this project's encoder), tf (TFModelLib's linear sigma)")
    parser.add_argument("--data", default=os.environ.get("REBL_DATA", str(Path(__file__).resolve().parents[2] / "shared" / "rebl-pepper-data")),
                        help="REBL-Pepper directory")
    args = parser.parse_args()
    torch.set_num_threads(1)
    dataset = mirror(load_rebl(args.data))
    x = model_inputs(dataset)
    config = CVAEConfig(epochs=args.epochs)
    variants = {"logvar": ("logvar (this project)", CVAE),
                "tf": ("linear sigma, |sigma|, log(sigma^2+1e-20) (TFModelLib)", SigmaCVAE)}
    chosen = [v.strip() for v in args.variants.split(",")]
    unknown = [v for v in chosen if v not in variants]
    if unknown or not chosen:
        parser.error(f"--variants: unknown {', '.join(unknown)}; expected logvar and/or tf")
    rows = []
    for seed in parse_seeds(args.seeds):
        split = make_split(dataset.ids, "frames", seed)
        for name, cls in (variants[v] for v in chosen):
            result = train(cls, x[split.train], x[split.val], config, seed)
            h = result.history
            kl = " / ".join(f"{k:.3g}" for k in result.collapse.kl_per_dim)
            rows.append(f"seed {seed}  {name:56s} val loss {h['val_loss'][-1]:.5f}  val MSE {h['val_recon'][-1]:.5f}  "
                        f"KL per dimension {kl} nats  ({result.collapse.active_dims} active; {result.seconds:.0f} s)")
            print(rows[-1], flush=True)
    print("\n".join(["", f"{args.epochs} epochs, frames split, no dropout, autograd loop, 1 thread:", *rows]))


if __name__ == "__main__":
    main()
