"""Time the paper's CVAE training configuration: the project's loop against a plain PyTorch loop.

All runs train the same model (the paper's effective CVAE: batch 64, Adam lr 1e-4, MSE + 0.001 KL,
no dropout layers) on the same 8,118 training frames of mirrored REBL-Pepper, in this process,
one after the other and alternating, for a few epochs each; it prints seconds per epoch, the
projection to 250 epochs and the speed-up (baseline time / project time); and, as the floor of
any loop of this model in torch, the time of its matrix products alone. The baseline is the
straightforward PyTorch loop: the training tensor indexed by a shuffled permutation in batches
of 64 (no DataLoader), ``nn.Module``, autograd, ``torch.optim.Adam``, on torch's default threads
and on 1. Beside it, the textbook ``DataLoader(TensorDataset, batch_size=64, shuffle=True)``
loop, whose per-batch collation costs more and so flatters a ratio against it. The project's
runs are ``train_cvae``'s default loop (the hand-written step, on ``--threads``, default 1 as
``train_cvae``) and on 2 threads, and ``--reference-loop`` (autograd) on 1. The matrix-products
floor bounds the ratio any loop can reach against the baseline: baseline time / floor time.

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
from generator.train import DEFAULT_THREADS, evaluate, fit, model_inputs  # noqa: E402

PAPER_EPOCHS = 250


def _textbook_epochs(model: CVAE, batches, x_val, config: CVAEConfig, n_train: int) -> list[float]:
    """The textbook epoch, ``config.epochs`` times: autograd and the default Adam on each batch of
    ``batches()`` (a new iterable per epoch), then the validation loss; the per-epoch training loss."""
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    xv = torch.tensor(x_val, dtype=torch.float32)
    losses = []
    for _ in range(config.epochs):
        model.train()
        total = 0.0
        for batch in batches():
            optimiser.zero_grad()
            recon, mu, logvar = model(batch)
            loss, _, _ = cvae_loss(recon, batch, mu, logvar, config.beta)
            loss.backward()
            optimiser.step()
            total += loss.item() * batch.shape[0]
        losses.append(total / n_train)
        evaluate(model, xv, config.beta)
    return losses


def baseline(x_train, x_val, config: CVAEConfig, seed: int) -> list[float]:
    """The straightforward loop: a shuffled tensor indexed in batches, autograd, Adam; returns the
    per-epoch training loss."""
    torch.manual_seed(seed)
    model = CVAE(config)
    xt = torch.tensor(x_train, dtype=torch.float32)
    shuffle = torch.Generator().manual_seed(seed)

    def batches():
        order = torch.randperm(len(xt), generator=shuffle)
        return (xt[order[start:start + config.batch_size]] for start in range(0, len(xt), config.batch_size))

    return _textbook_epochs(model, batches, x_val, config, len(x_train))


def dataloader_baseline(x_train, x_val, config: CVAEConfig, seed: int) -> list[float]:
    """The textbook loop through ``DataLoader(TensorDataset)``; returns the per-epoch training loss."""
    torch.manual_seed(seed)
    model = CVAE(config)
    loader = DataLoader(TensorDataset(torch.tensor(x_train, dtype=torch.float32)),
                        batch_size=config.batch_size, shuffle=True,
                        generator=torch.Generator().manual_seed(seed))
    return _textbook_epochs(model, lambda: (batch for (batch,) in loader), x_val, config, len(x_train))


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
    args = parser.parse_args()
    default_threads = torch.get_num_threads()

    dataset = mirror(load_rebl(args.data))
    x = model_inputs(dataset)
    split = make_split(dataset.ids, "frames", seed=0)
    x_train, x_val = x[split.train], x[split.val]
    config = CVAEConfig(epochs=args.epochs)
    assert config.dropout == 0.0 and not any(isinstance(m, torch.nn.Dropout) for m in CVAE(config).modules())
    print(f"paper's effective configuration: {len(x_train)} training frames, batch {config.batch_size}, "
          f"Adam lr {config.learning_rate}, beta {config.beta}, no dropout; {args.epochs} epochs x {args.rounds} "
          f"rounds; torch {torch.__version__}; os.cpu_count() {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}")

    def on_threads(threads: int, run) -> list[float]:
        torch.set_num_threads(threads)
        try:
            return run()
        finally:
            torch.set_num_threads(default_threads)

    def project(threads: int, reference_loop: bool = False):
        return lambda: fit(x_train, x_val, config, seed=0, device="cpu", progress=False, threads=threads,
                           reference_loop=reference_loop).history["train_loss"]

    runs = {
        "baseline": (f"straightforward loop, torch default ({default_threads} threads)",
                     lambda: on_threads(default_threads, lambda: baseline(x_train, x_val, config, seed=0))),
        "baseline1": ("straightforward loop, 1 thread",
                      lambda: on_threads(1, lambda: baseline(x_train, x_val, config, seed=0))),
        "dataloader1": ("DataLoader(TensorDataset) loop, 1 thread",
                        lambda: on_threads(1, lambda: dataloader_baseline(x_train, x_val, config, seed=0))),
        "default": (f"train_cvae default loop ({args.threads} thread(s))", project(args.threads)),
        "default2": (f"train_cvae default loop --threads {default_threads}", project(default_threads)),
        "reference": ("train_cvae --reference-loop (1 thread)", project(1, reference_loop=True)),
        "floor": (f"matrix products alone ({args.threads} thread(s))",
                  lambda: on_threads(args.threads, lambda: matmul_floor(len(x_train), config, args.epochs))),
        "floor2": (f"matrix products alone ({default_threads} threads)",
                   lambda: on_threads(default_threads, lambda: matmul_floor(len(x_train), config, args.epochs))),
    }
    times: dict[str, list[float]] = {key: [] for key in runs}
    first_loss: dict[str, float] = {}
    for _ in range(args.rounds):  # alternate, keep each one's best round (least disturbed by others)
        for key, (_, run) in runs.items():
            t = time.perf_counter()
            first_loss[key] = run()[0]
            times[key].append((time.perf_counter() - t) / args.epochs)

    best = {key: min(v) for key, v in times.items()}
    for key, (name, _) in runs.items():
        loss = "" if first_loss[key] != first_loss[key] else f"epoch-1 training loss {first_loss[key]:.6f}"
        print(f"{name:50s} {best[key]:7.3f} s/epoch   {PAPER_EPOCHS} epochs: {best[key] * PAPER_EPOCHS:7.1f} s   {loss}")
    for key in ("default", "default2"):
        base, floor = ("baseline", "floor2") if key == "default2" else ("baseline1", "floor")
        print(f"{runs[key][0]}: {best[base] / best[key]:.2f}x the straightforward (tensor-indexing) loop on the same "
              f"threads (target 2.75x); the matrix-products floor allows at most {best[base] / best[floor]:.2f}x; "
              f"{best['dataloader1'] / best[key]:.2f}x the DataLoader loop on 1 thread")
    print(f"--reference-loop: {best['baseline1'] / best['reference']:.2f}x the straightforward loop on 1 thread")
    print(f"load average {' / '.join(f'{x:.1f}' for x in os.getloadavg())} (1/5/15 min) at the end")


if __name__ == "__main__":
    main()
