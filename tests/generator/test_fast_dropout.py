"""generator.fast_dropout and the fast training loop: same mask distribution, restored modules,
seeded, and it learns."""
from __future__ import annotations

import torch
from torch import nn

from generator.augment import mirror
from generator.dataset import load_rebl
from generator.fast_dropout import BitDropout, bit_dropout
from generator.model import CVAE, CVAEConfig
from generator.split import make_split
from generator.train import fit, model_inputs


def test_bit_dropout_keeps_half_and_scales_by_two():
    """In training a BitDropout keeps each unit with probability 0.5 (here within 4 standard
    errors over 2**20 units), doubles what it keeps, and is the identity in eval mode."""
    torch.manual_seed(1)
    x = torch.ones(1024, 1024)
    drop = BitDropout().train()
    y = drop(x)
    assert set(torch.unique(y).tolist()) == {0.0, 2.0}
    kept = (y > 0).double().mean().item()
    assert abs(kept - 0.5) < 4 * (0.25 / x.numel()) ** 0.5
    # no bias between positions: the first and last bit of every byte are kept alike
    assert abs((y[:, 0] > 0).double().mean().item() - (y[:, 7] > 0).double().mean().item()) < 0.1
    assert torch.equal(drop.eval()(x), x)


def test_bit_dropout_gradient_is_the_mask():
    """The gradient through a BitDropout is the same mask times two."""
    torch.manual_seed(2)
    x = torch.randn(64, 37, requires_grad=True)
    y = BitDropout().train()(x)
    y.sum().backward()
    assert torch.equal(x.grad, (y != 0).float() * 2.0)


def test_bit_dropout_swaps_and_restores():
    """Inside the block every p=0.5 nn.Dropout of the CVAE is a BitDropout; afterwards the very
    same nn.Dropout modules are back, in the mode the model is in."""
    model = CVAE(CVAEConfig())
    before = [m for m in model.modules() if isinstance(m, nn.Dropout)]
    assert len(before) == 7
    with bit_dropout(model):
        assert not any(isinstance(m, nn.Dropout) for m in model.modules())
        assert sum(isinstance(m, BitDropout) for m in model.modules()) == 7
        model.eval()
    after = [m for m in model.modules() if isinstance(m, nn.Dropout)]
    assert after == before and not any(m.training for m in after)


def test_fast_fit_is_seeded_and_learns(rebl_dir):
    """The fast loop (fused Adam, bit-drawn masks) lowers the losses over a few epochs and gives
    the same weights for the same seed."""
    ds = mirror(load_rebl(rebl_dir))
    x = model_inputs(ds)
    s = make_split(ds.ids, "frames", seed=0)
    x_train, x_val = x[s.train[:512]], x[s.val[:128]]
    cfg = CVAEConfig(epochs=3)
    a = fit(x_train, x_val, cfg, seed=3, progress=False, fast=True)
    b = fit(x_train, x_val, cfg, seed=3, progress=False, fast=True)
    h = a.history
    assert h["train_loss"][-1] < h["train_loss"][0] and h["val_loss"][-1] < h["val_loss"][0]
    for (name, p), q in zip(a.model.state_dict().items(), b.model.state_dict().values()):
        assert torch.equal(p, q), name
    assert not any(isinstance(m, BitDropout) for m in a.model.modules())
