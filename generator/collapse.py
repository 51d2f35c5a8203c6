"""Posterior-collapse detection (the paper's footnote: the KL term becomes almost zero).

A latent dimension is *active* when its KL divergence from the prior, averaged over the data,
is above a threshold; the posterior has collapsed when no dimension is active, i.e. q(z|x, c)
is the prior for every input and the decoder ignores z.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import torch

KL_THRESHOLD = 0.01  # nats per dimension; below this a dimension carries (almost) no information


@dataclass(frozen=True)
class CollapseReport:
    """Per-dimension mean KL (nats), the active dimensions and the verdict."""

    kl_per_dim: tuple[float, ...]
    threshold: float
    active_dims: int
    collapsed: bool

    def message(self) -> str:
        dims = ", ".join(f"{k:.3g}" for k in self.kl_per_dim)
        if self.collapsed:
            return (f"POSTERIOR COLLAPSE: every latent dimension's KL is below {self.threshold} nats "
                    f"({dims}); the decoder ignores z, generated animations will not vary")
        inactive = [f"LD{i + 1}" for i, k in enumerate(self.kl_per_dim) if k <= self.threshold]
        note = f"; inactive (collapsed to the prior): {', '.join(inactive)}" if inactive else ""
        return (f"no posterior collapse: {self.active_dims}/{len(self.kl_per_dim)} latent dimensions "
                f"active (KL {dims} nats){note}")

    def to_dict(self) -> dict:
        return {**asdict(self), "kl_per_dim": list(self.kl_per_dim)}


@torch.no_grad()
def detect_posterior_collapse(mu: torch.Tensor, logvar: torch.Tensor,
                              threshold: float = KL_THRESHOLD) -> CollapseReport:
    """mu, logvar: (n, d) encoder outputs over a data set -> the report."""
    kl = (-0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp())).mean(dim=0)  # (d,) nats
    per_dim = tuple(float(k) for k in kl.cpu())
    active = sum(k > threshold for k in per_dim)
    return CollapseReport(per_dim, threshold, active, active == 0)
