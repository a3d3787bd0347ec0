"""The numpy forward pass equals the torch autoencoder's, for every way a configuration shapes the network."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mocapdmp.core import DataError, UnknownNameError
from mocapdmp.nn import ACTIVATIONS, Autoencoder
from mocapdmp.nn.forward import ACTIVATION_NAMES, FrozenAutoencoder

NETWORKS = {
    "tanh": dict(layers=(9, 5, 3)),
    "softsign": dict(layers=(9, 3), activation="softsign"),
    "sin": dict(layers=(9, 3), activation="sin"),
    "tied": dict(layers=(9, 5, 3), tied=True),
    "mask input": dict(layers=(9, 3), mask_input=True),
    "tied, mask input": dict(layers=(9, 5, 3), tied=True, mask_input=True),
    "one layer": dict(layers=(2,)),
}
C = 7
# float32 products of a few terms each, the order of the sums BLAS picks: a few ulp of values of order 1
ATOL = 2e-6


def torch_net(seed: int, layers, **kw) -> Autoencoder:  # type: ignore[no-untyped-def]
    torch.manual_seed(seed)
    net = Autoencoder(C, layers, **kw)
    with torch.no_grad():  # biases away from their zero start, so that they are tested too
        for p in net.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return net.eval()


@pytest.mark.parametrize("name", list(NETWORKS))
@pytest.mark.parametrize("scale", [1.0, 0.6])
def test_encode_and_decode_equal_the_torch_module(name, scale):
    net = torch_net(0, **NETWORKS[name])
    net.input_scale = scale
    frozen = FrozenAutoencoder.of(net)
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 11, C)).astype(np.float32)
    mask = rng.random((4, 11, C)) > 0.3
    xt = torch.as_tensor(x)
    with torch.no_grad():
        for m in (None, mask):
            mt = None if m is None else torch.as_tensor(m)
            z_ref = net.encode(xt, mt).numpy()
            z = frozen.encode(x, m)
            assert z.dtype == np.float32 and z.shape == (4, 11, net.latent)
            np.testing.assert_allclose(z, z_ref, rtol=0, atol=ATOL)
        zs = rng.normal(size=(13, net.latent)).astype(np.float32)
        out = frozen.decode(zs)
        assert out.dtype == np.float32 and out.shape == (13, C)
        np.testing.assert_allclose(out, net.decode(torch.as_tensor(zs)).numpy(), rtol=0, atol=ATOL)


def test_the_activations_are_the_torch_modules():
    assert tuple(ACTIVATIONS) == ACTIVATION_NAMES


def test_weights_that_do_not_fit_are_one_data_error():
    state = {k: v.numpy() for k, v in torch_net(0, layers=(9, 3)).state_dict().items()}
    with pytest.raises(DataError, match=r"missing: decoder\.1\.bias"):
        FrozenAutoencoder(C, (9, 3), {k: v for k, v in state.items() if k != "decoder.1.bias"})
    with pytest.raises(DataError, match=r"unexpected: extra"):
        FrozenAutoencoder(C, (9, 3), {**state, "extra": np.zeros(3)})
    with pytest.raises(DataError, match=r"encoder\.0\.weight should have shape \(9, 7\)"):
        FrozenAutoencoder(C, (9, 3), {**state, "encoder.0.weight": np.zeros((9, 8))})
    with pytest.raises(UnknownNameError):
        FrozenAutoencoder(C, (9, 3), state, activation="relu")


@pytest.mark.parametrize("name", list(NETWORKS))
def test_decode_vjp_is_the_torch_gradient(name):
    """The pullback equals torch's autograd through the same network in float64."""
    net = torch_net(0, **NETWORKS[name]).double()
    frozen = FrozenAutoencoder.of(net)
    rng = np.random.default_rng(2)
    z = rng.normal(size=(6, net.latent))
    g = rng.normal(size=(6, C))
    x, pullback = frozen.decode_vjp(z)
    zt = torch.tensor(z, requires_grad=True)
    out = net.decode(zt)
    (out * torch.as_tensor(g)).sum().backward()
    # the weights are float32 in both (copied as such); the arithmetic is float64 in both
    np.testing.assert_allclose(x, out.detach().numpy(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(pullback(g), zt.grad.numpy(), rtol=0, atol=1e-12)
