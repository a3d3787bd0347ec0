"""Choose the ``latent`` reconstruction method's settings on validation walks, never on the reported ones.

The CMU subject-35 protocol (``cmu35_missing.py``) reports the walks 35_28,
35_30 and 35_34. This script runs the same protocol on two other walks,
35_31 and 35_32 (each with a model trained on the other 30 trials), over a
small grid of the method's options, and picks the setting with the lowest
mean RMS error over both walks and both missing parts (the right leg, the
upper body). The defaults of ``LatentOptions`` are the winner; this script
prints whether they still are and writes the table to docs/benchmarks.md.

    python benchmarks/tune_latent.py [--steps N] [--no-write]
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from _report import CMU35, machine, table, today, update_section
from cmu35_missing import PARTS, PROTOCOL_CONFIG, test_sequence, train_model
from mocapdmp.core import resolve_channels
from mocapdmp.io import read_asf
from mocapdmp.models.reconstruction.latent import LatentOptions
from mocapdmp.services.reconstruct import reconstruct

VALIDATION = ["35_31", "35_32"]
GRID = {
    "dmp": ["model", "fresh"],
    "prior": [3.0, 10.0, 30.0],
    "weights": [0.0, 1.0],
    "harmonics": [0, 4],
}


def settings() -> list[dict[str, object]]:
    out = []
    for values in itertools.product(*GRID.values()):
        s = dict(zip(GRID, values))
        if s["dmp"] == "fresh" and s["weights"] != GRID["weights"][0]:
            continue  # a fresh DMP has no learned weights to pull towards
        out.append(s)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None, help="training steps (default: the protocol's)")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    t0 = time.perf_counter()
    skeleton = read_asf(CMU35 / "35.asf")
    grid = settings()
    errors = np.zeros((len(grid), len(VALIDATION), len(PARTS)))
    for v, trial in enumerate(VALIDATION):
        test = CMU35 / "30fps" / f"{trial}.amc"
        steps = args.steps or PROTOCOL_CONFIG["steps"]
        model, n_train, secs = train_model(CMU35 / "30fps", test, skeleton, 30.0, steps)
        motion, frames = test_sequence(test, skeleton, 30.0)
        print(f"{trial}: model on {n_train} trials in {secs:.0f} s", flush=True)
        for p, bones in enumerate(PARTS.values()):
            missing = resolve_channels(bones, skeleton)
            for g, s in enumerate(grid):
                r = reconstruct(model, motion, missing=missing, frames=frames, method="latent", options=s)
                errors[g, v, p] = float(r.mean_rmse_deg)
    mean = errors.mean(axis=(1, 2))
    best = int(np.argmin(mean))
    defaults = LatentOptions()
    default_index = next(
        (g for g, s in enumerate(grid) if all(getattr(defaults, k) == v for k, v in s.items())), None
    )
    rows = []
    for g in np.argsort(mean):
        row = [", ".join(f"{k}={v}" for k, v in grid[g].items())]
        row += [f"{errors[g, v, p]:.2f}" for v in range(len(VALIDATION)) for p in range(len(PARTS))]
        row.append(f"{mean[g]:.2f}" + (" (default)" if g == default_index else ""))
        rows.append(row)
    header = ["setting"] + [f"{t} {p}" for t in VALIDATION for p in PARTS] + ["mean"]
    verdict = (
        "The defaults of `LatentOptions` are the best setting of the grid."
        if default_index == best
        else f"The defaults of `LatentOptions` are NOT the best setting of the grid (best: {rows[0][0]})."
    )
    body = "\n\n".join(
        [
            "## Choosing the `latent` method's settings (validation walks)",
            f"`benchmarks/tune_latent.py`, {today()}, {machine()}; whole run {time.perf_counter() - t0:.0f} s.",
            f"The CMU subject-35 protocol of the next section on the validation walks {', '.join(VALIDATION)} "
            "(each with a model trained on the other 30 trials), never on the walks that section reports. "
            "RMS error in degrees over the missing frames and channels; rows by the mean over both walks and parts. "
            "Options not in the grid keep their defaults (`residual_ridge` 0.3, `anchor` automatic, 300 iterations).",
            table(header, rows),
            verdict,
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('tune_latent', body)}")


if __name__ == "__main__":
    main()
