"""A plain AE-DMP, as a first version would write it: the anchor for training speed.

A 60,42,25,5 tanh autoencoder over the normalised joint channels; one DMP
(Ijspeert's gains 25 and 6.25, 40 Gaussian bases in the phase) in its latent
space, its forcing weights fitted by ridge regression of the target force at
every step and rolled out by Euler's method (written as one matrix, built
once); Adam at 1e-3 for a fixed 3000 full-batch steps with torch's default
threads; loss: the decoded rollout and the plain reconstruction. It reports
the free-rollout RMSE the way ``mocapdmp evaluate`` does: from the first
latent state to the last latent frame, decoded, per-channel RMSE in degrees,
mean over the 50 joint channels. Only the data loading is mocapdmp's.

    python benchmarks/prototype_aedmp.py [--steps 3000] [--threads N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg
import torch

from _report import CMU35
from mocapdmp.core.channels import joint_channels
from mocapdmp.io import read_amc, read_asf
from mocapdmp.models.data import model_values


def dmp_matrices(T: int, dt: float, n_bases: int = 40, a: float = 25.0, b: float = 6.25, a_s: float = 4.0):
    """Basis (T, N) and the Euler rollout ``y = P0 y0 + P1 yd0 + R (a b g + f)`` as matrices."""
    s = np.exp(-a_s * np.arange(T) / (T - 1))  # the phase
    c = np.exp(-a_s * np.linspace(0, 1, n_bases))
    psi = np.exp(-(n_bases**1.5 / c / a_s) * (s[:, None] - c) ** 2)
    phi = s[:, None] * psi / psi.sum(1, keepdims=True)
    # semi-implicit Euler on (y, yd): yd += dt (a (b (g - y) - yd) + f); y += dt yd
    A = np.array([[1 - a * b * dt * dt, dt * (1 - a * dt)], [-a * b * dt, 1 - a * dt]])
    u = np.array([dt * dt, dt])
    P, impulse = np.zeros((T, 2)), np.zeros(T)
    x, v = np.eye(2), u
    for k in range(T):
        P[k], x = x[0], A @ x
        if k:
            impulse[k], v = v[0], A @ v
    R = np.tril(scipy.linalg.toeplitz(impulse))
    return [torch.tensor(m, dtype=torch.float32) for m in (phi, P, R)]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's own choice)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu")
    args = p.parse_args()
    print(run(args.steps, args.threads, args.seed, args.device))


def run(steps: int = 3000, threads: int | None = None, seed: int = 0, device: str = "cpu") -> dict[str, float]:
    if threads:
        torch.set_num_threads(threads)
    skeleton = read_asf(CMU35 / "35.asf")
    walk = read_amc(CMU35 / "35_01.amc", skeleton, fps=120, label="walk")
    values = model_values(walk, joint_channels([walk.values], walk.channels))
    t0 = time.perf_counter()
    torch.manual_seed(seed)
    mean, std = values.mean(0), values.std(0) + 1e-6
    x = torch.tensor((values - mean) / std, dtype=torch.float32, device=device)
    T, C = x.shape
    dt = 1.0 / walk.fps
    phi, P, R = (m.to(device) for m in dmp_matrices(T, dt))
    def mlp(sizes: list[int]) -> torch.nn.Sequential:
        layers: list[torch.nn.Module] = []
        for n_in, n_out in zip(sizes[:-1], sizes[1:]):
            layers += [torch.nn.Linear(n_in, n_out), torch.nn.Tanh()]
        return torch.nn.Sequential(*layers[:-1])  # linear code and output

    enc, dec = mlp([C, 60, 42, 25, 5]).to(device), mlp([5, 25, 42, 60, C]).to(device)

    def rollout(z: torch.Tensor) -> torch.Tensor:
        zd = torch.gradient(z, spacing=dt, dim=0)[0]
        zdd = torch.gradient(zd, spacing=dt, dim=0)[0]
        g = z[-1]
        f = zdd - 25.0 * (6.25 * (g - z) - zd)  # the target force
        w = torch.linalg.solve(phi.T @ phi + 1e-6 * torch.eye(phi.shape[1], device=device), phi.T @ f)
        return P[:, :1] * z[0] + P[:, 1:] * zd[0] + R @ (25.0 * 6.25 * g + phi @ w)

    opt = torch.optim.Adam([*enc.parameters(), *dec.parameters()], lr=1e-3)
    for _ in range(steps):
        z = enc(x)
        loss = ((dec(rollout(z)) - x) ** 2).mean() + ((dec(z) - x) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        out = dec(rollout(enc(x))).cpu().numpy() * std + mean
    seconds = time.perf_counter() - t0
    rmse = np.sqrt(((out - values) ** 2).mean(0)).mean()
    return {"seconds": seconds, "rmse_deg": float(rmse), "threads": [torch.get_num_threads()], "steps": steps}


if __name__ == "__main__":
    main()
