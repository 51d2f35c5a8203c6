"""Train the paper's CVAE on REBL-Pepper: mirrored frames, min-max joints, valence label, split,
Adam (lr 1e-4), batch 64, 250 epochs, MSE + 0.001 * KL.

``train_cvae(data_dir, out, ...)`` is what ``python manage.py train_cvae`` calls; ``fit`` is the
training loop on prepared arrays. The same seed on the same machine (same thread count) gives
the same weights: the seed drives the split (NumPy), the initialisation, dropout and the
reparameterisation noise (torch), and the batch order (its own torch generator).
"""
from __future__ import annotations

import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
from tqdm.auto import tqdm

from generator.augment import mirror
from generator.checkpoint import save_checkpoint
from generator.collapse import CollapseReport, detect_posterior_collapse
from generator.dataset import ReblDataset, load_rebl
from generator.fast_step import ManualStep
from generator.loss import cvae_loss
from generator.model import CVAE, CVAEConfig
from generator.normalise import FEATURE_NAMES, NAOQI_SCALER, to_model_input
from generator.split import Split, make_split

# One thread for the autograd loop: its many small ops gain nothing from a second core, and on a
# shared machine OpenMP threads waiting for each other make a step up to ten times slower. The
# fast loop is mostly matrix products, which a second core does speed up (0.65 -> 0.44 s/epoch).
# Capped at 4: a (64, 512) x (512, 512) product split further leaves each thread too little
# (measured only up to the 2 cores here).
DEFAULT_THREADS = 1
_CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
FAST_THREADS = min(_CORES, 4)
HISTORY_KEYS = ("train_loss", "train_recon", "train_kl", "val_loss", "val_recon", "val_kl")


def resolve_device(device: str = "auto") -> torch.device:
    """``auto``: CUDA when present, else the CPU; ``cpu``/``cuda`` as asked."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device not in ("cpu", "cuda") and not device.startswith("cuda:"):
        raise ValueError(f"unknown device {device!r}; expected auto, cpu or cuda")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError("device cuda requested but no CUDA GPU is available")
    return torch.device(device)


@dataclass
class FitResult:
    model: CVAE
    history: dict[str, list[float]] = field(default_factory=dict)
    collapse: CollapseReport | None = None
    seconds: float = 0.0


@torch.no_grad()
def evaluate(model: CVAE, x: torch.Tensor, beta: float) -> tuple[float, float, float]:
    """(loss, reconstruction MSE, KL) of ``x`` (n, 66) in eval mode: no dropout, z = mu."""
    was_training = model.training
    model.eval()
    recon, mu, logvar = model(x)
    loss, rec, kl = cvae_loss(recon, x, mu, logvar, beta)
    model.train(was_training)
    return float(loss), float(rec), float(kl)


def fit(x_train: np.ndarray, x_val: np.ndarray, config: CVAEConfig | None = None, seed: int = 0,
        device: str = "auto", progress: bool = True, threads: int | None = None,
        fast: bool = False) -> FitResult:
    """Train a fresh CVAE on ``x_train`` (n, 66) in [0, 1], validating on ``x_val`` every epoch.

    The loop keeps the data on the device and slices each epoch's batches from one gather by a
    shuffled index tensor (no per-sample Dataset indexing and collation as in a DataLoader), and
    uses the multi-tensor (foreach) Adam: the maths of the plain DataLoader loop with
    ``torch.optim.Adam`` (same batch size, optimiser, loss), less Python per step.
    ``threads``: torch CPU threads while training (default: ``DEFAULT_THREADS`` for the autograd
    loop, ``FAST_THREADS``, every core, for the fast one); the result is reproducible for a given
    seed and thread count.
    ``fast``: the hand-written step of ``generator.fast_step`` (no autograd, one fused Adam
    kernel, dropout masks from random bits): the same model, batch size, optimiser, loss and
    mask distribution, another random stream, so the weights differ from the default loop's for
    the same seed (the committed checkpoint was made with ``fast=False``).
    """
    config = config or CVAEConfig()
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(threads or (FAST_THREADS if fast else DEFAULT_THREADS))
    try:
        return _fit(x_train, x_val, config, seed, device, progress, fast)
    finally:
        torch.set_num_threads(previous_threads)


def _fit(x_train: np.ndarray, x_val: np.ndarray, config: CVAEConfig, seed: int, device: str,
         progress: bool, fast: bool = False) -> FitResult:
    dev = resolve_device(device)
    torch.manual_seed(seed)
    model = CVAE(config).to(dev)
    if fast:
        manual = ManualStep(model)

        def step(batch: torch.Tensor) -> torch.Tensor:
            rec, kl = manual.step(batch)
            return torch.stack((rec + config.beta * kl, rec, kl))

        try:
            return _loop(model, step, x_train, x_val, config, seed, dev, progress)
        finally:
            manual.flat.release()
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate, foreach=True)

    def autograd_step(batch: torch.Tensor) -> torch.Tensor:
        recon, mu, logvar = model(batch)
        loss, rec, kl = cvae_loss(recon, batch, mu, logvar, config.beta)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        return torch.stack((loss.detach(), rec.detach(), kl.detach()))

    return _loop(model, autograd_step, x_train, x_val, config, seed, dev, progress)


def _loop(model: CVAE, step: Callable[[torch.Tensor], torch.Tensor], x_train: np.ndarray,
          x_val: np.ndarray, config: CVAEConfig, seed: int, dev: torch.device, progress: bool) -> FitResult:
    """Epochs of ``step(batch) -> (loss, reconstruction, KL)`` (which also updates the weights)
    over shuffled batches, validating after each; the progress bar shows the losses."""
    batch_order = torch.Generator().manual_seed(seed)
    xt = torch.as_tensor(np.asarray(x_train), dtype=torch.float32, device=dev)
    xv = torch.as_tensor(np.asarray(x_val), dtype=torch.float32, device=dev)
    n = xt.shape[0]
    history: dict[str, list[float]] = {k: [] for k in HISTORY_KEYS}

    start = time.perf_counter()
    bar = tqdm(range(1, config.epochs + 1), desc="train CVAE", unit="epoch", disable=not progress,
               dynamic_ncols=True, file=sys.stderr)
    for epoch in bar:
        model.train()
        perm = torch.randperm(n, generator=batch_order).to(dev)  # one shuffle per epoch, as RandomSampler
        sums = torch.zeros(3, device=dev)  # sample-weighted loss, recon, KL of the epoch
        for batch in xt[perm].split(config.batch_size):
            sums += step(batch) * batch.shape[0]
        train = (sums / n).tolist()
        val = evaluate(model, xv, config.beta)
        for key, value in zip(HISTORY_KEYS, (*train, *val)):
            history[key].append(float(value))
        bar.set_postfix(epoch=epoch, loss=f"{train[0]:.5f}", recon=f"{train[1]:.5f}", kl=f"{train[2]:.3f}",
                        val_loss=f"{val[0]:.5f}", val_recon=f"{val[1]:.5f}", refresh=False)
    seconds = time.perf_counter() - start

    model.eval()
    with torch.no_grad():
        _, mu, logvar = model(xv if xv.shape[0] else xt)
    return FitResult(model, history, detect_posterior_collapse(mu, logvar), seconds)


def model_inputs(dataset: ReblDataset) -> np.ndarray:
    """(n, 66) CVAE inputs of a dataset: normalised joints, LEDs, valence label repeated per frame."""
    return to_model_input(dataset.joints, dataset.leds, dataset.valence, NAOQI_SCALER)


def library_versions() -> dict[str, str]:
    import pandas

    return {"python": platform.python_version(), "torch": str(torch.__version__), "numpy": str(np.__version__),
            "pandas": str(pandas.__version__)}


def train_cvae(data_dir: str | Path, out: str | Path | None = None, *, epochs: int | None = None,
               seed: int = 0, split: str = "frames", device: str = "auto",
               config: CVAEConfig | None = None, mirror_eye_leds: bool = False,
               progress: bool = True, threads: int | None = None,
               fast: bool = False) -> tuple[CVAE, dict[str, Any]]:
    """Load, augment, normalise and split REBL-Pepper, train, and save a checkpoint to ``out``.

    Returns the trained model (eval mode) and the checkpoint's ``meta``. Raises
    :class:`~generator.dataset.DatasetError` for bad data and ``ValueError`` for bad arguments.
    """
    config = config or CVAEConfig()
    if epochs is not None:
        config = CVAEConfig.from_dict({**config.to_dict(), "epochs": epochs})
    dataset = mirror(load_rebl(data_dir), mirror_eye_leds=mirror_eye_leds)
    x = model_inputs(dataset)
    parts: Split = make_split(dataset.ids, split, seed, config.train_fraction)
    result = fit(x[parts.train], x[parts.val], config, seed=seed, device=device, progress=progress,
                 threads=threads, fast=fast)

    val_animations = sorted(set(dataset.ids[parts.val])) if split == "animation" else None
    meta: dict[str, Any] = {
        "feature_names": list(FEATURE_NAMES),
        "normalisation": NAOQI_SCALER.to_dict(),
        "normalisation_method": "min-max to [0, 1] with the full NAOqi joint limits; LEDs and label as is",
        "data": {"dataset": "REBL-Pepper original_animations/data_raw.csv + labels_raw.csv",
                 "sha256": dataset.sha256, "augmentation": dataset.augmentation,
                 "n_frames": dataset.n_frames, "n_animations": len(dataset.animation_ids)},
        "seed": seed,
        "split": {"kind": split, "train_fraction": config.train_fraction, "n_train": int(parts.train.size),
                  "n_val": int(parts.val.size), "val_animations": val_animations},
        "device": str(resolve_device(device)),
        "threads": threads or (FAST_THREADS if fast else DEFAULT_THREADS),
        "fast_loop": fast,
        "history": result.history,
        "final": {k: result.history[k][-1] for k in HISTORY_KEYS},
        "posterior_collapse": result.collapse.to_dict(),
        "versions": library_versions(),
    }
    if progress:
        tqdm.write(f"trained {config.epochs} epochs in {result.seconds:.1f} s; validation reconstruction MSE "
                   f"{meta['final']['val_recon']:.6f}; {result.collapse.message()}", file=sys.stderr)
    if out is not None:
        save_checkpoint(out, result.model, meta)
    result.model.eval()
    return result.model, meta
