"""The flat-parameter optimisers: Adam and Adadelta equal torch.optim's, L-BFGS against the two-loop recursion and known minima."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mocapdmp.core import DataError
from mocapdmp.models.training.optim import LBFGS, FlatParams, TorchStep


def small_net(seed: int = 0, dtype: torch.dtype = torch.float32) -> torch.nn.Sequential:
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(4, 7), torch.nn.Tanh(), torch.nn.Linear(7, 3)).to(dtype)


def test_flat_params_are_views_and_gradients_accumulate_in_place():
    net = small_net()
    before = [p.detach().clone() for p in net.parameters()]
    flat = FlatParams(list(net.parameters()))
    assert flat.flat.numel() == sum(p.numel() for p in before) == 4 * 7 + 7 + 7 * 3 + 3
    for p, b in zip(net.parameters(), before):
        torch.testing.assert_close(p.detach(), b)  # same values, now stored in the flat vector
    flat.flat.add_(1.0)
    for p, b in zip(net.parameters(), before):
        torch.testing.assert_close(p.detach(), b + 1.0)
    x = torch.randn(5, 4)
    flat.zero_grad()
    net(x).square().sum().backward()
    ref = small_net()
    with torch.no_grad():
        for r, b in zip(ref.parameters(), before):
            r.copy_(b + 1.0)
    ref(x).square().sum().backward()
    torch.testing.assert_close(flat.grad, torch.cat([r.grad.reshape(-1) for r in ref.parameters()]))
    # per-parameter arrays (torch.optim's layout) and back
    state = {"step": torch.tensor(3.0), "exp_avg": torch.arange(flat.flat.numel(), dtype=torch.float32)}
    arrays = flat.per_param(state)
    assert arrays["1.exp_avg"].shape == (7,) and arrays["0.exp_avg"].shape == (7, 4) and float(arrays["3.step"]) == 3.0
    back = flat.from_per_param(arrays, ["step", "exp_avg"])
    torch.testing.assert_close(back["exp_avg"], state["exp_avg"])
    with pytest.raises(DataError, match="does not fit"):
        flat.from_per_param({**arrays, "2.exp_avg": np.zeros(5)}, ["exp_avg"])
    with pytest.raises(DataError, match="lacks 'exp_avg_sq'"):
        flat.from_per_param(arrays, ["exp_avg_sq"])


@pytest.mark.parametrize(("method", "lr"), [("adam", 1e-3), ("adam", 1e-2), ("adadelta", 0.1), ("adadelta", 1.0)])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_torch_step_on_the_flat_vector_equals_torch_optim_on_each_tensor(method, lr, dtype):
    """Training's TorchStep (torch's update functions on FlatParams' one vector) equals torch.optim's class on each tensor: the same steps, and its state in torch's per-tensor layout."""
    ours, theirs = small_net(1, dtype), small_net(1, dtype)
    flat = FlatParams(list(ours.parameters()))
    flat.flat.grad = flat.grad
    opt = TorchStep(flat.flat, method, lr)
    ref = (torch.optim.Adam if method == "adam" else torch.optim.Adadelta)(theirs.parameters(), lr=lr)
    x = torch.randn(16, 4, generator=torch.Generator().manual_seed(2)).to(dtype)
    for _ in range(50):
        flat.zero_grad()
        ours(x).sin().sum().backward()
        opt.step()
        ref.zero_grad()
        theirs(x).sin().sum().backward()
        ref.step()
    tol = {"rtol": 1e-5, "atol": 1e-6} if dtype == torch.float32 else {"rtol": 1e-12, "atol": 1e-14}
    for a, b in zip(ours.parameters(), theirs.parameters()):
        torch.testing.assert_close(a, b, **tol)
    arrays = flat.per_param(opt.state)
    keys = ("exp_avg", "exp_avg_sq") if method == "adam" else ("square_avg", "acc_delta")
    for i, p in enumerate(theirs.parameters()):
        st = ref.state[p]
        assert set(st) == {"step", *keys}
        for key in keys:
            np.testing.assert_allclose(arrays[f"{i}.{key}"], st[key].numpy(), rtol=1e-5, atol=1e-10)
        assert float(arrays[f"{i}.step"]) == float(st["step"]) == 50
        assert opt.state["step"].dtype == st["step"].dtype


def test_torch_step_needs_a_gradient_and_a_known_method():
    t = torch.zeros(3)
    with pytest.raises(ValueError, match="unknown method"):
        TorchStep(t, "sgd", 0.1)
    with pytest.raises(ValueError, match="no gradient"):
        TorchStep(t, "adam", 0.1).step()


def test_training_adam_does_not_import_the_compiler():
    """Constructing torch.optim.Adam imports torch._dynamo (about 1 s of a command's start-up, benchmarks/adam.py); training's steps do not."""
    import subprocess
    import sys

    code = (
        "import sys, torch\n"
        "from mocapdmp.models.training.optim import TorchStep\n"
        "p = torch.zeros(4, requires_grad=True); p.grad = torch.ones(4)\n"
        "s = TorchStep(p, 'adam', 0.1); s.step(); TorchStep(p, 'adadelta', 0.1).step()\n"
        "assert float(p[0]) < 0, p\n"
        "print('torch._dynamo' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def two_loop(g: np.ndarray, S: list[np.ndarray], Y: list[np.ndarray]) -> np.ndarray:
    """H g by Nocedal and Wright's algorithm 7.4 (the reference)."""
    q = g.copy()
    alphas = []
    for s, y in zip(reversed(S), reversed(Y)):
        a = (s @ q) / (s @ y)
        q -= a * y
        alphas.append(a)
    q *= (S[-1] @ Y[-1]) / (Y[-1] @ Y[-1])
    for s, y, a in zip(S, Y, reversed(alphas)):
        b = (y @ q) / (s @ y)
        q += (a - b) * s
    return q


def test_compact_inverse_hessian_equals_the_two_loop_recursion():
    rng = np.random.default_rng(0)
    n, m = 30, 6
    A = rng.normal(size=(n, n))
    A = A @ A.T + n * np.eye(n)  # a convex quadratic's Hessian: s'y > 0 for every pair
    x = torch.zeros(n, dtype=torch.float64)
    flat = FlatParams([torch.nn.Parameter(x)])
    opt = LBFGS(flat, memory=m)
    S, Y = [], []
    g = torch.as_tensor(rng.normal(size=n))
    opt.g = g.clone()
    for _ in range(m + 3):  # more pairs than the memory holds: the oldest go
        s = torch.as_tensor(rng.normal(size=n))
        y = torch.as_tensor(A @ s.numpy())
        g = g + y
        opt.accept(s, y, g)
        opt.g = g.clone()
        S, Y = (S + [s.numpy()])[-m:], (Y + [y.numpy()])[-m:]
        np.testing.assert_allclose(opt.inverse_hessian_times_gradient().numpy(), two_loop(g.numpy(), S, Y), rtol=1e-9)


def minimise(fn, x0: np.ndarray, evaluations: int, memory: int = 10) -> tuple[LBFGS, list[float]]:
    """Run L-BFGS for at most ``evaluations``; returns it and the accepted loss after each evaluation."""
    x = torch.nn.Parameter(torch.as_tensor(x0, dtype=torch.float64))
    flat = FlatParams([x])
    opt = LBFGS(flat, memory=memory)
    accepted = []
    for _ in range(evaluations):
        flat.zero_grad()
        loss = fn(x)
        loss.backward()
        opt.observe(float(loss.detach()), flat.grad)
        accepted.append(opt.loss)
        if opt.converged:
            break
    opt.restore()
    return opt, accepted


def test_lbfgs_finds_the_minimum_of_rosenbrock():
    def rosenbrock(x):
        return (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2

    opt, _ = minimise(rosenbrock, np.array([-1.2, 1.0]), 300)
    np.testing.assert_allclose(opt.x.numpy(), [1.0, 1.0], atol=1e-6)
    assert opt.loss < 1e-12


def test_lbfgs_solves_a_quadratic_and_never_goes_uphill():
    rng = np.random.default_rng(1)
    n = 40
    Q = rng.normal(size=(n, n))
    A = torch.as_tensor(Q @ Q.T / n + np.diag(np.linspace(0.1, 10, n)))
    b = torch.as_tensor(rng.normal(size=n))
    exact = torch.linalg.solve(A, b)

    def quad(x):
        return 0.5 * x @ A @ x - b @ x

    opt, accepted = minimise(quad, np.zeros(n), 400, memory=20)
    torch.testing.assert_close(opt.x, exact, rtol=1e-6, atol=1e-6)
    best = float(quad(exact))
    assert opt.loss == pytest.approx(best, abs=1e-10)
    assert np.all(np.diff(accepted) <= 0)  # a rejected trial keeps the iterate
    # condition number 16: gradient descent with the best fixed step needs about 150 evaluations for 1e-8
    first = next(i for i, f in enumerate(accepted) if f - best < 1e-8 * abs(best))
    assert first < 50


def test_lbfgs_rejects_a_non_finite_trial_and_backtracks():
    calls = {"n": 0}

    def blows_up_once(x):
        calls["n"] += 1
        f = ((x - 3.0) ** 2).sum()
        return f * float("inf") if calls["n"] == 2 else f

    opt, _ = minimise(blows_up_once, np.zeros(3), 60)
    np.testing.assert_allclose(opt.x.numpy(), [3.0, 3.0, 3.0], atol=1e-6)


def test_lbfgs_refuses_a_non_finite_start():
    with pytest.raises(DataError, match="before the first step"):
        minimise(lambda x: (x * float("nan")).sum(), np.ones(2), 5)


def test_lbfgs_finds_the_minimum_scipy_finds_on_a_small_network_fit():
    """The same least-squares fit of a small tanh network: this L-BFGS and scipy's L-BFGS-B reach the same loss."""
    from scipy.optimize import minimize

    net = small_net(3)
    flat = FlatParams(list(net.parameters()))
    x = torch.randn(32, 4, generator=torch.Generator().manual_seed(5))
    y = torch.sin(x.sum(dim=1, keepdim=True)).expand(-1, net(x).shape[1])

    def loss_at(v: np.ndarray) -> tuple[float, np.ndarray]:
        with torch.no_grad():
            flat.flat.copy_(torch.as_tensor(v, dtype=flat.flat.dtype))
        flat.zero_grad()
        loss = ((net(x) - y) ** 2).mean()
        loss.backward()
        return float(loss.detach()), flat.grad.detach().double().numpy().copy()

    x0 = flat.flat.detach().double().numpy().copy()
    ref = minimize(loss_at, x0, jac=True, method="L-BFGS-B", options={"maxiter": 3000, "ftol": 1e-15, "gtol": 1e-10})
    with torch.no_grad():
        flat.flat.copy_(torch.as_tensor(x0, dtype=flat.flat.dtype))
    opt = LBFGS(flat, memory=10)
    for _ in range(3000):
        loss, _ = loss_at(flat.flat.detach().double().numpy())
        opt.observe(loss, flat.grad)
        if opt.converged:
            break
    opt.restore()
    ours = loss_at(flat.flat.detach().double().numpy())[0]
    # a non-convex fit: both reach a minimum of the same depth from the same start (float32 here, float64 there)
    assert ours == pytest.approx(ref.fun, rel=0.05, abs=1e-5)
