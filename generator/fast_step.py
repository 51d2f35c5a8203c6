"""The CVAE's training step written out by hand: forward, backward and Adam, no autograd.

Why by hand: for this small network (batch 64, layers of at most 512 units) the matrix products
are about half of an autograd step on this 2-core machine; the rest is autograd's bookkeeping
(~40 recorded and ~80 replayed small ops), per-parameter optimiser work and ``bernoulli_``.
``torch.compile`` (inductor, torch 2.13) was measured slower here (1.57 s/epoch against 0.90,
after 37 s of compiling). No library fuses an MLP's training step on a CPU, so it is written
here in torch ops, and ``tests/generator/test_fast_step.py`` checks its gradients against
autograd's.

The maths is the paper's (``generator.model``, ``generator.loss``): the same layers, ReLU then
inverted dropout, the reparameterisation, the sigmoid reconstruction, MSE + beta * KL, and
``torch.optim.Adam`` (its fused kernel) on the same gradients. What differs is how:

- the parameters live in one flat buffer (the model's parameters and gradients become views of
  it), so Adam, which is element-wise, runs as one kernel on one tensor;
- dropout masks for p = 0.5 come eight at a time from random bytes: every bit of a uniform byte
  is an independent Bernoulli(0.5) draw (the same mask distribution, another random stream);
- the output gradient's subnormal floats (below 1.2e-38: the sigmoid of very negative logits,
  LED channels whose target is 0) are set to zero before the backward products, which run
  several times slower on subnormals. TensorFlow, the paper's library, trains with
  flush-to-zero on in all its CPU kernels.
"""
from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from generator.model import CVAE

_TINY = torch.finfo(torch.float32).tiny  # the smallest normal float32

Layer = tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]  # weight, bias, their gradients


class FlatParameters:
    """The model's parameters as views of one flat buffer, their gradients as views of another.

    ``layers``: (weight, bias, weight gradient, bias gradient) per dense layer in forward order,
    the latent ``mu`` and ``logvar`` layers as one (2 * latent, 128) layer (their rows adjacent),
    so that one product gives both.
    """

    def __init__(self, model: CVAE) -> None:
        self.model = model
        groups = ([[m] for m in model.encoder if isinstance(m, nn.Linear)] + [[model.mu, model.logvar]]
                  + [[m] for m in model.decoder if isinstance(m, nn.Linear)] + [[model.reconstruction]])
        blocks = {(i, kind): torch.cat([getattr(m, kind).detach() for m in g])
                  for kind in ("weight", "bias") for i, g in enumerate(groups)}
        self.param = nn.Parameter(torch.cat([b.reshape(-1) for b in blocks.values()]))
        self.param.grad = torch.zeros_like(self.param)
        views, offset = {}, 0
        for key, block in blocks.items():
            n = block.numel()
            views[key] = (self.param.data[offset:offset + n].view(block.shape),
                          self.param.grad[offset:offset + n].view(block.shape))
            i, kind = key
            start = 0
            for m in groups[i]:  # the module's own parameter becomes a view of the buffer
                p = getattr(m, kind)
                p.data = views[key][0][start:start + m.out_features]
                p.grad = views[key][1][start:start + m.out_features]
                start += m.out_features
            offset += n
        self.layers: list[Layer] = []
        for i in range(len(groups)):
            (w, grad_w), (b, grad_b) = views[(i, "weight")], views[(i, "bias")]
            self.layers.append((w, b, grad_w, grad_b))

    def release(self) -> None:
        """Give every parameter its own storage again and drop the gradients."""
        for p in self.model.parameters():
            p.data = p.data.clone()
            p.grad = None


class ManualStep:
    """``step(x) -> (reconstruction MSE, KL)`` of a batch ``x`` (n, 66), after updating the
    weights with Adam; ``backward(x)`` computes the same gradients without the update."""

    def __init__(self, model: CVAE) -> None:
        config = model.config
        self.flat = FlatParameters(model)
        self.optimiser = torch.optim.Adam([self.flat.param], lr=config.learning_rate, fused=True)
        n_encoder = len(config.encoder_hidden)
        layers = self.flat.layers
        self.encoder, self.latent = layers[:n_encoder], layers[n_encoder]
        self.decoder, self.output = layers[n_encoder + 1:-1], layers[-1]
        self.beta, self.dropout = config.beta, config.dropout
        self.n_features, self.latent_dim = config.n_features, config.latent_dim
        scale = 1.0 / (1.0 - config.dropout)
        bits = (torch.arange(256).unsqueeze(1) >> torch.arange(8)) & 1  # (256, 8): byte b's bits
        self._byte_masks = (bits.to(torch.float32) * scale).to(self.flat.param.device)
        self._units = [*config.encoder_hidden, *config.decoder_hidden]

    def _masks(self, n: int) -> list[torch.Tensor | None]:
        """Inverted-dropout masks for a batch of ``n``, one (n, units) per hidden layer in forward
        order: 0 (dropped) or 1 / (1 - p) (kept); None for p = 0. For p = 0.5 all of a step's
        masks come from one draw of random bytes, eight units per byte."""
        if self.dropout == 0.0:
            return [None] * len(self._units)
        device = self.flat.param.device
        total = n * sum(self._units)
        if self.dropout == 0.5 and total % 8 == 0:
            random_bytes = torch.randint(0, 256, (total // 8,), device=device)
            flat = F.embedding(random_bytes, self._byte_masks).view(-1)
        else:
            flat = (torch.rand(total, device=device) >= self.dropout).to(torch.float32).mul_(1.0 / (1.0 - self.dropout))
        return [m.view(n, units) for m, units in zip(flat.split([n * u for u in self._units]), self._units)]

    def _noise(self, mu: torch.Tensor) -> torch.Tensor:
        """The reparameterisation's eps ~ N(0, I), (n, latent)."""
        return torch.randn_like(mu)

    @staticmethod
    def _hidden(a: torch.Tensor, layer: Layer, mask: torch.Tensor | None) -> torch.Tensor:
        """Dense, ReLU, dropout: ``relu(a @ w.T + b) * mask``."""
        w, b = layer[0], layer[1]
        out = torch.addmm(b, a, w.t()).relu_()
        return out if mask is None else out.mul_(mask)

    @staticmethod
    def _hidden_backward(g: torch.Tensor, out: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        """The gradient by a hidden layer's dense output from the one by its ``out``: through the
        mask, and zero where the ReLU was off (``out`` > 0 exactly where pre-activation > 0 and
        the unit was kept; where it was dropped the mask zeroes it anyway)."""
        return torch.ops.aten.threshold_backward(g if mask is None else g.mul_(mask), out, 0.0)

    @staticmethod
    def _dense_backward(g: torch.Tensor, a: torch.Tensor, layer: Layer, to_input: bool = True) -> torch.Tensor | None:
        """Write the gradients of a dense layer with input ``a`` and output gradient ``g``; return
        the gradient by ``a`` (None when not needed)."""
        w, _, grad_w, grad_b = layer
        torch.mm(g.t(), a, out=grad_w)
        torch.sum(g, 0, out=grad_b)
        return torch.mm(g, w) if to_input else None

    @torch.no_grad()
    def backward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Forward and backward of MSE + beta * KL on ``x``; the gradients land in ``flat``."""
        n, k = x.shape[0], self.latent_dim
        masks = self._masks(n)
        encoder: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]] = []  # (input, output, mask)
        a = x
        for layer, mask in zip(self.encoder, masks):
            out = self._hidden(a, layer, mask)
            encoder.append((a, out, mask))
            a = out
        h = a                                                   # (n, 128)
        latent = torch.addmm(self.latent[1], h, self.latent[0].t())
        mu, logvar = latent[:, :k], latent[:, k:]               # (n, k) each
        std = torch.exp(0.5 * logvar)
        eps = self._noise(mu)
        a = torch.cat([torch.addcmul(mu, std, eps), x[:, self.n_features:]], 1)  # [z, c]
        decoder = []
        for layer, mask in zip(self.decoder, masks[len(self.encoder):]):
            out = self._hidden(a, layer, mask)
            decoder.append((a, out, mask))
            a = out
        recon = torch.sigmoid(torch.addmm(self.output[1], a, self.output[0].t()))  # (n, 66)
        diff = (recon - x).view(-1)
        rec = torch.dot(diff, diff) / diff.numel()
        var = std * std
        kl = (mu * mu + var - logvar - 1.0).sum() * (0.5 / n)

        # d(MSE)/d(logits); subnormals flushed (see the module docstring)
        g = torch.ops.aten.sigmoid_backward(diff.view_as(x), recon).mul_(2.0 / diff.numel())
        g = torch.where(g.abs() < _TINY, 0.0, g)
        g = self._dense_backward(g, a, self.output)
        for (a_in, out, mask), layer in zip(reversed(decoder), reversed(self.decoder)):
            g = self._dense_backward(self._hidden_backward(g, out, mask), a_in, layer)
        dz, c = g[:, :k], self.beta / n                          # d/dz; KL's weight per sample
        d_mu = dz + c * mu
        d_logvar = dz * eps * std * 0.5 + (var - 1.0) * (0.5 * c)
        g = self._dense_backward(torch.cat([d_mu, d_logvar], 1), h, self.latent)
        for i in range(len(self.encoder) - 1, -1, -1):
            a_in, out, mask = encoder[i]
            g = self._dense_backward(self._hidden_backward(g, out, mask), a_in, self.encoder[i], to_input=i > 0)
        return rec, kl

    def step(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        rec, kl = self.backward(x)
        self.optimiser.step()
        return rec, kl
