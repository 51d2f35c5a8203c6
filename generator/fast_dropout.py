"""Dropout with masks drawn eight at a time from random bytes, for the fast training loop.

Torch's CPU ``bernoulli_`` draws one random number per unit and is the largest single cost of a
training step of this small network (about a quarter of it, measured with torch.profiler). For
the paper's p = 0.5 every bit of a uniformly random byte is an independent Bernoulli(0.5) draw, so
one byte gives eight mask entries: the same distribution of masks, the same inverted-dropout
scaling, from a different random stream. No library offers this, so it is written here.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

import torch
from torch import nn

_SHIFTS = torch.arange(8, dtype=torch.uint8)


class BitDropout(nn.Module):
    """Inverted dropout with p = 0.5: in training, ``x * mask * 2`` with mask entries from random
    bits; in eval mode the identity (as ``nn.Dropout``)."""

    p = 0.5

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training:
            return x
        n = x.numel()
        random_bytes = torch.randint(0, 256, ((n + 7) // 8,), dtype=torch.uint8, device=x.device)
        bits = (random_bytes.unsqueeze(-1) >> _SHIFTS.to(x.device)) & 1  # (n/8, 8) of 0/1
        mask = bits.view(-1)[:n].view_as(x).to(x.dtype)
        return x * mask * 2.0


@contextmanager
def bit_dropout(model: nn.Module) -> Iterator[nn.Module]:
    """Within the block, every ``nn.Dropout(p=0.5)`` of ``model`` is a :class:`BitDropout`;
    the original modules are put back afterwards (dropout has no weights: the checkpoint is the
    same either way). Other dropout rates are left as they are."""
    swapped: list[tuple[nn.Module, str, nn.Module]] = []
    for parent in model.modules():
        for name, child in list(parent.named_children()):
            if isinstance(child, nn.Dropout) and child.p == 0.5:
                replacement = BitDropout()
                replacement.train(child.training)
                setattr(parent, name, replacement)
                swapped.append((parent, name, child))
    try:
        yield model
    finally:
        for parent, name, child in swapped:
            child.train(getattr(parent, name).training)
            setattr(parent, name, child)
