"""Self-describing CVAE checkpoints: the model can be rebuilt from the file alone.

A checkpoint is a ``torch.save`` dict with ``format`` (``FORMAT``), ``config``
(:class:`CVAEConfig` fields), ``state_dict`` (float32 weights) and ``meta``: normalisation
limits, feature names, SHA-256 of the training data, seed, split, per-epoch history (train and
validation loss, reconstruction, KL), posterior-collapse verdict and library versions.
Loaded with ``weights_only=True``: a checkpoint can hold no code.
"""
from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from generator.checkpoint_file import DEFAULT_CHECKPOINT, checkpoint_path  # noqa: F401 (DEFAULT_CHECKPOINT: a public name here too)
from generator.model import CVAE, CVAEConfig
from generator.normalise import FEATURE_NAMES, JointScaler

FORMAT = "pepper-cvae/1"


class CheckpointError(ValueError):
    """A file that is not a usable CVAE checkpoint (missing, corrupt, truncated, incompatible)."""


def save_checkpoint(path: str | Path, model: CVAE, meta: dict[str, Any]) -> Path:
    """Write ``model`` (weights as float32) and ``meta`` to ``path`` atomically (temp + rename)."""
    path = Path(path)
    state = {k: v.detach().to("cpu", torch.float32).clone() for k, v in model.state_dict().items()}
    payload = {"format": FORMAT, "config": model.config.to_dict(), "state_dict": state, "meta": meta}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(buffer.getvalue())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; a checkpoint is a shareable artefact
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_checkpoint(path: str | Path | None = None, device: str = "cpu") -> tuple[CVAE, dict[str, Any]]:
    """Rebuild the CVAE (in eval mode) and return it with the checkpoint's ``meta``.

    ``path`` defaults to :data:`DEFAULT_CHECKPOINT`. ``meta["scaler"]`` is the
    :class:`~generator.normalise.JointScaler` built from the stored limits.
    """
    path = checkpoint_path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file (train one with `python manage.py train_cvae`)")
    try:
        payload = torch.load(path, map_location=device, weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, EOFError, UnpicklingError, ... for bad bytes
        detail = (str(exc).splitlines() or ["no detail"])[0][:200]
        raise CheckpointError(f"{path}: not a readable checkpoint, corrupt or truncated "
                              f"({type(exc).__name__}: {detail})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{path}: expected a {FORMAT!r} checkpoint, found format {found!r}")
    for key in ("config", "state_dict", "meta"):
        if key not in payload:
            raise CheckpointError(f"{path}: checkpoint lacks {key!r}")
    try:
        config = CVAEConfig.from_dict(dict(payload["config"]))
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: incompatible config ({exc})") from None
    meta = dict(payload["meta"])
    if list(meta.get("feature_names", [])) != list(FEATURE_NAMES):
        raise CheckpointError(f"{path}: incompatible feature names (expected the 65 dataset columns and "
                              f"'valence', in dataset order)")
    try:
        meta["scaler"] = JointScaler.from_dict(meta["normalisation"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: bad normalisation limits ({exc})") from None
    model = CVAE(config)
    try:
        model.load_state_dict(payload["state_dict"])
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not fit the configured network ({str(exc).splitlines()[0]})") from None
    model.to(device).eval()
    return model, meta
