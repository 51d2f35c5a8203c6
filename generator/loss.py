"""The CVAE loss: MSE reconstruction + beta * KL (the paper's Eq. for the CVAE, beta-VAE weighting).

As in TFModelLib (the code the paper's CVAE was adapted from): the reconstruction error is the
mean squared error over all elements of the batch, the KL divergence of the diagonal Gaussian
posterior from N(0, I) is summed over the latent dimensions and averaged over the batch
(Kingma & Welling 2013, Appendix B).
"""
from __future__ import annotations

import torch


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """Mean over the batch of KL(N(mu, exp(logvar)) || N(0, I)), nats; mu, logvar (n, d)."""
    return (-0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp()).sum(dim=1)).mean()


def cvae_loss(recon: torch.Tensor, target: torch.Tensor, mu: torch.Tensor, logvar: torch.Tensor,
              beta: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(loss, reconstruction MSE, KL) for a batch; recon, target (n, 66) in [0, 1]."""
    reconstruction = torch.nn.functional.mse_loss(recon, target)
    kl = kl_divergence(mu, logvar)
    return reconstruction + beta * kl, reconstruction, kl
