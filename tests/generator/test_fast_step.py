"""generator.fast_step: the hand-written training step gives autograd's gradients, draws
dropout masks of the right distribution, updates as Adam does, and the fast fit is seeded and
learns."""
from __future__ import annotations

import copy

import pytest
import torch

from generator.augment import mirror
from generator.dataset import load_rebl
from generator.fast_step import ManualStep
from generator.loss import cvae_loss
from generator.model import CVAE, CVAEConfig
from generator.split import make_split
from generator.train import fit, model_inputs


class RecordingStep(ManualStep):
    """A ManualStep that keeps each dropout mask and the reparameterisation noise it drew."""

    def __init__(self, model: CVAE) -> None:
        super().__init__(model)
        self.masks: list[torch.Tensor] = []
        self.eps: list[torch.Tensor] = []

    def _masks(self, n):
        masks = super()._masks(n)
        self.masks.extend(None if m is None else m.clone() for m in masks)
        return masks

    def _noise(self, mu):
        eps = super()._noise(mu)
        self.eps.append(eps.clone())
        return eps


def autograd_gradients(model: CVAE, x: torch.Tensor, masks: list[torch.Tensor], eps: torch.Tensor,
                       beta: float) -> tuple[dict[str, torch.Tensor], float, float]:
    """The paper's forward (nn.Module layers, ReLU, dropout as the given masks, z = mu + sigma
    eps) and cvae_loss, differentiated by autograd."""
    model = copy.deepcopy(model)
    for p in model.parameters():
        p.grad = None
    dense = iter(masks)

    def mlp(seq, a):
        for m in seq:
            if isinstance(m, (torch.nn.Dropout, torch.nn.Identity)):
                mask = next(dense)
                a = a if mask is None else a * mask
            else:
                a = m(a)
        return a

    h = mlp(model.encoder, x)
    mu, logvar = model.mu(h), model.logvar(h)
    z = mu + torch.exp(0.5 * logvar) * eps
    c = x[:, model.config.n_features:]
    recon = torch.sigmoid(model.reconstruction(mlp(model.decoder, torch.cat([z, c], 1))))
    loss, rec, kl = cvae_loss(recon, x, mu, logvar, beta)
    loss.backward()
    return {name: p.grad for name, p in model.named_parameters()}, rec.detach().item(), kl.detach().item()


@pytest.fixture(scope="module")
def frames(rebl_dir):
    ds = mirror(load_rebl(rebl_dir))
    x = torch.tensor(model_inputs(ds), dtype=torch.float32)
    return x[torch.randperm(len(x), generator=torch.Generator().manual_seed(5))[:64]]


@pytest.mark.parametrize("dropout", [0.0, 0.5])
def test_gradients_are_autograds(frames, dropout):
    """On a real batch, with the masks (dropout 0.5) or none (the default, the paper's effective
    model) and the noise the step drew, every parameter's gradient and the loss terms equal those
    autograd computes through the nn.Module (to float32 rounding)."""
    torch.manual_seed(0)
    model = CVAE(CVAEConfig(dropout=dropout))
    reference = copy.deepcopy(model)
    step = RecordingStep(model)
    rec, kl = step.backward(frames)
    expected, rec_ref, kl_ref = autograd_gradients(reference, frames, step.masks, step.eps[0], model.config.beta)
    assert len(step.masks) == 7 and all((m is None) == (dropout == 0.0) for m in step.masks)
    assert float(rec) == pytest.approx(rec_ref, rel=1e-5) and float(kl) == pytest.approx(kl_ref, rel=1e-5)
    for name, p in model.named_parameters():
        scale = expected[name].abs().max().item()
        assert scale > 0, name
        torch.testing.assert_close(p.grad, expected[name], rtol=1e-4, atol=1e-5 * scale, msg=name)


def test_step_is_adam_on_those_gradients(frames):
    """One step moves every weight as torch.optim.Adam moves it given the same gradients."""
    torch.manual_seed(1)
    model = CVAE(CVAEConfig())
    reference = copy.deepcopy(model)
    step = ManualStep(model)
    state = torch.get_rng_state()
    step.backward(frames)
    grads = {name: p.grad.clone() for name, p in model.named_parameters()}
    torch.set_rng_state(state)
    step.flat.param.grad.zero_()
    step.step(frames)  # the same draws, so the same gradients, then the update
    opt = torch.optim.Adam(reference.parameters(), lr=model.config.learning_rate)
    for name, p in reference.named_parameters():
        p.grad = grads[name]
    opt.step()
    for (name, p), q in zip(model.named_parameters(), reference.parameters()):
        torch.testing.assert_close(p.data, q.data, rtol=0, atol=1e-7, msg=name)


def test_masks_keep_half_and_scale_by_two():
    """p = 0.5 masks are 0 or 2, keep each unit with probability 0.5 (within 4 standard errors
    over 2**20 units) with no bias between the bits of a byte; other rates are drawn too."""
    torch.manual_seed(2)
    masks = ManualStep(CVAE(CVAEConfig(dropout=0.5)))._masks(512)
    assert [m.shape for m in masks] == [(512, 128), (512, 512), (512, 512), (512, 128), (512, 128), (512, 512), (512, 128)]
    mask = torch.cat([m.reshape(-1) for m in masks]).view(-1, 1024)  # 2**20 units
    assert set(torch.unique(mask).tolist()) == {0.0, 2.0}
    kept = (mask > 0).double().mean().item()
    assert abs(kept - 0.5) < 4 * (0.25 / mask.numel()) ** 0.5
    assert abs((mask[:, 0] > 0).double().mean().item() - (mask[:, 7] > 0).double().mean().item()) < 0.1
    quarter = ManualStep(CVAE(CVAEConfig(dropout=0.25)))._masks(128)[1]
    assert torch.unique(quarter).tolist() == pytest.approx([0.0, 4 / 3])
    assert abs((quarter > 0).double().mean().item() - 0.75) < 0.01
    assert ManualStep(CVAE(CVAEConfig(dropout=0.0)))._masks(4) == [None] * 7


def test_subnormal_output_gradients_are_flushed(frames):
    """A saturated sigmoid (logits near -100, output about 4e-44) leaves no subnormal float in
    the gradients; the other gradients are unchanged."""
    torch.manual_seed(3)
    model = CVAE(CVAEConfig(dropout=0.0))
    with torch.no_grad():
        model.reconstruction.bias[17:] = -100.0  # the 48 LED outputs saturate
    step = ManualStep(model)
    step.backward(frames)
    g = step.flat.param.grad
    assert not ((g != 0) & (g.abs() < torch.finfo(torch.float32).tiny)).any()
    assert model.reconstruction.bias.grad[:17].abs().min() > 0


def test_fast_fit_is_seeded_and_learns(rebl_dir):
    """The default (hand-written) loop lowers the losses over a few epochs, gives the same weights for the same
    seed, and leaves the model's parameters with their own storage (no flat buffer)."""
    ds = mirror(load_rebl(rebl_dir))
    x = model_inputs(ds)
    s = make_split(ds.ids, "frames", seed=0)
    x_train, x_val = x[s.train[:512]], x[s.val[:128]]
    cfg = CVAEConfig(epochs=3)
    a = fit(x_train, x_val, cfg, seed=3, progress=False)
    b = fit(x_train, x_val, cfg, seed=3, progress=False)
    h = a.history
    assert h["train_loss"][-1] < h["train_loss"][0] and h["val_loss"][-1] < h["val_loss"][0]
    for (name, p), q in zip(a.model.state_dict().items(), b.model.state_dict().values()):
        assert torch.equal(p, q), name
    storages = {p.untyped_storage().data_ptr() for p in a.model.parameters()}
    assert len(storages) == len(list(a.model.parameters()))
    assert all(p.grad is None for p in a.model.parameters())
