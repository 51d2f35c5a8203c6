"""Time the paper's CVAE training configuration: the project's loop against a plain PyTorch loop.

Both train the same model (CVAE, batch 64, Adam lr 1e-4, MSE + 0.001 KL, dropout 0.5) on the
same 8,118 training frames of mirrored REBL-Pepper, in this process, one after the other and
alternating, for a few epochs each; it prints seconds per epoch, the projection to 250 epochs
and the speed-up (baseline time / project time). The baseline is the textbook loop:
``DataLoader(TensorDataset, batch_size=64, shuffle=True)``, ``nn.Module``, ``torch.optim.Adam``.

    python bench/train_speed.py [--epochs 4] [--rounds 2] [--data DIR] [--threads N]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader, TensorDataset

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator.augment import mirror  # noqa: E402
from generator.dataset import load_rebl  # noqa: E402
from generator.loss import cvae_loss  # noqa: E402
from generator.model import CVAE, CVAEConfig  # noqa: E402
from generator.split import make_split  # noqa: E402
from generator.train import evaluate, fit, model_inputs  # noqa: E402

PAPER_EPOCHS = 250


def baseline(x_train, x_val, config: CVAEConfig, seed: int) -> list[float]:
    """The straightforward loop; returns the per-epoch training loss."""
    torch.manual_seed(seed)
    model = CVAE(config)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    loader = DataLoader(TensorDataset(torch.tensor(x_train, dtype=torch.float32)),
                        batch_size=config.batch_size, shuffle=True,
                        generator=torch.Generator().manual_seed(seed))
    xv = torch.tensor(x_val, dtype=torch.float32)
    losses = []
    for _ in range(config.epochs):
        model.train()
        total = 0.0
        for (batch,) in loader:
            optimiser.zero_grad()
            recon, mu, logvar = model(batch)
            loss, _, _ = cvae_loss(recon, batch, mu, logvar, config.beta)
            loss.backward()
            optimiser.step()
            total += loss.item() * batch.shape[0]
        losses.append(total / len(x_train))
        evaluate(model, xv, config.beta)
    return losses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=4, help="epochs per timed run")
    parser.add_argument("--rounds", type=int, default=2, help="alternating baseline/project rounds")
    parser.add_argument("--data", default=os.environ.get("REBL_DATA", str(Path(__file__).resolve().parents[2] / "shared" / "rebl-pepper-data")),
                        help="REBL-Pepper directory")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)

    dataset = mirror(load_rebl(args.data))
    x = model_inputs(dataset)
    split = make_split(dataset.ids, "frames", seed=0)
    x_train, x_val = x[split.train], x[split.val]
    config = CVAEConfig(epochs=args.epochs)
    print(f"paper's configuration: {len(x_train)} training frames, batch {config.batch_size}, "
          f"Adam lr {config.learning_rate}, beta {config.beta}; {args.epochs} epochs x {args.rounds} rounds; "
          f"torch {torch.__version__}, {torch.get_num_threads()} threads")

    times = {"baseline": [], "project": []}
    for _ in range(args.rounds):
        t = time.perf_counter()
        base_losses = baseline(x_train, x_val, config, seed=0)
        times["baseline"].append((time.perf_counter() - t) / args.epochs)
        t = time.perf_counter()
        ours = fit(x_train, x_val, config, seed=0, device="cpu", progress=False)
        times["project"].append((time.perf_counter() - t) / args.epochs)

    base, ours_s = min(times["baseline"]), min(times["project"])
    print(f"same maths: epoch-1 training loss baseline {base_losses[0]:.6f}, project {ours.history['train_loss'][0]:.6f}")
    for name, s in (("baseline (DataLoader loop)", base), ("project (generator.train.fit)", ours_s)):
        print(f"{name:32s} {s:7.3f} s/epoch   {PAPER_EPOCHS} epochs: {s * PAPER_EPOCHS:7.1f} s")
    print(f"speed-up (baseline / project, same process): {base / ours_s:.2f}x")


if __name__ == "__main__":
    main()
