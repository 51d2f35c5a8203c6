"""The paper's Conditional Variational Autoencoder (Section "CVAE network implementation").

Encoder: [x, c] (66) -> 128 -> 512 -> 512 -> 128 -> (mu, logvar), a 3-d Gaussian.
Decoder: [z, c] (4) -> 128 -> 512 -> 128 -> 66, sigmoid (the reconstruction of [x, c]).
Each hidden layer is a dense layer and ReLU (dropout after it only when ``CVAEConfig.dropout`` > 0:
the paper's effective model has none, see the field); mu and logvar are linear; weights
Xavier-uniform, biases zero. 544,584 parameters with the defaults.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

from robot.pepper import JOINT_NAMES, LED_COLUMNS


@dataclass
class CVAEConfig:
    """Network and training hyper-parameters; the defaults are the paper's."""

    n_features: int = len(JOINT_NAMES) + len(LED_COLUMNS)  # 65: 17 joints + 48 eye LEDs
    n_labels: int = 1                                       # c: the valence label
    latent_dim: int = 3
    encoder_hidden: tuple[int, ...] = (128, 512, 512, 128)
    decoder_hidden: tuple[int, ...] = (128, 512, 128)
    # The paper's effective model: TFModelLib's MLP calls tf.layers.dropout(x) without training=True,
    # which in TensorFlow 1 defaults to False, so its "dropout 0.5" returned x unchanged (never applied).
    dropout: float = 0.0
    beta: float = 0.001          # weight of the KL term
    learning_rate: float = 1e-4  # Adam
    batch_size: int = 64
    epochs: int = 250
    train_fraction: float = 0.8

    def __post_init__(self) -> None:
        # Tuples survive a JSON / checkpoint round trip as lists.
        self.encoder_hidden = tuple(int(n) for n in self.encoder_hidden)
        self.decoder_hidden = tuple(int(n) for n in self.decoder_hidden)
        if not (0.0 <= self.dropout < 1.0):
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout}")
        for name in ("n_features", "n_labels", "latent_dim", "batch_size", "epochs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if not (0.0 < self.train_fraction < 1.0):
            raise ValueError(f"train_fraction must be in (0, 1), got {self.train_fraction}")

    @property
    def input_dim(self) -> int:
        """Width of [x, c]: 66 with the defaults."""
        return self.n_features + self.n_labels

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict) -> "CVAEConfig":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown CVAEConfig field(s): {', '.join(unknown)}")
        return cls(**data)


def _mlp(sizes: list[int], dropout: float) -> nn.Sequential:
    """Dense -> ReLU -> Dropout (Identity for p = 0) for each consecutive pair of sizes."""
    layers: list[nn.Module] = []
    for n_in, n_out in zip(sizes[:-1], sizes[1:]):
        # In-place ReLU: its backward needs only its output, so the Linear output can be reused.
        # Identity keeps the module indices (encoder.3.weight, ...) of checkpoints trained with dropout.
        layers += [nn.Linear(n_in, n_out), nn.ReLU(inplace=True), nn.Dropout(dropout) if dropout > 0 else nn.Identity()]
    return nn.Sequential(*layers)


class CVAE(nn.Module):
    """``forward([x, c]) -> (reconstruction, mu, logvar)``; ``decode(z, c)`` generates."""

    def __init__(self, config: CVAEConfig | None = None) -> None:
        super().__init__()
        self.config = config = config or CVAEConfig()
        self.encoder = _mlp([config.input_dim, *config.encoder_hidden], config.dropout)
        self.mu = nn.Linear(config.encoder_hidden[-1], config.latent_dim)
        self.logvar = nn.Linear(config.encoder_hidden[-1], config.latent_dim)
        self.decoder = _mlp([config.latent_dim + config.n_labels, *config.decoder_hidden], config.dropout)
        self.reconstruction = nn.Linear(config.decoder_hidden[-1], config.input_dim)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Xavier-uniform weights (Glorot & Bengio 2010), zero biases, as Keras/TF dense layers."""
        for module in self.modules():
            if isinstance(module, nn.Linear):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)

    def encode(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x: (n, 66) [features, c] in [0, 1] -> mu (n, 3), logvar (n, 3)."""
        h = self.encoder(x)  # (n, 128)
        return self.mu(h), self.logvar(h)

    @staticmethod
    def reparameterize(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
        """z = mu + sigma * eps, eps ~ N(0, I) (Kingma & Welling 2013); (n, 3)."""
        return mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """z: (n, 3) latent, c: (n, 1) valence in [0, 1] -> (n, 66) in [0, 1]."""
        return torch.sigmoid(self.reconstruction(self.decoder(torch.cat([z, c], dim=1))))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """x: (n, 66) with c in the last column(s) -> reconstruction (n, 66), mu, logvar (n, 3)."""
        mu, logvar = self.encode(x)
        z = self.reparameterize(mu, logvar) if self.training else mu
        c = x[:, self.config.n_features:]
        return self.decode(z, c), mu, logvar


def count_parameters(model: nn.Module) -> int:
    """Trainable parameters: 544,584 for the paper's CVAE."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
