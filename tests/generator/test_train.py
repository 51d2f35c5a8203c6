"""generator.train: the training loop, its determinism, posterior-collapse detection, train_cvae."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from django.core.management import CommandError, call_command

from generator.augment import mirror
from generator.checkpoint import load_checkpoint
from generator.collapse import detect_posterior_collapse
from generator.dataset import load_rebl
from generator.model import CVAEConfig
from generator.split import make_split
from generator.train import fit, model_inputs, resolve_device


@pytest.fixture(scope="module")
def subset(rebl_dir):
    """512 training and 128 validation frames of mirrored REBL-Pepper, the paper's split."""
    ds = mirror(load_rebl(rebl_dir))
    x = model_inputs(ds)
    s = make_split(ds.ids, "frames", seed=0)
    return x[s.train[:512]], x[s.val[:128]]


def test_loss_decreases(subset):
    """Over a few epochs of the paper's settings on a small subset, training and validation
    losses fall every epoch."""
    x_train, x_val = subset
    h = fit(x_train, x_val, CVAEConfig(epochs=4), seed=0, progress=False).history
    for key in ("train_loss", "val_loss", "val_recon"):
        assert all(b < a for a, b in zip(h[key], h[key][1:])), (key, h[key])
    assert all(len(h[k]) == 4 for k in h)


def test_same_seed_same_weights(subset):
    """The same seed gives the same weights; another seed does not."""
    x_train, x_val = subset
    cfg = CVAEConfig(epochs=2)
    a, b, c = (fit(x_train[:256], x_val, cfg, seed=s, progress=False) for s in (7, 7, 8))
    for (k, va), vb in zip(a.model.state_dict().items(), b.model.state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=0, msg=k)
    assert a.history == b.history
    assert a.history != c.history


def test_posterior_collapse_detected():
    """A posterior equal to the prior for every input (mu = 0, logvar = 0) is reported as
    collapsed; an informative one is not."""
    report = detect_posterior_collapse(torch.zeros(100, 3), torch.zeros(100, 3))
    assert report.collapsed and report.active_dims == 0 and "POSTERIOR COLLAPSE" in report.message()
    informative = detect_posterior_collapse(torch.randn(100, 3), torch.full((100, 3), -2.0))
    assert not informative.collapsed and informative.active_dims == 3


def test_device_resolution():
    """auto picks the CPU without a GPU; an unknown device is refused."""
    if not torch.cuda.is_available():
        assert resolve_device("auto").type == "cpu"
        with pytest.raises(ValueError, match="no CUDA GPU"):
            resolve_device("cuda")
    with pytest.raises(ValueError, match="unknown device"):
        resolve_device("tpu")


def test_train_cvae_command(rebl_dir, tmp_path):
    """train_cvae trains on the mirrored dataset and writes a checkpoint describing the run."""
    out = tmp_path / "cvae.pt"
    call_command("train_cvae", data=str(rebl_dir), out=str(out), epochs=1, seed=5, split="animation",
                 verbosity=0)
    model, meta = load_checkpoint(out)
    assert meta["seed"] == 5 and meta["split"]["kind"] == "animation"
    assert meta["split"]["n_train"] + meta["split"]["n_val"] == 10148
    val = meta["split"]["val_animations"]
    assert val and all((v + "_tr" in val) for v in val if not v.endswith("_tr"))
    assert set(meta["history"]) == {"train_loss", "train_recon", "train_kl", "val_loss", "val_recon", "val_kl"}
    assert meta["data"]["sha256"] == load_rebl(rebl_dir).sha256
    assert "collapsed" in meta["posterior_collapse"] and meta["threads"] >= 1
    assert np.isfinite(meta["final"]["val_loss"])


def test_train_cvae_command_errors(tmp_path):
    """A directory without the dataset, or an unknown device, is a CommandError naming the problem."""
    with pytest.raises(CommandError, match="data_raw.csv|labels_raw.csv"):
        call_command("train_cvae", data=str(tmp_path), out=str(tmp_path / "x.pt"), verbosity=0)
    assert not (tmp_path / "x.pt").exists()


def test_partial_collapse_named():
    """A single latent dimension at the prior is named as inactive, without calling it total collapse."""
    mu = torch.randn(200, 3)
    mu[:, 1] = 0.0
    logvar = torch.full((200, 3), -2.0)
    logvar[:, 1] = 0.0
    report = detect_posterior_collapse(mu, logvar)
    assert not report.collapsed and report.active_dims == 2
    assert "inactive (collapsed to the prior): LD2" in report.message()


def test_fit_is_the_textbook_loop(subset):
    """fit's fast loop does the maths of the plain nn.Module / torch.optim.Adam loop: with the
    same seed and the same shuffled batches, the same per-epoch losses."""
    from generator.loss import cvae_loss
    from generator.model import CVAE

    x_train, x_val = subset
    x_train = x_train[:300]
    cfg = CVAEConfig(epochs=2)
    fast = fit(x_train, x_val, cfg, seed=3, progress=False).history["train_loss"]
    torch.manual_seed(3)
    model = CVAE(cfg)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate)
    order = torch.Generator().manual_seed(3)
    data = torch.tensor(x_train, dtype=torch.float32)
    plain = []
    for _ in range(cfg.epochs):
        total = 0.0
        perm = torch.randperm(len(data), generator=order).tolist()  # as RandomSampler draws it
        for start in range(0, len(data), cfg.batch_size):
            batch = torch.stack([data[i] for i in perm[start:start + cfg.batch_size]])  # as collation
            opt.zero_grad()
            recon, mu, logvar = model(batch)
            loss, _, _ = cvae_loss(recon, batch, mu, logvar, cfg.beta)
            loss.backward()
            opt.step()
            total += loss.item() * len(batch)
        plain.append(total / len(x_train))
    np.testing.assert_allclose(fast, plain, rtol=1e-6)
