"""Time the paper's CVAE training configuration: the project's loop against a plain PyTorch loop.

Both train the same model (CVAE, batch 64, Adam lr 1e-4, MSE + 0.001 KL, dropout 0.5) on the
same 8,118 training frames of mirrored REBL-Pepper, in this process, one after the other and
alternating, for a few epochs each; it prints seconds per epoch, the projection to 250 epochs
and the speed-up (baseline time / project time); and, as the floor of any loop of this model in
torch, the time of its matrix products alone on the fast loop's threads. The baseline is the textbook loop:
``DataLoader(TensorDataset, batch_size=64, shuffle=True)``, ``nn.Module``, ``torch.optim.Adam``.

    python bench/train_speed.py [--epochs 4] [--rounds 2] [--data DIR] [--threads N] [--fast-threads N]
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
from generator.train import DEFAULT_THREADS, FAST_THREADS, evaluate, fit, model_inputs  # noqa: E402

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


def matmul_floor(n_train: int, config: CVAEConfig, epochs: int) -> list[float]:
    """Only the matrix products of the model's training (each dense layer's forward product, and
    backward its weight gradient and, but for the first layer, its input gradient) over the
    batches of ``epochs`` epochs: what any loop of this model in torch must spend at least.
    Returns a list of length ``epochs`` (for the table)."""
    model = CVAE(config)
    dense = [m for m in model.modules() if isinstance(m, torch.nn.Linear)]
    batches = [min(config.batch_size, n_train - i) for i in range(0, n_train, config.batch_size)]
    inputs = {m: torch.rand(config.batch_size, m.in_features) for m in dense}
    grads = {m: torch.rand(config.batch_size, m.out_features) for m in dense}
    out = {m: torch.empty_like(m.weight) for m in dense}
    with torch.no_grad():
        for _ in range(epochs):
            for n in batches:
                for m in dense:
                    torch.addmm(m.bias, inputs[m][:n], m.weight.t())
                for i, m in enumerate(reversed(dense)):
                    torch.mm(grads[m][:n].t(), inputs[m][:n], out=out[m])
                    if i < len(dense) - 1:
                        torch.mm(grads[m][:n], m.weight)
    return [float("nan")] * epochs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=4, help="epochs per timed run")
    parser.add_argument("--rounds", type=int, default=2, help="alternating baseline/project rounds")
    parser.add_argument("--data", default=os.environ.get("REBL_DATA", str(Path(__file__).resolve().parents[2] / "shared" / "rebl-pepper-data")),
                        help="REBL-Pepper directory")
    parser.add_argument("--threads", type=int, default=DEFAULT_THREADS, help="threads of the project's default loop")
    parser.add_argument("--fast-threads", type=int, default=FAST_THREADS, help="threads of the project's fast loop")
    args = parser.parse_args()
    default_threads = torch.get_num_threads()

    dataset = mirror(load_rebl(args.data))
    x = model_inputs(dataset)
    split = make_split(dataset.ids, "frames", seed=0)
    x_train, x_val = x[split.train], x[split.val]
    config = CVAEConfig(epochs=args.epochs)
    print(f"paper's configuration: {len(x_train)} training frames, batch {config.batch_size}, "
          f"Adam lr {config.learning_rate}, beta {config.beta}; {args.epochs} epochs x {args.rounds} rounds; "
          f"torch {torch.__version__}; os.cpu_count() {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}")

    def on_threads(threads: int, run) -> list[float]:
        torch.set_num_threads(threads)
        try:
            return run()
        finally:
            torch.set_num_threads(default_threads)

    def run_baseline(threads: int) -> list[float]:
        return on_threads(threads, lambda: baseline(x_train, x_val, config, seed=0))

    def run_floor(threads: int) -> list[float]:
        return on_threads(threads, lambda: matmul_floor(len(x_train), config, args.epochs))

    runs = {
        f"baseline, torch default ({default_threads} threads)": lambda: run_baseline(default_threads),
        "baseline, 1 thread": lambda: run_baseline(1),
        f"project fit ({args.threads} thread(s))":
            lambda: fit(x_train, x_val, config, seed=0, device="cpu", progress=False,
                        threads=args.threads).history["train_loss"],
        f"project fit --fast ({args.fast_threads} thread(s))":
            lambda: fit(x_train, x_val, config, seed=0, device="cpu", progress=False,
                        threads=args.fast_threads, fast=True).history["train_loss"],
        f"matrix products alone ({args.fast_threads} thread(s))": lambda: run_floor(args.fast_threads),
    }
    times: dict[str, list[float]] = {name: [] for name in runs}
    first_loss: dict[str, float] = {}
    for _ in range(args.rounds):  # alternate, keep each one's best round (least disturbed by others)
        for name, run in runs.items():
            t = time.perf_counter()
            first_loss[name] = run()[0]
            times[name].append((time.perf_counter() - t) / args.epochs)

    for name, per_epoch in times.items():
        s = min(per_epoch)
        loss = "" if first_loss[name] != first_loss[name] else f"epoch-1 training loss {first_loss[name]:.6f}"
        print(f"{name:42s} {s:7.3f} s/epoch   {PAPER_EPOCHS} epochs: {s * PAPER_EPOCHS:7.1f} s   {loss}")
    names = list(runs)
    for label, name in (("project fit", names[2]), ("project fit --fast", names[3])):
        ours = min(times[name])
        print(f"{label}: speed-up vs the straightforward loop (same process) {min(times[names[0]]) / ours:.2f}x; "
              f"vs the same loop on 1 thread {min(times[names[1]]) / ours:.2f}x; "
              f"projected 250 epochs {ours * PAPER_EPOCHS:.0f} s")
    floor = min(times[names[4]])
    print(f"the matrix products alone take {floor * PAPER_EPOCHS:.0f} s of 250 epochs here: "
          f"{floor / min(times[names[3]]):.0%} of the fast loop's time")


if __name__ == "__main__":
    main()
