"""Train the paper's CVAE on REBL-Pepper: mirrored frames, min-max joints, valence label, split,
Adam (lr 1e-4), batch 64, 250 epochs, MSE + 0.001 * KL.

``train_cvae(data_dir, out, ...)`` trains one seed, ``train_best_seed`` several (what
``python manage.py train_cvae`` calls); ``fit`` is the training loop on prepared arrays. The same
seed with the same thread count gives the same weights: the seed drives the split (NumPy), the
initialisation, dropout (if any) and the reparameterisation noise (torch), and the batch order
(its own torch generator).
"""
from __future__ import annotations

import platform
import re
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
from generator.split import SPLITS, Split, make_split

# One thread unless told (--threads): then what the default command computes does not depend on
# the machine's core count, and a shared machine cannot stall it. On 2 oversubscribed
# cores (load average 16) two threads' OpenMP barriers made an epoch of the hand-written step take
# 125 s instead of ~2 s; on an idle machine two threads speed its matrix products up ~1.5x.
DEFAULT_THREADS = 1
HISTORY_KEYS = ("train_loss", "train_recon", "train_kl", "val_loss", "val_recon", "val_kl")


DEFAULT_DEVICE = "cpu"  # the paper's configuration: the committed checkpoint was trained on the CPU


def resolve_device(device: str = DEFAULT_DEVICE) -> torch.device:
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
        device: str = DEFAULT_DEVICE, progress: bool = True, threads: int | None = None,
        reference_loop: bool = False) -> FitResult:
    """Train a fresh CVAE on ``x_train`` (n, 66) in [0, 1], validating on ``x_val`` every epoch.

    Both loops keep the data on the device and slice each epoch's batches from one gather by a
    shuffled index tensor (no per-sample Dataset indexing and collation as in a DataLoader): the
    batches of the plain DataLoader loop (same batch size, optimiser, loss), less Python per step.
    By default each step is the hand-written one of ``generator.fast_step`` (forward, backward and
    one fused Adam kernel, no autograd); ``reference_loop=True`` runs autograd through the
    ``nn.Module`` with the multi-tensor (foreach) ``torch.optim.Adam`` instead. Without dropout
    (the default) both draw the same random numbers and compute the same maths; they differ by
    float rounding only. ``threads``: torch CPU threads while training (default:
    ``DEFAULT_THREADS``, 1); the result is reproducible for a given seed and thread count.
    """
    config = config or CVAEConfig()
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(threads or DEFAULT_THREADS)
    try:
        return _fit(x_train, x_val, config, seed, device, progress, reference_loop)
    finally:
        torch.set_num_threads(previous_threads)


def _fit(x_train: np.ndarray, x_val: np.ndarray, config: CVAEConfig, seed: int, device: str,
         progress: bool, reference_loop: bool = False) -> FitResult:
    dev = resolve_device(device)
    torch.manual_seed(seed)
    model = CVAE(config).to(dev)
    if not reference_loop:
        manual = ManualStep(model)

        def step(batch: torch.Tensor) -> torch.Tensor:
            rec, kl = manual.step(batch)
            return torch.stack((rec + config.beta * kl, rec, kl))

        try:
            return _loop(model, step, x_train, x_val, config, seed, dev, progress)
        finally:
            manual.flat.release()
    return _loop(model, autograd_step(model, config), x_train, x_val, config, seed, dev, progress)


def autograd_step(model: CVAE, config: CVAEConfig):
    """The reference training step: autograd through ``model`` and the multi-tensor (foreach)
    ``torch.optim.Adam``; ``step(batch) -> (loss, reconstruction, KL)`` (a (3,) tensor)."""
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate, foreach=True)

    def step(batch: torch.Tensor) -> torch.Tensor:
        recon, mu, logvar = model(batch)
        loss, rec, kl = cvae_loss(recon, batch, mu, logvar, config.beta)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        return torch.stack((loss.detach(), rec.detach(), kl.detach()))

    return step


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


def compute_facts(device: torch.device, threads: int) -> dict[str, Any]:
    """What decides a training run's float rounding besides the code and the seed: the CPU and
    the kernels torch picks for it, the maths libraries, the thread count and the device. Two
    runs agree byte for byte only where these agree (``meta["compute"]``; README, Reproducibility)."""
    config = torch.__config__.show()
    blas = [line.strip(" -") for line in config.splitlines()
            if any(word in line for word in ("Math Kernel Library", "OpenBLAS", "MKL-DNN"))]
    blas += re.findall(r"\b(?:BLAS_INFO|LAPACK_INFO)=[^,\s]+", config)
    return {
        "device": str(device),
        "cpu": platform.processor() or platform.machine(),
        "cpu_model": _cpu_model(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),  # the ATen kernels in use: DEFAULT, AVX2, AVX512
        "torch_blas": blas,
        "numpy_blas": _numpy_blas(),
        "threads": threads,
        "interop_threads": torch.get_num_interop_threads(),
        "cuda": torch.version.cuda,
    }


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _numpy_blas() -> str:
    """numpy's BLAS (name and version), from ``numpy.show_config``'s build information."""
    try:
        info = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        return f"{info.get('name', '?')} {info.get('version', '')}".strip()
    except (TypeError, KeyError, AttributeError):  # numpy < 1.26 has no mode="dicts"
        return "unknown"


def parse_seeds(text: str) -> list[int]:
    """``"0,1,2"`` -> ``[0, 1, 2]``; ValueError naming the problem for an empty list, a value that
    is not an integer or a seed given twice."""
    parts = [p.strip() for p in str(text).split(",")]
    if not any(parts):
        raise ValueError("--seeds: give at least one seed, e.g. --seeds 0,1,2")
    seeds: list[int] = []
    for part in parts:
        try:
            seed = int(part)
        except ValueError:
            raise ValueError(f"--seeds: {part!r} is not an integer (expected comma-separated integers, "
                             f"e.g. 0,1,2)") from None
        if seed < 0:
            raise ValueError(f"--seeds: {seed} is negative (seeds are integers >= 0)")
        if seed in seeds:
            raise ValueError(f"--seeds: seed {seed} is given twice")
        seeds.append(seed)
    return seeds


def _config_with(config: CVAEConfig | None, epochs: int | None, dropout: float | None) -> CVAEConfig:
    """``config`` (default: the paper's) with ``epochs`` and ``dropout`` replaced when given;
    ValueError for a value out of range (dropout outside [0, 1), epochs < 1)."""
    data = (config or CVAEConfig()).to_dict()
    if epochs is not None:
        data["epochs"] = epochs
    if dropout is not None:
        data["dropout"] = float(dropout)
    return CVAEConfig.from_dict(data)


def inactive_warning(collapse: CollapseReport) -> str | None:
    """The loud warning for latent dimensions whose KL is below the threshold (None when all are active)."""
    inactive = [f"LD{i + 1} ({k:.2g} nats)" for i, k in enumerate(collapse.kl_per_dim) if k <= collapse.threshold]
    if not inactive:
        return None
    return (f"WARNING: latent dimension(s) {', '.join(inactive)} below {collapse.threshold} nats: collapsed to "
            f"the prior, so the decoder ignores them and tori around or along them generate near-identical "
            f"animations; train another seed (--seeds 0,1,2 keeps the best with every dimension active)")


def train_cvae(data_dir: str | Path, out: str | Path | None = None, *, epochs: int | None = None,
               seed: int = 0, split: str = "frames", device: str = DEFAULT_DEVICE,
               config: CVAEConfig | None = None, dropout: float | None = None, mirror_eye_leds: bool = False,
               progress: bool = True, threads: int | None = None,
               reference_loop: bool = False) -> tuple[CVAE, dict[str, Any]]:
    """Load, augment, normalise and split REBL-Pepper, train, and save a checkpoint to ``out``.

    Returns the trained model (eval mode) and the checkpoint's ``meta``. ``dropout`` (in [0, 1))
    trains with real inverted dropout instead of the paper's effective 0. When a latent dimension
    ends below 0.01 nats of KL, ``meta["warnings"]`` says so and the warning goes to stderr.
    Raises :class:`~generator.dataset.DatasetError` for bad data and ``ValueError`` for bad
    arguments, before anything is trained or written.
    """
    return train_best_seed(data_dir, out, [seed], epochs=epochs, split=split, device=device, config=config,
                           dropout=dropout, mirror_eye_leds=mirror_eye_leds, progress=progress, threads=threads,
                           reference_loop=reference_loop)


def train_best_seed(data_dir: str | Path, out: str | Path | None, seeds: list[int], *, epochs: int | None = None,
                    split: str = "frames", device: str = DEFAULT_DEVICE, config: CVAEConfig | None = None,
                    dropout: float | None = None, mirror_eye_leds: bool = False, progress: bool = True,
                    threads: int | None = None, reference_loop: bool = False) -> tuple[CVAE, dict[str, Any]]:
    """Train one model per seed (each exactly what ``train_cvae(seed=s)`` trains: the seed drives
    the split too) and save the one with every latent dimension active and the lowest final
    validation loss; if none has every dimension active, the lowest validation loss, with a
    warning. ``meta["seed_selection"]`` holds a row per seed (seed, losses, KL per dimension,
    active dimensions, chosen) for the table ``train_cvae`` prints.
    """
    if not seeds:
        raise ValueError("give at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct, got {seeds}")
    config = _config_with(config, epochs, dropout)
    if threads is not None and threads < 1:
        raise ValueError(f"threads must be a positive integer, got {threads}")
    dev = resolve_device(device)
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}")
    dataset = mirror(load_rebl(data_dir), mirror_eye_leds=mirror_eye_leds)
    x = model_inputs(dataset)

    runs: list[tuple[FitResult, dict[str, Any]]] = []
    for seed in seeds:
        if progress and len(seeds) > 1:
            tqdm.write(f"seed {seed} ({len(runs) + 1} of {len(seeds)})", file=sys.stderr)
        parts: Split = make_split(dataset.ids, split, seed, config.train_fraction)
        result = fit(x[parts.train], x[parts.val], config, seed=seed, device=str(dev), progress=progress,
                     threads=threads, reference_loop=reference_loop)
        runs.append((result, _meta(dataset, config, seed, split, parts, dev, threads, reference_loop, result)))
        if progress:
            tqdm.write(f"trained {config.epochs} epochs in {result.seconds:.1f} s; validation reconstruction MSE "
                       f"{runs[-1][1]['final']['val_recon']:.6f}; {result.collapse.message()}", file=sys.stderr)

    table = [{"seed": m["seed"], "val_loss": m["final"]["val_loss"], "val_recon": m["final"]["val_recon"],
              "val_kl": m["final"]["val_kl"], "kl_per_dim": list(r.collapse.kl_per_dim),
              "active_dims": r.collapse.active_dims, "seconds": r.seconds, "chosen": False} for r, m in runs]
    best = choose_seed(table)
    table[best]["chosen"] = True
    result, meta = runs[best]
    warnings = [w for w in [inactive_warning(result.collapse)] if w]
    if len(seeds) > 1:
        meta["seed_selection"] = {
            "rule": "every latent dimension active (KL > 0.01 nats), then the lowest final validation loss",
            "seeds": table}
        if table[best]["active_dims"] < len(table[best]["kl_per_dim"]):
            warnings.append(f"WARNING: no seed of {seeds} has every latent dimension active; kept seed "
                            f"{meta['seed']}, the lowest validation loss")
    meta["inactive_dims"] = [f"LD{i + 1}" for i, k in enumerate(result.collapse.kl_per_dim)
                             if k <= result.collapse.threshold]
    meta["warnings"] = warnings
    for warning in warnings:
        tqdm.write(warning, file=sys.stderr)
    if out is not None:
        save_checkpoint(out, result.model, meta)
    result.model.eval()
    return result.model, meta


def choose_seed(rows: list[dict[str, Any]]) -> int:
    """Index of the row to keep: among rows with every latent dimension active the lowest
    ``val_loss``; if there is none, the lowest ``val_loss`` of all (ties: the first)."""
    all_active = [i for i, r in enumerate(rows) if r["active_dims"] == len(r["kl_per_dim"])]
    return min(all_active or range(len(rows)), key=lambda i: (rows[i]["val_loss"], i))


def seed_table(rows: list[dict[str, Any]]) -> str:
    """The ``seed_selection`` rows as a plain-text table, the kept seed marked."""
    lines = [f"{'seed':>6} {'val loss':>10} {'val MSE':>10} {'val KL':>8}  {'KL per dimension (nats)':<24} "
             f"{'active':>6} {'s':>6}  kept"]
    for r in rows:
        kl = " / ".join(f"{k:.3g}" for k in r["kl_per_dim"])
        lines.append(f"{r['seed']:>6} {r['val_loss']:>10.6f} {r['val_recon']:>10.6f} {r['val_kl']:>8.3f}  {kl:<24} "
                     f"{r['active_dims']:>4}/{len(r['kl_per_dim'])} {r['seconds']:>6.0f}  {'<-' if r['chosen'] else ''}")
    return "\n".join(lines)


def _meta(dataset: ReblDataset, config: CVAEConfig, seed: int, split: str, parts: Split, dev: torch.device,
          threads: int | None, reference_loop: bool, result: FitResult) -> dict[str, Any]:
    val_animations = sorted(set(dataset.ids[parts.val])) if split == "animation" else None
    return {
        "feature_names": list(FEATURE_NAMES),
        "normalisation": NAOQI_SCALER.to_dict(),
        "normalisation_method": "min-max to [0, 1] with the full NAOqi joint limits; LEDs and label as is",
        "data": {"dataset": "REBL-Pepper original_animations/data_raw.csv + labels_raw.csv",
                 "sha256": dataset.sha256, "augmentation": dataset.augmentation,
                 "n_frames": dataset.n_frames, "n_animations": len(dataset.animation_ids)},
        "seed": seed,
        "split": {"kind": split, "train_fraction": config.train_fraction, "n_train": int(parts.train.size),
                  "n_val": int(parts.val.size), "val_animations": val_animations},
        "device": str(dev),
        "threads": threads or DEFAULT_THREADS,
        "compute": compute_facts(dev, threads or DEFAULT_THREADS),
        "loop": "reference (autograd)" if reference_loop else "hand-written step (generator/fast_step.py)",
        "history": result.history,
        "final": {k: result.history[k][-1] for k in HISTORY_KEYS},
        "posterior_collapse": result.collapse.to_dict(),
        "versions": library_versions(),
    }
