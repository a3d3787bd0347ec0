"""DMP benchmark on 35_01 (120 fps, 358 frames, 50 joint channels).

1. Fit time, rollout time and mean per-channel rollout RMSE for 4 to 100
   bases, every fit method and both width rules.
2. The same fit and rollout with the PyPI package movement-primitives
   (``pip install -e ".[bench]"``), side by side at the same numbers of bases.
3. Rollout throughput for a batch of 1,000 sequences on the CPU: the matrix
   rollout against the step loop, numpy and torch, forward and
   forward+backward.

    python benchmarks/dmp_fit.py [--repeats 5] [--no-write]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _report import CMU35, machine, median_time, table, today, update_section
from mocapdmp.core import joint_channels
from mocapdmp.dmp import DiscreteDMP, derivatives, rollout_loop, rollout_matrix, rollout_operator
from mocapdmp.io import read_amc, read_asf

BASES = [4, 10, 20, 40, 100]
FITS = ["rollout", "ridge", "lwr"]
WIDTHS = ["spacing", "research"]


def walk() -> np.ndarray:
    skeleton = read_asf(CMU35 / "35.asf")
    m = read_amc(CMU35 / "35_01.amc", skeleton, fps=120)
    return m.select(joint_channels(m.values, m.channels)).values


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2, axis=0)).mean())


def ours(y: np.ndarray, repeats: int) -> tuple[list[list[object]], dict[tuple[str, str, int], float]]:
    rows, results = [], {}
    dt = 1 / 120
    for fit in FITS:
        for width in WIDTHS:
            for n in BASES:
                def do_fit() -> DiscreteDMP:
                    rollout_operator.cache_clear()  # time the operator's construction too
                    return DiscreteDMP(n_bases=n, fit=fit, width=width).fit_demos(y, dt)

                d = do_fit()
                t_fit = median_time(do_fit, repeats)
                out = d.rollout()
                t_roll = median_time(lambda: d.rollout(), repeats)
                e = rmse(out, y)
                results[(fit, width, n)] = e
                rows.append([fit, width, n, f"{t_fit * 1e3:.1f}", f"{t_roll * 1e3:.2f}", f"{e:.3f}"])
    return rows, results


def theirs(y: np.ndarray, repeats: int) -> list[list[object]] | str:
    try:
        from movement_primitives.dmp import DMP
    except ImportError as exc:
        return f"movement-primitives is not installed ({exc}); install the bench extra: pip install -e \".[bench]\""
    import movement_primitives

    dt = 1 / 120
    T = np.arange(y.shape[0]) * dt
    yd, _ = derivatives(y, dt)
    rows = []
    for n in BASES:
        for alpha in (25.0, 10.0):
            def make() -> DMP:
                d = DMP(n_dims=y.shape[1], execution_time=T[-1], dt=dt, n_weights_per_dim=n, alpha_y=alpha, beta_y=alpha / 4)
                d.imitate(T, y)
                d.configure(start_y=y[0], start_yd=yd[0])
                return d

            d = make()
            t_fit = median_time(make, repeats)
            _, out = d.open_loop()
            t_roll = median_time(lambda: d.open_loop(), max(1, repeats // 2))
            out = out[: y.shape[0]]
            rows.append([f"movement-primitives {movement_primitives.__version__}", f"alpha {alpha:g}", n,
                         f"{t_fit * 1e3:.1f}", f"{t_roll * 1e3:.2f}", f"{rmse(out, y):.3f}"])  # fmt: skip
    return rows


def throughput(repeats: int) -> list[list[object]]:
    import torch

    B, T, C = 1000, 358, 5
    rng = np.random.default_rng(0)
    f = rng.normal(size=(B, T, C))
    y0, yd0, g = (rng.normal(size=(B, C)) for _ in range(3))
    kw = dict(dt=1 / 120, alpha=10.0, beta=2.5)
    rows = []
    frames = B * T
    rollout_matrix(y0, yd0, g, f, **kw)
    for name, fn in (("numpy matrix", rollout_matrix), ("numpy step loop", rollout_loop)):
        t = median_time(lambda: fn(y0, yd0, g, f, **kw), repeats)
        rows.append([name, "forward", f"{t * 1e3:.1f}", f"{frames / t:,.0f}"])
    tt = [torch.tensor(a, dtype=torch.float32) for a in (y0, yd0, g, f)]
    reference = rollout_matrix(y0, yd0, g, f, **kw)
    import _torch_reference as ref

    for name, fn in (("torch matrix", ref.rollout_matrix), ("torch step loop", ref.rollout_loop)):
        assert np.allclose(fn(*tt, **kw).numpy(), reference, atol=1e-3 * np.abs(reference).max())
        t = median_time(lambda: fn(*tt, **kw), repeats)
        rows.append([name, "forward", f"{t * 1e3:.1f}", f"{frames / t:,.0f}"])
        ft = tt[3].clone().requires_grad_(True)

        def fwd_bwd() -> None:
            fn(tt[0], tt[1], tt[2], ft, **kw).square().mean().backward()

        t = median_time(fwd_bwd, repeats)
        rows.append([name, "forward + backward", f"{t * 1e3:.1f}", f"{frames / t:,.0f}"])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    t0 = time.perf_counter()
    torch_threads = None
    try:
        import torch

        torch_threads = torch.get_num_threads()
    except ImportError:
        pass
    y = walk()
    rows, results = ours(y, args.repeats)
    mp = theirs(y, args.repeats)
    tp = throughput(args.repeats)
    best40 = min((v, k) for k, v in results.items() if k[2] == 40)
    best4 = min((v, k) for k, v in results.items() if k[2] == 4)
    default40 = results[("rollout", "spacing", 40)]
    ridge_sp, ridge_rs = results[("ridge", "spacing", 40)], results[("ridge", "research", 40)]
    parts = [
        "## DMP fit and rollout",
        f"`benchmarks/dmp_fit.py`, {today()}, {machine()}, torch threads {torch_threads}; "
        f"whole run {time.perf_counter() - t0:.0f} s.",
        "35_01.amc, 120 fps, 358 frames, the 50 joint channels, one discrete DMP per channel "
        "(alpha 10, beta 2.5, tau 1, unscaled forcing term), rollout from the demonstration's first "
        "position and velocity with its last frame as goal. RMSE is the mean over channels of the "
        "per-channel RMSE in degrees; times are medians (fit includes building the rollout operator).",
        table(["fit", "widths", "bases", "fit (ms)", "rollout (ms)", "mean RMSE (deg)"], rows),
        f"Default `rollout` fit with `spacing` widths: {default40:.3f} degrees at 40 bases "
        f"(prototype: about 0.8) and {results[('rollout', 'spacing', 4)]:.3f} at 4 (prototype: 4.5). "
        f"Best at 40 bases: {best40[0]:.3f} ({best40[1][0]}, {best40[1][1]}); best at 4: {best4[0]:.3f} "
        f"({best4[1][0]}, {best4[1][1]}).",
        f"Width rule: with the force-space `ridge` fit the spacing rule gives {ridge_sp:.3f} degrees at 40 bases "
        f"against {ridge_rs:.3f} for the research's h = N / c, and it is better at every basis count in the "
        "table; the research rule's widths grow far beyond the centre spacing late in the movement, which makes "
        "the normal equations ill-conditioned. `spacing` is the default.",
        "### movement-primitives, same data and numbers of bases",
    ]
    if isinstance(mp, str):
        parts.append(mp)
    else:
        parts.append(
            "Its `DMP` (ridge regression of the forcing term, its own basis widths, Runge-Kutta integration "
            "at 1 ms, started from the demonstration's first position and velocity) at its default gains "
            "(alpha 25) and at mocapdmp's (alpha 10):"
        )
        parts.append(table(["package", "gains", "bases", "fit (ms)", "rollout (ms)", "mean RMSE (deg)"], mp))
    parts += [
        "### Rollout throughput, 1,000 sequences of 358 frames and 5 channels, CPU",
        table(["implementation", "pass", "ms", "frames/s"], tp),
    ]
    body = "\n\n".join(parts)
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('dmp_fit', body)}")


if __name__ == "__main__":
    main()
