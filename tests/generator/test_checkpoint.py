"""generator.checkpoint: self-describing checkpoints, their round trip and their failures."""
from __future__ import annotations

import hashlib

import pytest
import torch

from generator.checkpoint import DEFAULT_CHECKPOINT, FORMAT, CheckpointError, load_checkpoint, save_checkpoint
from generator.model import CVAE, CVAEConfig, count_parameters
from generator.normalise import FEATURE_NAMES, NAOQI_SCALER


def meta() -> dict:
    return {"feature_names": list(FEATURE_NAMES), "normalisation": NAOQI_SCALER.to_dict(), "seed": 3,
            "history": {"train_loss": [0.1, 0.05]}}


@pytest.fixture()
def saved(tmp_path):
    torch.manual_seed(0)
    model = CVAE()
    path = save_checkpoint(tmp_path / "m.pt", model, meta())
    return model, path


def test_round_trip(saved):
    """A saved model loads in eval mode with the same weights, config, meta and outputs."""
    model, path = saved
    loaded, m = load_checkpoint(path)
    assert not loaded.training
    assert loaded.config == model.config
    assert m["seed"] == 3 and m["history"]["train_loss"] == [0.1, 0.05]
    assert m["scaler"] == NAOQI_SCALER
    z, c = torch.randn(7, 3), torch.rand(7, 1)
    torch.testing.assert_close(loaded.decode(z, c), model.eval().decode(z, c), rtol=0, atol=0)


def test_rebuild_from_config_alone(saved):
    """The file carries the config: CVAE(CVAEConfig(**ckpt['config'])) rebuilds the network."""
    _, path = saved
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == FORMAT
    CVAE(CVAEConfig.from_dict(payload["config"])).load_state_dict(payload["state_dict"])
    assert all(v.dtype == torch.float32 for v in payload["state_dict"].values())


def test_missing_file(tmp_path):
    """A missing file says so and how to make one."""
    with pytest.raises(CheckpointError, match="no such checkpoint file.*train_cvae"):
        load_checkpoint(tmp_path / "none.pt")


def test_truncated_file(saved):
    """A truncated file is reported as corrupt or truncated."""
    _, path = saved
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_checkpoint(path)


def test_corrupt_file(tmp_path):
    """Random bytes are not a checkpoint."""
    path = tmp_path / "junk.pt"
    path.write_bytes(b"not a checkpoint at all" * 100)
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_checkpoint(path)


def test_foreign_format(tmp_path):
    """A torch file of another kind (a bare state dict) is refused, naming the expected format."""
    path = tmp_path / "bare.pt"
    torch.save(CVAE().state_dict(), path)
    with pytest.raises(CheckpointError, match="expected a 'pepper-cvae/1' checkpoint"):
        load_checkpoint(path)


def test_incompatible_weights(tmp_path):
    """Weights of another network size do not load into the stored config."""
    path = tmp_path / "wrong.pt"
    model = CVAE(CVAEConfig(latent_dim=2))
    save_checkpoint(path, model, meta())
    payload = torch.load(path, weights_only=True)
    payload["config"]["latent_dim"] = 3
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="weights do not fit"):
        load_checkpoint(path)


def test_incompatible_features(tmp_path):
    """A checkpoint trained on other columns is refused."""
    path = tmp_path / "cols.pt"
    save_checkpoint(path, CVAE(), {**meta(), "feature_names": ["a", "b"]})
    with pytest.raises(CheckpointError, match="incompatible feature names"):
        load_checkpoint(path)


def test_committed_checkpoint():
    """fixtures/cvae_rebl.pt is the paper's effective CVAE (no dropout) trained 250 epochs on
    mirrored REBL-Pepper by the default loop, small, self-describing, with every latent dimension
    active and no warning."""
    assert DEFAULT_CHECKPOINT.stat().st_size < 10_000_000
    model, m = load_checkpoint()
    assert count_parameters(model) == 544_584
    assert model.config == CVAEConfig()
    assert len(m["history"]["val_recon"]) == 250
    assert m["data"]["n_frames"] == 10148 and m["data"]["augmentation"] == "mirror"
    assert m["split"]["kind"] == "frames" and m["split"]["n_train"] == 8118
    assert len(m["data"]["sha256"]) == 64 and m["versions"]["torch"].startswith("2.13.0")
    assert not m["posterior_collapse"]["collapsed"]
    assert m["posterior_collapse"]["active_dims"] == 3 and min(m["posterior_collapse"]["kl_per_dim"]) > 0.5
    assert m["inactive_dims"] == [] and m["warnings"] == []
    assert m["loop"].startswith("hand-written") and m["threads"] == 1 and m["seed"] == 0
    assert m["final"]["val_recon"] < 0.003
    assert hashlib.sha256(DEFAULT_CHECKPOINT.read_bytes()).hexdigest()  # readable bytes
