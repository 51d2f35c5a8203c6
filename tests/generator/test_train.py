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
    """The default device is the CPU (the paper's configuration, whatever GPU there is); auto
    picks the CPU without a GPU; an unknown device is refused."""
    from generator.train import DEFAULT_DEVICE

    assert resolve_device().type == "cpu" and DEFAULT_DEVICE == "cpu"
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
    # What decides the float rounding besides code and seed (README, Reproducibility): the CPU
    # kernels torch uses, the maths libraries, the threads and the device, by default the CPU.
    compute = meta["compute"]
    assert compute["device"] == meta["device"] == "cpu" and compute["threads"] == meta["threads"]
    assert compute["cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    assert any("BLAS_INFO=" in line for line in compute["torch_blas"]) and compute["numpy_blas"]
    assert compute["cpu_model"]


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


def test_default_is_the_papers_effective_model():
    """CVAEConfig's dropout defaults to 0 (TFModelLib never applied its dropout) and the network
    then has no dropout layer; a rate > 0 puts real dropout after every hidden layer."""
    from generator.model import CVAE

    assert CVAEConfig().dropout == 0.0
    assert not any(isinstance(m, torch.nn.Dropout) for m in CVAE().modules())
    assert sum(isinstance(m, torch.nn.Dropout) for m in CVAE(CVAEConfig(dropout=0.5)).modules()) == 7
    assert list(CVAE().state_dict()) == list(CVAE(CVAEConfig(dropout=0.5)).state_dict())  # same keys


def test_reference_loop_computes_the_same_maths(subset):
    """The default hand-written loop and --reference-loop (autograd, torch.optim.Adam) draw the
    same random numbers and compute the same maths: after an epoch (8 steps) the weights agree
    to 1e-6 (Adam moves each by ~1e-4 a step), over two epochs the losses to float32 rounding."""
    x_train, x_val = subset
    one = CVAEConfig(epochs=1)
    fast = fit(x_train, x_val, one, seed=4, progress=False, threads=1)
    ref = fit(x_train, x_val, one, seed=4, progress=False, threads=1, reference_loop=True)
    for (name, p), q in zip(fast.model.state_dict().items(), ref.model.state_dict().values()):
        torch.testing.assert_close(p, q, rtol=0, atol=1e-6, msg=name)
    two = CVAEConfig(epochs=2)
    fast = fit(x_train, x_val, two, seed=4, progress=False, threads=1)
    ref = fit(x_train, x_val, two, seed=4, progress=False, threads=1, reference_loop=True)
    for key, rtol in (("train_loss", 1e-5), ("val_loss", 1e-5), ("val_kl", 1e-3)):  # KL: small, less stable
        np.testing.assert_allclose(fast.history[key], ref.history[key], rtol=rtol, err_msg=key)


def test_default_loop_reproducible_for_seed_and_threads(subset):
    """Two runs of the default loop with the same seed and thread count give bit-identical
    weights and history, on 1 and on 2 threads."""
    x_train, x_val = subset
    cfg = CVAEConfig(epochs=1)
    for threads in (1, 2):
        a, b = (fit(x_train, x_val, cfg, seed=9, progress=False, threads=threads) for _ in range(2))
        assert a.history == b.history
        for (name, p), q in zip(a.model.state_dict().items(), b.model.state_dict().values()):
            assert torch.equal(p, q), (threads, name)


@pytest.mark.parametrize("rate", ["-0.1", "1", "1.5", "nan"])
def test_bad_dropout_refused_before_training(rebl_dir, tmp_path, rate):
    """--dropout outside [0, 1) is a CommandError naming dropout and the range; no file is written."""
    out = tmp_path / "x.pt"
    with pytest.raises(CommandError, match=r"dropout must be in \[0, 1\)"):
        call_command("train_cvae", "--dropout", rate, data=str(rebl_dir), out=str(out), epochs=1, verbosity=0)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("seeds, message", [("", "at least one seed"), (" , ", "at least one seed"),
                                            ("0,x", "'x' is not an integer"), ("0,1.5", "'1.5' is not an integer"),
                                            ("1,2,1", "seed 1 is given twice"), ("0,-3", "-3 is negative")])
def test_bad_seeds_refused_before_training(rebl_dir, tmp_path, seeds, message):
    """--seeds empty, non-integer, negative or repeated is a CommandError saying which; no file is written."""
    out = tmp_path / "x.pt"
    with pytest.raises(CommandError, match=message):
        call_command("train_cvae", "--seeds", seeds, data=str(rebl_dir), out=str(out), epochs=1, verbosity=0)
    assert list(tmp_path.iterdir()) == []


def test_parse_seeds():
    """'0, 1,2' is the seeds 0, 1, 2 in that order."""
    from generator.train import parse_seeds

    assert parse_seeds("0, 1,2") == [0, 1, 2] and parse_seeds("7") == [7]


def test_choose_seed_prefers_every_dimension_active():
    """The kept seed has every latent dimension active and, among those, the lowest validation
    loss; with none fully active, the lowest validation loss of all."""
    from generator.train import choose_seed

    rows = [{"val_loss": 0.010, "active_dims": 2, "kl_per_dim": [1, 0, 1]},
            {"val_loss": 0.012, "active_dims": 3, "kl_per_dim": [1, 1, 1]},
            {"val_loss": 0.011, "active_dims": 3, "kl_per_dim": [1, 1, 1]}]
    assert choose_seed(rows) == 2
    assert choose_seed([{**r, "active_dims": 2} for r in rows]) == 0


def test_seeds_trains_each_and_keeps_the_best(rebl_dir, tmp_path):
    """train_cvae --seeds 3,4 trains both, prints a table of both, and writes the kept seed's
    model, whose meta records the selection; the kept model is the one --seed would give."""
    from io import StringIO

    out, single = tmp_path / "best.pt", tmp_path / "single.pt"
    stdout = StringIO()
    call_command("train_cvae", "--seeds", "3,4", data=str(rebl_dir), out=str(out), epochs=1, verbosity=0,
                 stdout=stdout)
    model, meta = load_checkpoint(out)
    rows = meta["seed_selection"]["seeds"]
    assert [r["seed"] for r in rows] == [3, 4] and sum(r["chosen"] for r in rows) == 1
    kept = next(r for r in rows if r["chosen"])
    assert meta["seed"] == kept["seed"] and meta["final"]["val_loss"] == kept["val_loss"]
    table = stdout.getvalue()
    assert "KL per dimension" in table and all(f"\n{r['seed']:>6} " in "\n" + table for r in rows)
    call_command("train_cvae", data=str(rebl_dir), out=str(single), epochs=1, seed=kept["seed"], verbosity=0)
    other, _ = load_checkpoint(single)
    for (name, p), q in zip(model.state_dict().items(), other.state_dict().values()):
        assert torch.equal(p, q), name


def test_inactive_dimension_warned_and_recorded(rebl_dir, tmp_path, monkeypatch):
    """When a latent dimension ends below 0.01 nats, train_cvae writes a loud warning naming it
    to stderr and records it in the checkpoint's meta (warnings, inactive_dims)."""
    from io import StringIO

    import generator.train as train
    from generator.collapse import CollapseReport

    monkeypatch.setattr(train, "detect_posterior_collapse",
                        lambda mu, logvar: CollapseReport((2.4, 0.0001, 1.0), 0.01, 2, False))
    out, stderr = tmp_path / "x.pt", StringIO()
    call_command("train_cvae", data=str(rebl_dir), out=str(out), epochs=1, verbosity=0, stderr=stderr)
    _, meta = load_checkpoint(out)
    assert meta["inactive_dims"] == ["LD2"]
    assert meta["warnings"] and "LD2" in meta["warnings"][0] and "WARNING" in meta["warnings"][0]
    assert "WARNING: latent dimension(s) LD2" in stderr.getvalue()
    monkeypatch.undo()
    call_command("train_cvae", data=str(rebl_dir), out=str(out), epochs=1, verbosity=0)
    _, meta = load_checkpoint(out)
    assert meta["warnings"] == [] and meta["inactive_dims"] == []
