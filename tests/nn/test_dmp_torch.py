"""The torch DMP equals the numpy reference; gradients are right."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mocapdmp import dmp as npdmp
from mocapdmp.nn import dmp as tdmp

KW = dict(dt=1 / 120, alpha=10.0, beta=2.5)


@pytest.fixture()
def batch():
    rng = np.random.default_rng(3)
    return {
        "y0": rng.normal(size=(6, 4)),
        "yd0": rng.normal(size=(6, 4)),
        "g": rng.normal(size=(6, 4)),
        "f": rng.normal(size=(6, 90, 4)) * 100,
    }


@pytest.mark.parametrize(("dtype", "rtol"), [(torch.float64, 1e-12), (torch.float32, 2e-5)])
def test_rollout_equals_numpy(batch, dtype, rtol):
    ref = npdmp.rollout_matrix(batch["y0"], batch["yd0"], batch["g"], batch["f"], tau=1.2, **KW)
    t = {k: torch.tensor(v, dtype=dtype) for k, v in batch.items()}
    got = tdmp.rollout_matrix(t["y0"], t["yd0"], t["g"], t["f"], tau=1.2, **KW)
    loop = tdmp.rollout_loop(t["y0"], t["yd0"], t["g"], t["f"], tau=1.2, **KW)
    scale = np.abs(ref).max()
    np.testing.assert_allclose(got.numpy(), ref, rtol=0, atol=rtol * scale)
    np.testing.assert_allclose(loop.numpy(), ref, rtol=0, atol=rtol * scale * 10)
    assert got.dtype == dtype


def test_target_force_and_fits_equal_numpy(walk_120):
    from mocapdmp.core import joint_channels

    y = walk_120.select(joint_channels(walk_120.values, walk_120.channels)).values[:200]
    demos = np.stack([y, y[::-1]])
    T = demos.shape[1]
    f_np = npdmp.target_force(demos, 1 / 120, alpha=10, beta=2.5)
    f_t = tdmp.target_force(torch.tensor(demos), 1 / 120, alpha=10, beta=2.5)
    np.testing.assert_allclose(f_t.numpy(), f_np, rtol=1e-12, atol=1e-9)
    s = npdmp.canonical_phase(T, 1 / 120)
    c = npdmp.gaussian_centres(20, (T - 1) / 120)
    h = npdmp.gaussian_widths(c)
    basis, psi = npdmp.gaussian_basis(s, c, h), npdmp.gaussian_basis(s, c, h, normalise=False)
    problem = npdmp.FitProblem(y=demos, goal=demos[:, -1], basis=basis, psi=psi, xi=None, dt=1 / 120, alpha=10, beta=2.5, tau=1.0)
    for method in ("rollout", "ridge", "lwr"):
        w_np = npdmp.fit_weights(method, problem)
        w_t = tdmp.fit_weights(method, torch.tensor(demos), torch.tensor(basis), psi=torch.tensor(psi), **KW)
        np.testing.assert_allclose(w_t.numpy(), w_np, rtol=1e-7, atol=1e-7 * np.abs(w_np).max())


def test_gradcheck_rollout_and_closed_form_fit():
    torch.manual_seed(0)
    T, C, N = 12, 2, 4
    y0 = torch.randn(3, C, dtype=torch.float64, requires_grad=True)
    yd0 = torch.randn(3, C, dtype=torch.float64, requires_grad=True)
    g = torch.randn(3, C, dtype=torch.float64, requires_grad=True)
    f = torch.randn(3, T, C, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a, b, c, d: tdmp.rollout_matrix(a, b, c, d, **KW), (y0, yd0, g, f))
    s = npdmp.canonical_phase(T, 1 / 120)
    c = npdmp.gaussian_centres(N, (T - 1) / 120)
    basis = torch.tensor(npdmp.gaussian_basis(s, c, npdmp.gaussian_widths(c)))
    y = torch.randn(2, T, C, dtype=torch.float64, requires_grad=True)
    for method in ("rollout", "ridge"):
        assert torch.autograd.gradcheck(lambda z: tdmp.fit_weights(method, z, basis, regularization=1e-3, **KW), (y,))


def test_unknown_fit_lists_valid():
    from mocapdmp.core import UnknownNameError

    with pytest.raises(UnknownNameError, match="rollout"):
        tdmp.fit_weights("magic", torch.zeros(1, 5, 1), torch.zeros(5, 2), **KW)
