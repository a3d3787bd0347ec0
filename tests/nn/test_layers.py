"""The latent DMP layer and the autoencoder."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mocapdmp.core import UnknownNameError
from mocapdmp.dmp import DiscreteDMP, RhythmicDMP
from mocapdmp.nn import Autoencoder, LatentDMP, corrupt, group_matrix


def latent_demos(D=2, T=80, K=3, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, T)[None, :, None]
    return np.sin(2 * np.pi * t * rng.uniform(0.5, 2, size=(D, 1, K)) + rng.uniform(0, 3, size=(D, 1, K)))


@pytest.mark.parametrize("fit", ["rollout", "ridge"])
def test_free_rollout_layer_equals_numpy_dmp(fit):
    z = latent_demos()
    dt = 1 / 60
    dmp = DiscreteDMP(n_bases=15, fit=fit)
    basis = dmp.setup(z.shape[1], dt)
    dmp.fit_demos(z, dt)
    sysd = dmp.system
    layer = LatentDMP(basis, dt=dt, alpha=10, beta=2.5, tau=1.0, n_dims=3, n_demos=2, fit=fit, dtype=torch.float64)
    out, w = layer(torch.tensor(z))
    np.testing.assert_allclose(w.numpy(), dmp.weights_, rtol=1e-8, atol=1e-8 * np.abs(dmp.weights_).max())
    for d in range(2):
        ref = dmp.rollout(y0=z[d, 0], yd0=np.gradient(z[d], dt, axis=0, edge_order=2)[0], goal=z[d, -1])
        np.testing.assert_allclose(out[d].numpy(), ref, atol=1e-9)
    assert sysd["goal"] == "last"


def test_rhythmic_layer_equals_numpy():
    t = np.arange(200) / 50
    z = np.stack([np.sin(2 * np.pi * t / 1.1), np.cos(2 * np.pi * t / 1.1) + 0.3 * np.sin(4 * np.pi * t / 1.1)], axis=1)[None]
    dmp = RhythmicDMP(n_bases=12)
    basis = dmp.setup(200, 1 / 50, z)
    dmp.fit_demos(z, 1 / 50)
    s = dmp.system
    layer = LatentDMP(basis, dt=s["dt"], alpha=10, beta=2.5, tau=s["tau"], n_dims=2, n_demos=1, goal="mean", dtype=torch.float64)
    out, w = layer(torch.tensor(z))
    np.testing.assert_allclose(w.numpy(), dmp.weights_, rtol=1e-8, atol=1e-8 * np.abs(dmp.weights_).max())
    ref = dmp.rollout(y0=z[0, 0], yd0=np.gradient(z[0], 1 / 50, axis=0, edge_order=2)[0], goal=z[0].mean(0))
    np.testing.assert_allclose(out[0].numpy(), ref, atol=1e-9)


def test_one_step_layer_predicts_from_own_states():
    z = latent_demos(D=1, T=60)
    dmp = DiscreteDMP(n_bases=10)
    basis = dmp.setup(60, 1 / 60)
    layer = LatentDMP(basis, dt=1 / 60, alpha=10, beta=2.5, tau=1.0, n_dims=3, n_demos=1, mode="one-step", dtype=torch.float64)
    out, _ = layer(torch.tensor(z))
    # one step ahead from the demonstration's own state is close to the demonstration
    assert np.abs(out.numpy() - z).max() < 0.05
    np.testing.assert_array_equal(out[:, 0].numpy(), z[:, 0])


def test_layer_gradcheck_and_learned_weights():
    z = torch.tensor(latent_demos(D=2, T=12, K=2), requires_grad=True)
    dmp = DiscreteDMP(n_bases=4)
    basis = dmp.setup(12, 0.05)
    for mode in ("rollout", "one-step"):
        layer = LatentDMP(basis, dt=0.05, alpha=10, beta=2.5, tau=1.0, n_dims=2, n_demos=2, mode=mode, dtype=torch.float64)
        assert torch.autograd.gradcheck(lambda x: layer(x)[0], (z,))
    learned = LatentDMP(basis, dt=0.05, alpha=10, beta=2.5, tau=1.0, n_dims=2, n_demos=2, weights="learned", dtype=torch.float64)
    assert [n for n, _ in learned.named_parameters()] == ["w"]
    assert torch.autograd.gradcheck(lambda x: learned(x)[0], (z,))
    with pytest.raises(UnknownNameError, match="one-step"):
        LatentDMP(basis, dt=0.05, alpha=10, beta=2.5, tau=1.0, n_dims=2, n_demos=2, mode="two-step")


@pytest.mark.parametrize("tied", [False, True])
@pytest.mark.parametrize("mask_input", [False, True])
def test_autoencoder_shapes(tied, mask_input):
    net = Autoencoder(7, [6, 3], tied=tied, mask_input=mask_input)
    x = torch.randn(4, 10, 7)
    z = net.encode(x)
    assert z.shape == (4, 10, 3) and net(x).shape == x.shape
    if tied:
        assert not hasattr(net, "decoder")
    if mask_input:
        assert net.encoder[0].in_features == 14


def test_noise_and_groups():
    x = torch.ones(1000, 6)
    g = torch.Generator().manual_seed(0)
    noisy, keep = corrupt("masking", x, 0.25, generator=g)
    assert abs(1 - keep.mean().item() - 0.25) < 0.03 and torch.equal(noisy, keep)
    groups = group_matrix(["a.rx", "a.ry", "b.rx", "c.rx", "c.ry", "c.rz"], [["a.rx", "a.ry"], ["c.rx", "c.ry", "c.rz"]])
    noisy, keep = corrupt("limbs", x, 1.0, generator=g, groups=groups)
    dropped = 1 - keep
    # every frame lost exactly one whole group
    assert set(map(tuple, dropped.int().tolist())) == {(1, 1, 0, 0, 0, 0), (0, 0, 0, 1, 1, 1)}
    with pytest.raises(UnknownNameError, match="masking"):
        corrupt("fog", x, 0.1)
