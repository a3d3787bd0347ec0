"""The project's own flat Adam against torch's on the same flat parameter vector (issue 21).

Five paired runs, the order alternating within each pair: the default
``aedmp`` trained with Adam on 6 walks and 6 runs of CMU subject 35 at
30 fps (several demonstrations per movement: ``--optimizer auto`` picks
Adam), ``--steps`` steps, with (a) the Adam the project had (:class:`FlatAdam`,
kept here), (b) ``torch.optim.Adam`` (its default single-tensor / foreach
implementation), (c) ``torch.optim.Adam(fused=True)``, (d) what training
uses: torch's update function ``torch.optim.adam.adam`` (what
``torch.optim.Adam.step`` calls) driven by ``TorchStep``, without the
``torch.optim.Optimizer`` class; all on the same ``FlatParams`` vector.
The project's own is kept only if it is at least 1.2x faster than the
fastest of torch's in every pair. And in fresh processes (``--fresh``
each): the seconds from an imported torch to a first Adam step, with the
class (whose construction imports ``torch._dynamo``) and with
``TorchStep``. Writes the ``adam`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import torch

from _report import CMU35, machine, table, today, update_section
from mocapdmp.io import read_amc, read_asf
from mocapdmp.models import TrainConfig
from mocapdmp.models.training import neural
from mocapdmp.services import train

WALKS, RUNS = (1, 2, 3, 4, 5, 6), (17, 19, 20, 21, 22, 23)


class FlatAdam:
    """The Adam the project had (to 2026-12-19): torch.optim.Adam's update on the flat vector, in six in-place operations."""

    keys = ("step", "exp_avg", "exp_avg_sq")

    def __init__(self, params: FlatParams, lr: float, betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8) -> None:
        self.params, self.lr, self.betas, self.eps = params, float(lr), betas, float(eps)
        self.step_count = 0
        self.exp_avg = torch.zeros_like(params.flat)
        self.exp_avg_sq = torch.zeros_like(params.flat)

    def step(self) -> None:
        b1, b2 = self.betas
        g = self.params.grad
        self.step_count += 1
        self.exp_avg.lerp_(g, 1.0 - b1)
        self.exp_avg_sq.mul_(b2).addcmul_(g, g, value=1.0 - b2)
        bias1 = 1.0 - b1**self.step_count
        bias2_sqrt = math.sqrt(1.0 - b2**self.step_count)
        denom = (self.exp_avg_sq.sqrt() / bias2_sqrt).add_(self.eps)
        self.params.flat.addcdiv_(self.exp_avg, denom, value=-self.lr / bias1)

    def state_arrays(self) -> dict[str, np.ndarray]:
        step = torch.tensor(float(self.step_count), dtype=torch.float32)
        return self.params.per_param({"step": step, "exp_avg": self.exp_avg, "exp_avg_sq": self.exp_avg_sq})

    def load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        state = self.params.from_per_param(arrays, self.keys)
        self.step_count = int(round(float(state["step"])))
        self.exp_avg.copy_(state["exp_avg"])
        self.exp_avg_sq.copy_(state["exp_avg_sq"])


class _TorchOptim:
    """torch.optim.Adam (or its fused form) on the flat vector, behind TorchStep's interface (``lr``, ``state``, ``step``)."""

    def __init__(self, flat: torch.Tensor, lr: float, fused: bool = False) -> None:
        self.flat = flat
        self.opt = torch.optim.Adam([flat], lr=lr, fused=fused)

    @property
    def lr(self) -> float:
        return float(self.opt.param_groups[0]["lr"])

    @lr.setter
    def lr(self, value: float) -> None:
        self.opt.param_groups[0]["lr"] = value

    @property
    def state(self) -> dict:
        return self.opt.state[self.flat]

    def step(self) -> None:
        self.opt.step()


class _FlatStep:
    """:class:`FlatAdam` behind TorchStep's interface."""

    def __init__(self, flat: torch.Tensor, lr: float) -> None:
        self._adam = FlatAdam(_Flat(flat), lr=lr)
        self.lr = lr

    @property
    def state(self) -> dict:
        a = self._adam
        return {"step": torch.tensor(float(a.step_count)), "exp_avg": a.exp_avg, "exp_avg_sq": a.exp_avg_sq}

    def step(self) -> None:
        self._adam.lr = self.lr
        self._adam.step()


class _Flat:
    """The two attributes :class:`FlatAdam` reads from a FlatParams."""

    def __init__(self, flat: torch.Tensor) -> None:
        self.flat, self.grad = flat, flat.grad


IMPLS = ("flat", "torch.optim", "fused", "TorchStep")


def run_once(motions, cfg, impl) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """One training run with the Adam ``impl`` (one of :data:`IMPLS`): seconds and the final loss."""
    real = neural.TorchStep
    make = {
        "flat": lambda flat, method, lr: _FlatStep(flat, lr),
        "torch.optim": lambda flat, method, lr: _TorchOptim(flat, lr),
        "fused": lambda flat, method, lr: _TorchOptim(flat, lr, fused=True),
        "TorchStep": real,
    }[impl]
    neural.TorchStep = make  # type: ignore[assignment, misc]
    try:
        t = time.perf_counter()
        model = train(motions, cfg)
        return time.perf_counter() - t, float(model.history["total"][-1])
    finally:
        neural.TorchStep = real  # type: ignore[misc]


FRESH = """
import sys, time, torch
p = torch.zeros(1000, requires_grad=True); p.grad = torch.ones(1000)
t = time.perf_counter()
if sys.argv[1] == "class":
    torch.optim.Adam([p], lr=1e-3).step()
else:
    from mocapdmp.models.training.optim import TorchStep
    TorchStep(p, "adam", 1e-3).step()
print(time.perf_counter() - t, "torch._dynamo" in sys.modules)
"""


def fresh_seconds(kind: str) -> tuple[float, bool]:
    """In a fresh process with torch imported: seconds to a first Adam step, and whether torch._dynamo was imported."""
    out = subprocess.run([sys.executable, "-c", FRESH, kind], capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), out[1] == "True"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--fresh", type=int, default=5, help="fresh processes for each start-up figure")
    args = ap.parse_args()
    sk = read_asf(CMU35 / "35.asf")
    motions = [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="walk") for n in WALKS]
    motions += [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="run") for n in RUNS]
    cfg = TrainConfig(steps=args.steps, optimizer="adam", lr_schedule="cosine", plateau=0.0)
    impls = IMPLS
    load0 = os.getloadavg()[0]
    times: dict[str, list[float]] = {k: [] for k in impls}
    losses: dict[str, list[float]] = {k: [] for k in impls}
    run_once(motions, cfg.replace(steps=5), "flat")  # warm-up
    for pair in range(args.pairs):
        order = impls if pair % 2 == 0 else impls[::-1]
        for impl in order:
            secs, loss = run_once(motions, cfg, impl)
            times[impl].append(secs)
            losses[impl].append(loss)
    starts: dict[str, list[tuple[float, bool]]] = {"class": [], "TorchStep": []}
    for i in range(args.fresh):
        for kind in ("class", "TorchStep") if i % 2 == 0 else ("TorchStep", "class"):
            starts[kind].append(fresh_seconds(kind))
    load1 = os.getloadavg()[0]
    best_torch = [min(a, b, c) for a, b, c in zip(times["torch.optim"], times["fused"], times["TorchStep"])]
    ratios = [t / f for t, f in zip(best_torch, times["flat"])]
    keep = all(r >= 1.2 for r in ratios)
    rows = [[k, ", ".join(f"{t:.2f}" for t in times[k]), f"{statistics.median(times[k]):.2f}",
             f"{np.mean(losses[k]):.6g}"] for k in impls]  # fmt: skip
    start_rows = [[{"class": "torch.optim.Adam (the class)", "TorchStep": "TorchStep (torch.optim.adam.adam)"}[k],
                   ", ".join(f"{t:.3f}" for t, _ in v), f"{statistics.median(t for t, _ in v):.3f}",
                   "yes" if all(d for _, d in v) else ("no" if not any(d for _, d in v) else "sometimes")]
                  for k, v in starts.items()]  # fmt: skip
    body = "\n\n".join([
        "## Adam: the project's flat Adam against torch's",
        f"`benchmarks/adam.py`, {today()}, {machine()}; load average {load0:.1f} before, {load1:.1f} after.",
        f"The default `aedmp` on 6 walks and 6 runs of subject 35 (30 fps), {args.steps} Adam steps (cosine "
        f"learning rate), {args.pairs} pairs of runs in alternating order; every optimiser works on the same flat "
        "parameter vector. Seconds per training run:",
        table(["Adam", "runs (s)", "median (s)", "final loss (mean)"], rows),
        "The fastest of torch's three / the flat Adam, per pair: " + ", ".join(f"{r:.2f}x" for r in ratios) + ". "
        + ("The flat Adam stays (at least 1.2x faster in every pair)." if keep else
           "Training uses torch's update (TorchStep): the flat Adam is not 1.2x faster in every pair."),
        f"A fresh process with torch imported, {args.fresh} runs each (taking turns): seconds to the first Adam step.",
        table(["Adam", "runs (s)", "median (s)", "imports torch._dynamo"], start_rows),
    ])  # fmt: skip
    update_section("adam", body)
    print(body)


if __name__ == "__main__":
    main()
