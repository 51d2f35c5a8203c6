"""An untrained CVAE saved as a real checkpoint: what the library tests decode when they need a model
but not the committed one's behaviour."""
from __future__ import annotations

from pathlib import Path

import torch

from generator.checkpoint import save_checkpoint
from generator.model import CVAE, CVAEConfig
from generator.normalise import FEATURE_NAMES, NAOQI_SCALER


def random_checkpoint(path: Path, seed: int = 0) -> Path:
    """Seeded Xavier weights, the NAOqi normalisation limits and the dataset's feature names."""
    torch.manual_seed(seed)
    meta = {"feature_names": list(FEATURE_NAMES), "normalisation": NAOQI_SCALER.to_dict()}
    return save_checkpoint(path, CVAE(CVAEConfig()), meta)
