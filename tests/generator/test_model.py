"""generator.model: the paper's CVAE network (sizes, parameter count, initialisation, layers)."""
from __future__ import annotations

import math

import pytest
import torch
from torch import nn

from generator.model import CVAE, CVAEConfig, count_parameters


def test_config_defaults_are_the_papers():
    """The config's defaults are the paper's hyper-parameters, dropout as the paper's code ran it (0)."""
    c = CVAEConfig()
    assert c.input_dim == 66 and c.latent_dim == 3
    assert c.encoder_hidden == (128, 512, 512, 128) and c.decoder_hidden == (128, 512, 128)
    assert (c.dropout, c.beta, c.learning_rate, c.batch_size, c.epochs) == (0.0, 0.001, 1e-4, 64, 250)
    assert CVAEConfig.from_dict(c.to_dict()) == c


def test_parameter_count():
    """The paper's network has exactly 544,584 parameters."""
    assert count_parameters(CVAE()) == 544_584


def test_layer_shapes():
    """Encoder 66-128-512-512-128, latent 3+3, decoder 4-128-512-128, reconstruction 66."""
    m = CVAE()
    enc = [(l.in_features, l.out_features) for l in m.encoder if isinstance(l, nn.Linear)]
    dec = [(l.in_features, l.out_features) for l in m.decoder if isinstance(l, nn.Linear)]
    assert enc == [(66, 128), (128, 512), (512, 512), (512, 128)]
    assert (m.mu.in_features, m.mu.out_features) == (128, 3) == (m.logvar.in_features, m.logvar.out_features)
    assert dec == [(4, 128), (128, 512), (512, 128)]
    assert (m.reconstruction.in_features, m.reconstruction.out_features) == (128, 66)


def test_relu_then_dropout_after_each_hidden_layer():
    """With dropout 0.5 every hidden dense layer is followed by ReLU and then dropout with p = 0.5;
    by default (0) by ReLU and an Identity in dropout's place."""
    for m, check in ((CVAE(CVAEConfig(dropout=0.5)), lambda d: isinstance(d, nn.Dropout) and d.p == 0.5),
                     (CVAE(), lambda d: isinstance(d, nn.Identity))):
        for seq in (m.encoder, m.decoder):
            layers = list(seq)
            assert len(layers) % 3 == 0
            for i in range(0, len(layers), 3):
                assert isinstance(layers[i], nn.Linear)
                assert isinstance(layers[i + 1], nn.ReLU)
                assert check(layers[i + 2])


def test_xavier_uniform_initialisation():
    """Weights lie within the Xavier-uniform bound sqrt(6 / (fan_in + fan_out)); biases are 0."""
    torch.manual_seed(0)
    for layer in CVAE().modules():
        if isinstance(layer, nn.Linear):
            bound = math.sqrt(6.0 / (layer.in_features + layer.out_features))
            assert layer.weight.abs().max() <= bound
            assert layer.weight.abs().max() > 0.9 * bound  # uniform over the whole range
            assert torch.all(layer.bias == 0)


def test_forward_and_decode_shapes():
    """forward gives a (n, 66) reconstruction in [0, 1] and (n, 3) mu/logvar; decode(z, c) is (n, 66)."""
    torch.manual_seed(0)
    m = CVAE()
    x = torch.rand(10, 66)
    recon, mu, logvar = m(x)
    assert recon.shape == (10, 66) and mu.shape == logvar.shape == (10, 3)
    assert recon.min() >= 0 and recon.max() <= 1
    out = m.decode(torch.randn(5, 3) * 5, torch.full((5, 1), 0.5))
    assert out.shape == (5, 66) and out.min() >= 0 and out.max() <= 1


def test_eval_mode_is_deterministic():
    """In eval mode (no dropout, z = mu) the same input gives the same output."""
    m = CVAE().eval()
    x = torch.rand(4, 66)
    torch.testing.assert_close(m(x)[0], m(x)[0])


def test_reparameterize_uses_the_variance():
    """z = mu + exp(logvar / 2) * eps: with a tiny variance z equals mu."""
    mu = torch.ones(1000, 3)
    z = CVAE.reparameterize(mu, torch.full((1000, 3), -40.0))
    torch.testing.assert_close(z, mu)
    z = CVAE.reparameterize(torch.zeros(20000, 3), torch.zeros(20000, 3))
    assert abs(float(z.std()) - 1.0) < 0.05


def test_bad_config():
    """Out-of-range hyper-parameters and unknown fields are refused."""
    with pytest.raises(ValueError, match="dropout"):
        CVAEConfig(dropout=1.0)
    with pytest.raises(ValueError, match="unknown CVAEConfig field"):
        CVAEConfig.from_dict({"layers": 3})
