"""Tempo benchmark (issue 28): trials at a pace the model was not trained on.

CMU subject 35 at 30 fps, the 9 held-out folds of ``generalise.py`` (in fold
k the i-th walk and the j-th run with i, j = k mod 9 are unseen; a default
``train`` on the rest). Each unseen trial is also time-warped to 0.8, 0.9,
1.1 and 1.25 of its length: its values resampled to that many frames at the
same frame rate, which changes its cadence and its speed together. For
every (trial, warp), the RMSE in degrees over the angle channels (mean over
channels of the per-channel RMSE):

* floor: the label's training trials time-normalised to the trial's length
  and averaged (the mean demonstration: it knows the length too);
* free, length given: ``reproduce(..., tempo_from="length")`` (the phase of
  the first pose; the period the length implies, with that tempo's shape);
* observe 30: the first 30 frames given as well (``--observe 30``: the phase
  and period fitted to them, the length's period as the prior), scored on
  frames 30 on against the floor on the same frames;
* the peer: movement_primitives' ProMP (20 weights per channel, the
  training trials time-normalised to phase 0..1) conditioned on the first
  30 frames at their times with the trial's length known, the same frames
  scored.

Ratios are RMSE / floor, per trial; the table gives the mean and the worst
over the label's trials. Then Bandai-Namco (Bandai Namco Research,
CC BY-NC 4.0): each style held out in turn (its walks and runs unseen,
the model on the other five styles), free with the length given and
observe 30. Nothing here was tuned on these trials.

    python benchmarks/tempo.py [--folds 0,1] [--steps N] [--no-write]
"""

from __future__ import annotations

import argparse
import glob
import os
import time
from pathlib import Path

import numpy as np

from _report import CMU35, machine, table, today, update_section
from mocapdmp.core import resample_values
from mocapdmp.core.contacts import learn_ground
from mocapdmp.core.measures import Baseline, measure
from mocapdmp.core.skeleton import is_rotation
from mocapdmp.io import read_amc, read_asf
from mocapdmp.io.bvh import read_bvh
from mocapdmp.models import TrainConfig
from mocapdmp.models.data import model_values
from mocapdmp.models.evaluation import reproduce
from mocapdmp.services import train
from mocapdmp.services.models import generate_to_file

WALKS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 28, 30, 31, 32, 33, 34]
RUNS = [17, 19, 20, 21, 22, 23, 24, 25, 26]
WARPS = (1.0, 0.8, 0.9, 1.1, 1.25)
OBSERVE = 30
BANDAI = Path(os.environ.get("MOCAPDMP_BANDAI1", CMU35.parent / "bandai1"))
GOALS = {"free": 0.8, "observe": 0.7}
TEMPI = (1.0, 0.8, 1.2)
GEN_FRAMES = 300
"""``generate --tempo``: 10 s at 30 fps, nine or more walk cycles at each tempo."""


def cadence(values: np.ndarray, fps: float) -> float:
    """Cycles per second of a gait, from one hip's flexion (degrees, T): the frequency of its best two-harmonic fit.

    A definition that knows nothing of the model: least squares of
    ``a + sum_h b_h cos(2 pi h f t) + c_h sin(2 pi h f t)`` (h = 1, 2) over
    f from 0.3 to 4 per second, the best f on a 0.002 grid, then refined
    (a parabola through it and its neighbours). Works on two cycles (a
    30 fps run of 40 frames), where an autocorrelation cannot.
    """
    t = np.arange(len(values)) / fps
    x = np.asarray(values, dtype=np.float64)
    grid = np.arange(0.3, 4.0, 0.002)

    def residual(f: float) -> float:
        A = np.column_stack([np.ones_like(t)] + [g(2 * np.pi * h * f * t) for h in (1, 2) for g in (np.cos, np.sin)])
        coef, *_ = np.linalg.lstsq(A, x, rcond=None)
        return float(np.sum((A @ coef - x) ** 2))

    r = np.array([residual(f) for f in grid])
    i = int(np.clip(np.argmin(r), 1, len(grid) - 2))
    a, b, c = r[i - 1], r[i], r[i + 1]
    return float(grid[i] + 0.002 * 0.5 * (a - c) / (a - 2 * b + c))


def tempo_generation(model, seen, tmp: Path) -> tuple[list[list[object]], list[str]]:  # type: ignore[no-untyped-def]
    """``generate --tempo`` of the walk and the run at 0.8, 1 and 1.2, contacts on: cadence and the grounded checks.

    The whole command's path (:func:`generate_to_file`, its AMC read back);
    cadence by :func:`cadence` on each hip (their mean), relative to the
    tempo 1 output's; the physics measured from outside (:mod:`mocapdmp.core.measures`,
    the training trials as the baseline), against issue 22's checks.
    """
    sk = seen[0].skeleton
    base, ground = Baseline.from_motions(seen), learn_ground(seen)
    rows: list[list[object]] = []
    verdicts: list[str] = []
    for label in ("walk", "run"):
        own = None
        for f in TEMPI:
            out = generate_to_file(model, tmp / f"{label}-{f:g}.amc", label=label, frames=GEN_FRAMES,
                                   tempo=None if f == 1.0 else f, force=True)  # fmt: skip
            back = read_amc(out.path, sk, fps=30)
            hips = [back.values[:, back.channels.index(c)] for c in ("lfemur.rx", "rfemur.rx")]
            cad = float(np.mean([cadence(h, 30.0) for h in hips]))
            own = cad if f == 1.0 else own
            r = measure(back, base, ground=ground)
            training_speed = base.training[label].mean["root_speed"]
            missed = []
            if r.frames_below:
                missed.append(f"{r.frames_below} frames below")
            if np.isfinite(r.skating) and r.skating > 0.25:
                missed.append(f"skating {r.skating:.2f} m/s")
            if np.isfinite(r.limit_excess) and r.limit_excess > 1e-6:
                missed.append(f"{r.limit_channel} {r.limit_excess:.1f} deg beyond the limits")
            if r.step_ratio > 1:
                missed.append(f"step ratio {r.step_ratio:.2f}")
            rows.append([label, f"{f:g}", f"{cad:.3f}", "-" if own is None else f"{cad / own:.3f}",
                         f"{r.lowest_mm:.1f}", r.frames_below, f"{r.skating:.3f}", f"{r.limit_excess:.2f}",
                         f"{r.step_ratio:.2f}", f"{r.root_speed / training_speed:.2f}",
                         "-" if r.com_residual is None else f"{r.com_residual:.3f}"])  # fmt: skip
            if f != 1.0:
                ok = own is not None and abs(cad / own / f - 1) <= 0.05
                verdicts.append(f"generate --tempo {f:g}, {label}: cadence {cad / own:.3f} x the movement's own "
                                f"(asked {f:g}: {'within' if ok else 'NOT within'} 5%); grounded checks "
                                f"{'met' if not missed else 'NOT met: ' + '; '.join(missed)}")  # fmt: skip
    return rows, verdicts


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.sqrt(np.mean((a - b) ** 2, axis=0))))


def warped(motion, w: float):  # type: ignore[no-untyped-def]
    """The motion's values resampled to ``w`` times its length at the same frame rate (slower for w > 1)."""
    if w == 1.0:
        return motion
    n = int(round((motion.n_frames - 1) * w)) + 1
    return motion.replace(values=resample_values(motion.values, n), name=f"{motion.name}x{w:g}")


_PROMPS: dict[tuple[tuple[str, ...], str], object] = {}


def promp_prediction(
    train_values: list[np.ndarray], truth: np.ndarray, k: int, key: tuple[tuple[str, ...], str]
) -> np.ndarray:
    """movement_primitives' ProMP on time-normalised demonstrations, conditioned on the first k frames of ``truth``.

    One ProMP per fold and label (``key``), fitted on the first call: each
    demonstration's weights by the library's ridge regression
    (``ProMP.weights``), their mean and covariance (plus 1e-6 on the
    diagonal: fewer demonstrations than weights) set by
    ``from_weight_distribution``, Paraschos et al.'s (2013) estimate.
    (``ProMP.imitate``, the library's EM, takes hours here: 1,000 weights.)
    """
    from movement_primitives.promp import ProMP

    C = truth.shape[1]
    promp = _PROMPS.get(key)
    if promp is None:
        promp = ProMP(n_dims=C, n_weights_per_dim=20)
        W = np.array([promp.weights(np.linspace(0.0, 1.0, len(v)), v) for v in train_values])
        promp.from_weight_distribution(W.mean(axis=0), np.cov(W, rowvar=False) + 1e-6 * np.eye(W.shape[1]))
        _PROMPS[key] = promp
    T = truth.shape[0]
    t = np.linspace(0.0, 1.0, T)
    cond = promp
    for i in range(k):
        cond = cond.condition_position(truth[i], y_cov=1e-2 * np.eye(C), t=t[i], t_max=1.0)
    return cond.mean_trajectory(t)


def score(model, train_motions, test, *, rows: list, label: str, warp: float, peer: bool) -> None:  # type: ignore[no-untyped-def]
    """One unseen trial (at one warp): its ratios to the floor, appended to ``rows``."""
    rot = np.array([is_rotation(c) for c in model.source_channels])
    rep_free = reproduce(model, test, tempo_from="length")
    truth = rep_free.truth
    T = truth.shape[0]
    raw = [model_values(m.at_fps(test.fps), model.source_channels) for m in train_motions if m.label == label]
    floor = np.mean([resample_values(v, T) for v in raw], axis=0)
    row = {"label": label, "warp": warp, "trial": test.name}
    row["free"] = rmse(rep_free.generated[:, rot], truth[:, rot]) / rmse(floor[:, rot], truth[:, rot])
    if T > OBSERVE + 5:
        rep_obs = reproduce(model, test, observe=OBSERVE, tempo_from="length")
        base = rmse(floor[OBSERVE:, rot], truth[OBSERVE:, rot])
        row["observe"] = rmse(rep_obs.generated[OBSERVE:, rot], truth[OBSERVE:, rot]) / base
        if peer:
            # keyed by the training trials' names: an id() of a list is reused once the list is gone, and a later
            # fold then got an earlier fold's ProMP
            fold = tuple(m.name for m in train_motions)
            pred = promp_prediction([v[:, rot] for v in raw], truth[:, rot], OBSERVE, (fold, label))
            row["promp"] = rmse(pred[OBSERVE:], truth[OBSERVE:, rot]) / base
    rows.append(row)


def cmu(folds: list[int], steps: int | None) -> tuple[list[dict], float]:  # type: ignore[type-arg]
    sk = read_asf(CMU35 / "35.asf")
    trials = {n: read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="walk" if n in WALKS else "run")
              for n in WALKS + RUNS}  # fmt: skip
    rows: list[dict] = []  # type: ignore[type-arg]
    t0 = time.perf_counter()
    first = None
    for k in folds:
        unseen = [n for i, n in enumerate(WALKS) if i % 9 == k] + [n for j, n in enumerate(RUNS) if j % 9 == k]
        seen = [trials[n] for n in WALKS + RUNS if n not in unseen]
        cfg = TrainConfig() if steps is None else TrainConfig(steps=steps)
        model = train(seen, cfg)
        first = first or (model, seen)
        for n in unseen:
            for w in WARPS:
                score(model, seen, warped(trials[n], w), rows=rows, label=trials[n].label, warp=w, peer=True)
        print(f"fold {k}: {len(unseen)} unseen trials, {time.perf_counter() - t0:.0f} s", flush=True)
    return rows, time.perf_counter() - t0, first


def cadence_spread() -> list[list[object]]:
    """Each label's cadence over the shared 30 fps trials: mean, min, max."""
    sk = read_asf(CMU35 / "35.asf")
    out = []
    for label, numbers in (("walk", WALKS), ("run", RUNS)):
        cads = []
        for n in numbers:
            m = read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label=label)
            cads.append(np.mean([cadence(m.values[:, m.channels.index(c)], 30.0) for c in ("lfemur.rx", "rfemur.rx")]))
        c = np.array(cads)
        out.append([label, len(c), f"{c.mean():.3f}", f"{c.min():.3f}", f"{c.max():.3f}", f"{c.max() / c.min():.2f}"])
    return out


def bandai(steps: int | None) -> tuple[list[dict], float]:  # type: ignore[type-arg]
    files = sorted(glob.glob(str(BANDAI / "*.bvh")))
    motions = [read_bvh(f, label=Path(f).stem.split("_")[0]) for f in files]
    style = {m.name: m.name.split("_")[1] for m in motions}
    rows: list[dict] = []  # type: ignore[type-arg]
    t0 = time.perf_counter()
    for s in sorted(set(style.values())):
        seen = [m for m in motions if style[m.name] != s]
        cfg = TrainConfig() if steps is None else TrainConfig(steps=steps)
        model = train(seen, cfg)
        for m in motions:
            if style[m.name] == s:
                score(model, seen, m, rows=rows, label=m.label, warp=1.0, peer=False)
        print(f"Bandai, {s} held out: {time.perf_counter() - t0:.0f} s", flush=True)
    return rows, time.perf_counter() - t0


def summary(rows: list[dict], keys: tuple[str, ...], by: str) -> tuple[list[list[object]], list[str]]:  # type: ignore[type-arg]
    out, verdicts = [], []
    for group in sorted({(r["label"], r[by]) for r in rows}, key=lambda g: (g[0], str(g[1]))):
        mine = [r for r in rows if (r["label"], r[by]) == group]
        cells: list[object] = [group[0], group[1], len(mine)]
        for k in keys:
            v = np.array([r[k] for r in mine if k in r])
            cells.append("-" if not v.size else f"{v.mean():.2f} (worst {v.max():.2f})")
            if k in GOALS and v.size:
                ok = v.mean() <= GOALS[k] and v.max() <= 1.0
                verdicts.append(f"{group[0]} {by} {group[1]}, {k}: mean {v.mean():.2f} (goal {GOALS[k]}), worst "
                                f"{v.max():.2f} (goal 1.0): {'met' if ok else 'NOT met'}")  # fmt: skip
            if k == "observe" and v.size and "promp" in mine[0]:
                peer = np.array([r["promp"] for r in mine if "promp" in r])
                verdicts.append(f"{group[0]} {by} {group[1]}: observe 30 {v.mean():.2f} against the ProMP peer's "
                                f"{peer.mean():.2f}: {'below' if v.mean() < peer.mean() else 'NOT below'}")  # fmt: skip
        out.append(cells)
    return out, verdicts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--folds", default="0,1,2,3,4,5,6,7,8")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--no-bandai", action="store_true")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    rows, secs, (model, seen) = cmu([int(k) for k in args.folds.split(",")], args.steps)
    table_rows, verdicts = summary(rows, ("free", "observe", "promp"), "warp")
    spread = cadence_spread()
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        gen_rows, gen_verdicts = tempo_generation(model, seen, Path(tmp))
    verdicts += gen_verdicts
    parts = [
        "## Tempo: trials at a pace the model was not trained on (issue 28)",
        f"`benchmarks/tempo.py`, {today()}, {machine()}; load average {load0:.1f} at the start; CMU folds "
        f"{args.folds} in {secs:.0f} s; {'default' if args.steps is None else args.steps} training steps.",
        "RMSE over the angle channels relative to the floor (the label's training trials time-normalised to the "
        "trial's length and averaged), per unseen trial; mean and worst over the label's trials. *free*: the "
        "first pose and the trial's length given; *observe*: the first 30 frames too (frames 30 on scored); "
        "*promp*: movement_primitives' ProMP (20 weights per channel) conditioned on the same 30 frames with the "
        "length known. A warp resamples the trial to that fraction of its length at 30 fps (slower above 1: its "
        "speed changes with its cadence).",
        table(["label", "warp", "trials", "free", "observe 30", "ProMP, observe 30"], table_rows),
        "The real spread of cadence in the shared 30 fps trials (cycles per second, by :func:`cadence`: the "
        "frequency of the best two-harmonic fit to each hip's flexion, their mean), against which the warps 0.8-1.25 are wide:",
        table(["label", "trials", "cadence mean", "min", "max", "max / min"], spread),
        f"`generate --tempo` (the first fold's model, {GEN_FRAMES} frames, contacts on, the AMC read back): cadence "
        "by the same definition, relative to the same command without `--tempo`; the physics from outside "
        "(core.measures, the fold's training trials as the baseline; issue 22's checks: no frame more than 5 mm "
        "below, skating <= 0.25 m/s, no limit excess, step ratio <= 1). Root speed relative to the training "
        "trials' (a slower walk travels slower: not a check here).",
        table(["label", "tempo", "cadence (1/s)", "x tempo 1", "lowest foot (mm)", "frames below", "skating (m/s)",
               "limit excess (deg)", "step ratio", "speed / training", "COM residual"], gen_rows),
    ]
    if not args.no_bandai:
        brows, bsecs = bandai(args.steps)
        for r in brows:
            r["style"] = r["trial"].split("_")[1]
        b_rows, b_verdicts = summary(brows, ("free", "observe"), "style")
        verdicts += b_verdicts
        parts += [f"Bandai-Namco (Bandai Namco Research, CC BY-NC 4.0), each style held out in turn ({bsecs:.0f} s):",
                  table(["label", "style held out", "trials", "free", "observe 30"], b_rows)]  # fmt: skip
    parts += ["Verdicts (goals: free <= 0.8 and observe 30 <= 0.7 of the floor on average, no trial above 1.0, "
              "below the ProMP peer):", "\n".join(f"- {v}" for v in verdicts)]  # fmt: skip
    body = "\n\n".join(parts)
    print(body)
    if not args.no_write:
        update_section("tempo", body)


if __name__ == "__main__":
    main()
