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


@pytest.mark.parametrize("tau", [1.0, 0.4])
def test_layer_rollout_solves_the_ode(tau):
    """Independent of the numpy DMP and its exact discretisation: the layer's rollout against scipy's ODE solver.

    ``tau^2 ydd = alpha (beta (g - y) - tau yd) + f(t)`` with the forcing term
    the layer used, held linear between frames, integrated by RK45 to 1e-11.
    """
    from scipy.integrate import solve_ivp

    z = latent_demos(D=2, T=50, K=2, seed=4)
    dt, alpha, beta = 1 / 30, 10.0, 2.5
    dmp = DiscreteDMP(n_bases=8)
    basis = dmp.setup(50, dt)
    layer = LatentDMP(basis, dt=dt, alpha=alpha, beta=beta, tau=tau, n_dims=2, n_demos=2, dtype=torch.float64)
    out, w = layer(torch.tensor(z))
    force = basis @ w.numpy()  # (T, K), the same weights for both demonstrations
    t_frames = np.arange(50) * dt
    for d in range(2):
        y0, g = z[d, 0], z[d, -1]
        yd0 = (-1.5 * z[d, 0] + 2.0 * z[d, 1] - 0.5 * z[d, 2]) / dt

        def rhs(t, x, g=g):  # type: ignore[no-untyped-def]
            y, yd = x[:2], x[2:]
            f = np.array([np.interp(t, t_frames, force[:, k]) for k in range(2)])
            return np.concatenate([yd, (alpha * (beta * (g - y) - tau * yd) + f) / tau**2])

        sol = solve_ivp(rhs, (0, t_frames[-1]), np.concatenate([y0, yd0]), t_eval=t_frames, rtol=1e-11, atol=1e-12,
                        max_step=dt / 4)  # fmt: skip
        np.testing.assert_allclose(out[d].numpy(), sol.y[:2].T, rtol=0, atol=1e-7 * np.abs(z).max())


def test_target_force_equals_numpy():
    from mocapdmp.dmp import target_force as np_target_force
    from mocapdmp.nn.layers import target_force

    z = latent_demos(D=2, T=40, K=3, seed=2)
    goal = z.mean(axis=1)
    for g in (None, goal):
        ref = np_target_force(z, 1 / 40, alpha=10, beta=2.5, tau=0.7, goal=g)
        got = target_force(torch.tensor(z), 1 / 40, alpha=10, beta=2.5, tau=0.7, goal=None if g is None else torch.tensor(g))
        np.testing.assert_allclose(got.numpy(), ref, rtol=1e-12, atol=1e-9)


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
