"""Where the committed checkpoint lies and how a checkpoint file is identified, without torch.

The study imports this on every ``quickstart`` to see whether a checkpoint's library is already
stored; loading torch for that would cost seconds and hundreds of megabytes (``generator.checkpoint``
imports torch to read and write checkpoints, and re-exports ``DEFAULT_CHECKPOINT``).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CHECKPOINT = ROOT / "fixtures" / "cvae_rebl.pt"


def checkpoint_path(path: str | Path | None = None) -> Path:
    """``path`` as a Path, the committed checkpoint when it is None."""
    return Path(path) if path is not None else DEFAULT_CHECKPOINT


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (the ``checkpoint`` column of stimuli.csv, a library version's
    key); OSError if it cannot be read."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
