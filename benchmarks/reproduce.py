"""Reproduce the research's experiments on CMU subject 35 and write docs/reproduction.md.

Every experiment of the thesis this project starts from, rerun with
mocapdmp on ../shared/data/cmu35 (35_01 at 120 fps unless said; latent 5;
40 bases), each model trained once per seed, with a verdict per claim that
the numbers decide: ``confirmed``, ``contradicted``, ``inconclusive``, or
``partly confirmed`` when a claim's parts go different ways. Every number
and every sentence of evidence in the report comes from the run that writes
it.

    python benchmarks/reproduce.py [--quick] [--out DIR] [--threads N]

``--quick`` (what the tests run) uses a handful of training steps, two seeds
and a few trials: it runs every experiment's code path, and its verdicts are
about the code, not the science.

How a verdict is decided
------------------------
A comparison of two errors is paired by seed: ``d`` = the difference per
seed, ``m`` its mean and ``h`` the half-width of its 95% t-interval. The
difference counts when ``|m|`` exceeds the margin ``max(tolerance, h)``;
the tolerance is 5% of the larger mean error (at least 0.01 degrees), or
10% for training times. A claimed difference that the interval puts inside
the tolerance (``|m| + h < tolerance``) is contradicted as "equal within the
tolerance"; anything else is inconclusive. Claims about the size of one
number ("has no effect", "works") use stated thresholds on the interval of
the mean. A claim with several parts is confirmed when every part is,
contradicted when some part is and none is confirmed, partly confirmed when
parts go both ways, and inconclusive otherwise.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from scipy import stats

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import CMU35, ROOT, machine, table, today  # noqa: E402
from mocapdmp.core import resample_values, resolve_channels  # noqa: E402
from mocapdmp.dmp import DiscreteDMP  # noqa: E402
from mocapdmp.io import read_amc, read_asf  # noqa: E402
from mocapdmp.models import TrainConfig  # noqa: E402
from mocapdmp.models.data import model_values  # noqa: E402
from mocapdmp.models.generation import blend, generate_values, solve_goal  # noqa: E402
from mocapdmp.models.training.neural import torch_network  # noqa: E402
from mocapdmp.services import evaluate, train  # noqa: E402
from mocapdmp.services.figures import PlotRequest, plot_to_file, render_to_file  # noqa: E402
from mocapdmp.services.reconstruct import reconstruct  # noqa: E402
from mocapdmp.services.sweep import Cell, SweepEvent, run_cells  # noqa: E402

# -- verdicts ------------------------------------------------------------------------------------

CONFIRMED, CONTRADICTED, INCONCLUSIVE, PARTLY = "confirmed", "contradicted", "inconclusive", "partly confirmed"
OUTCOMES = (CONFIRMED, CONTRADICTED, INCONCLUSIVE, PARTLY)
CONFIDENCE = 0.95
REL_TOL = 0.05  # errors: a difference below 5% of the larger mean does not count
ABS_TOL = 0.01  # degrees: nor one below this
TIME_TOL = 0.10  # training times: 10%
BASIC_WORKS_DEG, BASIC_FAILS_DEG = 1.0, 2.0  # experiment 4: a per-joint DMP "works" below 1 degree, fails above 2
GOAL_ASKED_DEG = 20.0  # experiment 7: the knee bent 20 degrees more at the goal
NO_EFFECT, AN_EFFECT = 0.25, 0.5  # ... "no effect" below a quarter of that, an effect above half
LATENT_WORKS_DEG, LATENT_NO_EFFECT_DEG = 1.0, 0.25  # ... a latent goal shift "works" above 1 degree RMS change
SOLVED_DEG = 1.0  # ... a solved goal matches its request within 1 degree
MASKING = 0.05  # experiments 3 and 5: the research's masking-noise level
LIMBS = 0.5  # experiment 6: probability of dropping a limb in training
ACTIVE = 0.1  # experiment 10: a latent unit is active above this fraction of the most active unit's spread
SCALE_HELD = 0.5  # experiment 10: the code "kept its scale" when its spread did not fall below half of mu 0's


def half_width(d: Sequence[float]) -> float:
    """Half-width of the 95% t-interval of the mean of ``d``; inf with fewer than two values."""
    a = np.asarray(d, dtype=float)
    if a.size < 2:
        return math.inf
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, a.size - 1) * a.std(ddof=1) / math.sqrt(a.size))


def error_tol(*groups: Sequence[float]) -> float:
    """The tolerance of an error comparison: 5% of the larger mean, at least 0.01 degrees."""
    return max(ABS_TOL, REL_TOL * max(float(np.mean(g)) for g in groups))


def num(x: float, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}f}"


def pm(values: Sequence[float], digits: int = 3) -> str:
    """Mean over seeds, with their standard deviation when there are several."""
    a = np.asarray(values, dtype=float)
    if a.size < 2:
        return num(float(a.mean()), digits)
    return f"{a.mean():.{digits}f} ± {a.std(ddof=1):.{digits}f}"


@dataclass(frozen=True)
class Part:
    """One checked part of a claim: what it says, how it came out, and the numbers behind it."""

    claim: str
    outcome: str
    detail: str

    def text(self) -> str:
        return f"{self.claim}: {self.outcome} ({self.detail})"


@dataclass(frozen=True)
class Verdict:
    claim: str
    outcome: str
    evidence: str


def lower(claim: str, x: Sequence[float], y: Sequence[float], *, tol: float | None = None, digits: int = 3) -> Part:
    """Part for "x is lower than y", paired by seed (see the module docstring)."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xa.shape != ya.shape:
        raise ValueError(f"paired values need one shape, got {xa.shape} and {ya.shape}")
    tol = error_tol(xa, ya) if tol is None else tol
    d = ya - xa
    m, h = float(d.mean()), half_width(d)
    margin = max(tol, h)
    if m > margin:
        outcome, how = CONFIRMED, "lower by more than the margin"
    elif m < -margin:
        outcome, how = CONTRADICTED, "higher by more than the margin"
    elif abs(m) + h < tol:
        outcome, how = CONTRADICTED, "equal within the tolerance"
    else:
        outcome, how = INCONCLUSIVE, "the difference does not exceed the margin"
    detail = (f"{pm(xa, digits)} against {pm(ya, digits)}, difference {m:+.{digits}f} ± {num(h, digits)} "
              f"over {d.size} seed{'s' if d.size != 1 else ''}, margin {num(margin, digits)}: {how}")  # fmt: skip
    return Part(claim, outcome, detail)


def not_higher(claim: str, x: Sequence[float], y: Sequence[float], *, tol: float, digits: int = 2) -> Part:
    """Part for "x is not higher than y by more than ``tol``", paired by seed."""
    d = np.asarray(x, dtype=float) - np.asarray(y, dtype=float)
    m, h = float(d.mean()), half_width(d)
    if m + h < tol:
        outcome, how = CONFIRMED, "within the tolerance"
    elif m - h > tol:
        outcome, how = CONTRADICTED, "higher by more than the tolerance"
    else:
        outcome, how = INCONCLUSIVE, "the interval straddles the tolerance"
    detail = (f"{pm(x, digits)} against {pm(y, digits)}, excess {m:+.{digits}f} ± {num(h, digits)}, "
              f"tolerance {tol:.{digits}f}: {how}")  # fmt: skip
    return Part(claim, outcome, detail)


def small(claim: str, values: Sequence[float], *, ok: float, bad: float, digits: int = 2) -> Part:
    """Part for "the value is small": confirmed below ``ok``, contradicted above ``bad`` (95% interval)."""
    a = np.asarray(values, dtype=float)
    m, h = float(a.mean()), half_width(a)
    outcome = CONFIRMED if m + h < ok else CONTRADICTED if m - h > bad else INCONCLUSIVE
    return Part(claim, outcome, f"{m:.{digits}f} ± {num(h, digits)}; below {ok:g} confirms, above {bad:g} contradicts")


def large(claim: str, values: Sequence[float], *, ok: float, bad: float, digits: int = 2) -> Part:
    """Part for "the value is large": confirmed above ``ok``, contradicted below ``bad`` (95% interval)."""
    a = np.asarray(values, dtype=float)
    m, h = float(a.mean()), half_width(a)
    outcome = CONFIRMED if m - h > ok else CONTRADICTED if m + h < bad else INCONCLUSIVE
    return Part(claim, outcome, f"{m:.{digits}f} ± {num(h, digits)}; above {ok:g} confirms, below {bad:g} contradicts")


def combine(outcomes: Iterable[str]) -> str:
    """A claim's outcome from its parts' (see the module docstring)."""
    got = list(outcomes)
    if not got:
        raise ValueError("a claim needs at least one part")
    if all(o == CONFIRMED for o in got):
        return CONFIRMED
    if CONTRADICTED in got:
        return PARTLY if CONFIRMED in got else CONTRADICTED
    return INCONCLUSIVE


def verdict(claim: str, parts: Sequence[Part], summary: str = "") -> Verdict:
    outcome = combine(p.outcome for p in parts)
    body = "; ".join(p.text() for p in parts)
    return Verdict(claim, outcome, (summary + " " if summary else "") + body + ".")


def layers_name(layers: Sequence[int]) -> str:
    return "[" + ",".join(map(str, layers)) + "]"


REF = (60, 42, 25, 5)


def verdict_depth(
    rmse: dict[tuple[int, ...], Sequence[float]], secs: dict[tuple[int, ...], Sequence[float]], deepest: tuple[int, ...]
) -> Verdict:
    """Experiment 1: REF reconstructs better than every other depth; the deepest is slower and worse."""
    parts = [lower(f"{layers_name(REF)} below {layers_name(k)}", rmse[REF], v) for k, v in rmse.items() if k != REF]
    parts.append(lower(f"{layers_name(deepest)} slower than {layers_name(REF)} (s)", secs[REF], secs[deepest],
                       tol=TIME_TOL * max(np.mean(secs[REF]), np.mean(secs[deepest])), digits=1))  # fmt: skip
    best = min(rmse, key=lambda k: float(np.mean(rmse[k])))
    return verdict(
        "[60,42,25,5] is the best depth; the deepest is slower and worse", parts,
        f"Lowest mean reconstruction error: {layers_name(best)} ({np.mean(rmse[best]):.3f} degrees).",
    )  # fmt: skip


def verdict_resample(rollout: dict[tuple[tuple[int, ...], int], Sequence[float]], full: int, short: int) -> Verdict:
    """Experiment 2: the DMP's free rollout is better at ``short`` frames than at ``full`` for every network."""
    nets = sorted({k[0] for k in rollout}, key=len)
    parts = [lower(f"{layers_name(n)} rollout at {short} below {full} frames", rollout[(n, short)], rollout[(n, full)])
             for n in nets]  # fmt: skip
    return verdict("resampling to 100 frames makes the DMP's job easier", parts)


def verdict_denoise_cost(clean: Sequence[float], noisy: Sequence[float]) -> Verdict:
    """Experiment 3: training with masking noise raises the clean reconstruction error."""
    part = lower("clean reconstruction error below the denoising one", clean, noisy)
    rel = (np.mean(noisy) / np.mean(clean) - 1) * 100
    return verdict("denoising costs some clean reconstruction accuracy", [part],
                   f"With noise the error is {rel:+.0f}% of the clean model's.")  # fmt: skip


def verdict_basic_dmp(errors: dict[tuple[str, int], float], n_samples: int) -> Verdict:
    """Experiment 4: no per-joint DMP with fewer bases than samples reproduces the walk (deterministic)."""
    fewer = {k: v for k, v in errors.items() if k[1] < n_samples}
    (fit, n_b), best = min(fewer.items(), key=lambda kv: kv[1])
    part = Part(
        f"the best per-joint DMP with fewer bases than the {n_samples} samples ({fit}, {n_b} bases) fails",
        *_threshold_high(best, works=BASIC_WORKS_DEG, fails=BASIC_FAILS_DEG),
    )
    at40 = ", ".join(f"{f} {v:.2f}" for (f, b), v in sorted(errors.items()) if b == 40)
    return verdict("the Basic DMP is not working and needs more bases than samples", [part],
                   f"Rollout error with 40 bases: {at40} degrees.")  # fmt: skip


def _threshold_high(value: float, *, works: float, fails: float) -> tuple[str, str]:
    """Outcome and detail of "this error is too high to work" for a deterministic number."""
    outcome = CONFIRMED if value > fails else CONTRADICTED if value < works else INCONCLUSIVE
    return outcome, f"{value:.2f} degrees; above {fails:g} confirms, below {works:g} contradicts"


def verdict_integrated(rollout: dict[tuple[tuple[int, ...], str | None, str], Sequence[float]], mean_pose: float) -> Verdict:
    """Experiment 5: integrated beats observer everywhere; masking noise makes the observer worse."""
    nets = sorted({k[0] for k in rollout}, key=len)
    parts = []
    for n in nets:
        for nz in (None, "masking"):
            parts.append(lower(f"integrated below observer, {layers_name(n)} noise {nz or 'none'}",
                               rollout[(n, nz, "aedmp")], rollout[(n, nz, "aedmp-observer")]))  # fmt: skip
    for n in nets:
        parts.append(lower(f"the denoising observer worse than the clean one, {layers_name(n)}",
                           rollout[(n, None, "aedmp-observer")], rollout[(n, "masking", "aedmp-observer")]))  # fmt: skip
    worst = max(((n, "masking", "aedmp-observer") for n in nets), key=lambda k: float(np.mean(rollout[k])))
    w = float(np.mean(rollout[worst]))
    near = abs(w - mean_pose) < error_tol([w], [mean_pose])
    summary = (f"The worst denoising observer ({layers_name(worst[0])}) is {w:.3f} degrees from the walk, the "
               f"walk's mean pose {mean_pose:.3f}" + (": it outputs about the mean pose." if near else "."))  # fmt: skip
    return verdict("the integrated AE-DMP is better; the denoising non-integrated one is poor", parts, summary)


def verdict_missing(held: dict[str, tuple[Sequence[float], Sequence[float]]]) -> Verdict:
    """Experiment 6: on held-out walks, ``dae`` fills each missing part better than the training mean."""
    parts = [lower(f"{part}: dae below the mean pose", dae, mean) for part, (dae, mean) in held.items()]
    return verdict("a denoising AE-DMP reconstructs a missing joint", parts,
                   "Mean error over the held-out walks, per missing part.")  # fmt: skip


def verdict_goal(
    joint_effect: Sequence[float], shift_change: Sequence[float], solver_effect: Sequence[float], residual: Sequence[float]
) -> Verdict:
    """Experiment 7: a joint-space goal does nothing; a latent one works; its meaning stays unclear."""
    a = small("an encoded joint-space goal leaves the end knee unmoved (degrees)", np.abs(joint_effect),
              ok=NO_EFFECT * GOAL_ASKED_DEG, bad=AN_EFFECT * GOAL_ASKED_DEG)  # fmt: skip
    b = large("a latent goal shifted by half a std changes the motion (RMS degrees)", shift_change,
              ok=LATENT_WORKS_DEG, bad=LATENT_NO_EFFECT_DEG)  # fmt: skip
    # "unclear meaning" is contradicted when a latent goal solved for a joint-space request delivers it
    eff = np.asarray(solver_effect, dtype=float)
    m, h, res = float(eff.mean()), half_width(eff), float(np.mean(residual))
    if res < SOLVED_DEG and m - h > AN_EFFECT * GOAL_ASKED_DEG:
        outcome = CONTRADICTED
    elif m + h < NO_EFFECT * GOAL_ASKED_DEG:
        outcome = CONFIRMED
    else:
        outcome = INCONCLUSIVE
    c = Part("a latent goal has no clear joint-space meaning", outcome,
             f"the latent goal solved for the request decodes to it within {res:.3f} degrees and moves the end knee "
             f"{m:+.2f} ± {num(h, 2)} of the {GOAL_ASKED_DEG:g} asked; more than {AN_EFFECT * GOAL_ASKED_DEG:g} with a "
             f"match within {SOLVED_DEG:g} contradicts, less than {NO_EFFECT * GOAL_ASKED_DEG:g} confirms")  # fmt: skip
    return verdict(
        "moving the goal in joint space has no effect through the denoising autoencoder; moving it in latent "
        "space works but with unclear meaning", [a, b, c],
    )  # fmt: skip


def verdict_generalisation(
    gen: dict[str, Sequence[float]], demo: dict[str, Sequence[float]], mean_demo: dict[str, Sequence[float]]
) -> Verdict:
    """Experiment 8: the generated movement is as close to held-out trials as its demonstrations' mean.

    Being closer than a single training demonstration is what the research
    showed, and the frame-wise mean of the demonstrations already is (by
    convexity of the RMS distance, nearly always): so each movement also has
    to come no farther from the held-out trials than that mean, a reference
    that learns nothing, within the tolerance.
    """
    parts = []
    for label in gen:
        parts.append(lower(f"{label}: generated closer to held-out trials than a training demonstration is", gen[label],
                           demo[label], digits=2))  # fmt: skip
        parts.append(not_higher(f"{label}: generated no farther from held-out trials than the demonstrations' mean",
                                gen[label], mean_demo[label], tol=error_tol(mean_demo[label]), digits=2))  # fmt: skip
    return verdict("one model learns the movement from several demonstrations", parts)


def verdict_attraction(
    head: Sequence[float], tail: Sequence[float], blend_jump: Sequence[float], own_jump: Sequence[float]
) -> Verdict:
    """Experiment 9: a walk started from the run's state converges to the walk; the blends have no jump."""
    a = lower("the walk from the run's start: last 30% closer to the walk than the first 10%", tail, head, digits=2)
    b = not_higher("largest frame-to-frame change of the blends against the walk's and run's own", blend_jump,
                   own_jump, tol=error_tol(own_jump), digits=2)  # fmt: skip
    return verdict("a walk started from the run's initial state is pulled back to walking; walk and run blend", [a, b])


def verdict_sparsity(
    active: dict[float, Sequence[Sequence[int]]],
    rmse: dict[float, Sequence[float]],
    mean_pose: Sequence[float],
    spread: dict[float, Sequence[float]],
) -> Verdict:
    """Experiment 10 (decoder columns at unit norm): some mu > 0 leaves one active latent unit per movement.

    ``active[mu]``: per seed, the active units of each movement; ``rmse[mu]``: per seed, the mean rollout
    error; ``mean_pose``: per seed, the mean pose's error; ``spread[mu]``: per seed, the latent's spread.
    """
    mus = sorted(m for m in active if m > 0)
    most = {mu: [max(per_seed) for per_seed in active[mu]] for mu in active}
    one = [mu for mu in mus if all(k <= 1 for k in most[mu])]
    counts = "; ".join(f"mu {mu:g}: " + ", ".join("/".join(map(str, s)) for s in active[mu]) for mu in sorted(active))
    summary = f"Active units per seed (walk/run): {counts}."
    if one:
        mu = one[0]
        suffices = lower(f"mu {mu:g}, one unit per movement: rollout error below the mean pose's", rmse[mu],
                         mean_pose, digits=2)  # fmt: skip
        parts = [Part(f"mu {mu:g} leaves at most one active unit per movement in every seed", CONFIRMED,
                      ", ".join(map(str, most[mu])) + " (most per seed)"), suffices]  # fmt: skip
        return verdict("with sparsity a single latent unit suffices per movement", parts, summary)
    top = mus[-1]
    ratio = np.asarray(spread[top], dtype=float) / np.asarray(spread[0.0], dtype=float)
    held = bool(np.all(ratio >= SCALE_HELD))
    several = all(k >= 2 for k in most[top])
    if several and held:
        outcome, how = CONTRADICTED, "every seed keeps two or more units while the code keeps its scale"
    elif several:
        outcome, how = INCONCLUSIVE, "the code shrank instead, so the L1 term was met without switching units off"
    else:
        outcome, how = INCONCLUSIVE, "the seeds disagree"
    part = Part(
        f"at mu {top:g} more than one unit stays active",
        outcome,
        f"most active units per seed {', '.join(map(str, most[top]))}; latent spread "
        f"{', '.join(f'{r:.2f}' for r in ratio)} of mu 0's (below {SCALE_HELD:g} means it shrank): {how}",
    )
    return verdict("with sparsity a single latent unit suffices per movement", [part], summary)


# -- the run ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Settings:
    """What a run trains on and how much: the full reproduction or the quick one of the tests."""

    steps: int
    seeds: tuple[int, ...]
    depths: tuple[tuple[int, ...], ...]
    walk_fps: float  # 35_01 is read at 120 fps and resampled to this when it differs
    walk_frames: int | None  # ... and cut to its first this many frames (None: all)
    nets: tuple[tuple[int, ...], ...]  # experiments 2 and 5
    short_frames: int  # experiment 2
    bases: tuple[int, ...]  # experiment 4
    parts: tuple[str, ...]  # experiment 6
    held_walks_6: tuple[int, ...]
    clip_6: int | None  # experiment 6 fills the first this many frames of each walk (None: all)
    walks_8: tuple[int, ...]  # training walks of experiments 8 to 10
    held_walks_8: tuple[int, ...]
    runs_pool: tuple[int, ...]  # experiment 8 holds one out per seed; 9 and 10 train on all but the last
    frames_8: int
    mus: tuple[float, ...]  # experiment 10, with the decoder constraint; mu 0 and the largest also without


FULL = Settings(
    steps=3000, seeds=(0, 1, 2),
    depths=((50, 5), (36, 5), (36, 20, 5), REF, (60, 42, 36, 20, 12, 5)),
    walk_fps=120.0, walk_frames=None, nets=((36, 20, 5), REF), short_frames=100, bases=(4, 10, 20, 40, 100, 200),
    parts=("rradius", "right-forearm", "rtibia", "right-foreleg"), held_walks_6=(2, 3, 4), clip_6=None,
    walks_8=(2, 3, 4, 5, 6, 7, 8, 9), held_walks_8=(10, 11, 12, 13, 14, 15, 16),
    runs_pool=(17, 19, 20, 21, 22, 23, 24, 25, 26), frames_8=150, mus=(0.0, 0.01, 0.1, 1.0),
)  # fmt: skip
QUICK = Settings(
    steps=2, seeds=(0, 1), depths=(REF, (60, 42, 36, 20, 12, 5)), walk_fps=30.0, walk_frames=40, nets=(REF,),
    short_frames=20, bases=(10, 40), parts=("rtibia",), held_walks_6=(2,), clip_6=24,
    walks_8=(2, 3), held_walks_8=(10,), runs_pool=(17, 19, 20), frames_8=24, mus=(0.0, 1.0),
)  # fmt: skip


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def per_channel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean((a - b) ** 2, axis=0))


def recon_rmse(model, motion) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    m = motion.resample(fps=model.movement(model.label_for(motion)).fps) if motion.fps != model.fps else motion
    v = model_values(m, model.channels)
    e = per_channel(model.autoencode(v), v)
    return float(e.mean()), float(e.max())


@dataclass
class Run:
    settings: Settings
    out: Path
    quick: bool
    parts: list[str] = field(default_factory=list)
    verdicts: list[Verdict] = field(default_factory=list)
    cache: dict[tuple[str, TrainConfig], tuple[Any, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        (self.out / "reproduction").mkdir(parents=True, exist_ok=True)
        self.sk = read_asf(CMU35 / "35.asf")
        walk = read_amc(CMU35 / "35_01.amc", self.sk, fps=120, label="walk")
        walk = walk if self.settings.walk_fps == walk.fps else walk.resample(fps=self.settings.walk_fps)
        self.walk = walk.frames(0, self.settings.walk_frames)
        self.trials: dict[int, Any] = {}

    def trial(self, n: int, label: str):  # type: ignore[no-untyped-def]
        if n not in self.trials:
            self.trials[n] = read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", self.sk, fps=30, label=label)
        return self.trials[n]

    def fit(self, data: str, motions: Sequence[Any], seed: int, **kw: Any) -> tuple[Any, float]:
        """Train (once per data set, config and seed) and time it; ``data`` names the motions."""
        config = TrainConfig(seed=seed, steps=self.settings.steps, **{"layers": REF, "dmp_type": "discrete", **kw})  # the thesis: discrete DMPs
        key = (data, config)
        if key not in self.cache:
            t = time.perf_counter()
            model = train(motions, config)
            self.cache[key] = (model, time.perf_counter() - t)
        return self.cache[key]

    def section(self, title: str, *blocks: str) -> None:
        self.parts.append("\n\n".join([f"## {title}", *blocks]))

    def add(self, v: Verdict) -> str:
        self.verdicts.append(v)
        return f"**Verdict: {v.outcome}.** {v.evidence}"

    def figure(self, kind: str, model, motions, name: str, **kw) -> str:  # type: ignore[no-untyped-def]
        path = self.out / "reproduction" / f"{name}.png"
        plot_to_file(kind, PlotRequest(model=model, model_name=name, motions=tuple(motions), **kw), path, force=True)
        return f"![{name}](reproduction/{path.name})"

    @property
    def seeds_text(self) -> str:
        s = self.settings.seeds
        return f"seed{'s' if len(s) > 1 else ''} {', '.join(map(str, s))}"


# -- the experiments: what each seed measures (a cell of the sweep service), then the report of every seed -----------


def key(*parts: Any) -> str:
    """A measured number's name in a cell's metrics: its parts as JSON (tuples become lists)."""
    return json.dumps(parts, separators=(",", ":"))


class Measured(dict):  # type: ignore[type-arg]
    """A cell's numbers by :func:`key`."""

    def put(self, *parts: Any) -> None:
        self[key(*parts[:-1])] = float(parts[-1])


def over_seeds(results: Sequence[Mapping[str, float]], *parts: Any) -> list[float]:
    """One number of every seed's cell, in the order of the seeds."""
    return [res[key(*parts)] for res in results]


def figure_link(name: str) -> str:
    return f"![{name}](reproduction/{name}.png)"


def measure_walk(r: Run, seed: int) -> Measured:
    """Experiments 1-5 and 7 (and 4, which needs no seed, with the first seed): every model of 35_01."""
    s, walk = r.settings, r.walk
    got = Measured()
    got.put("walk", "channels", len(r.fit("walk", [walk], seed, model="ae")[0].channels))
    for layers in s.depths:  # 1. depth
        model, secs = r.fit("walk", [walk], seed, model="ae", layers=layers)
        rm, worst = recon_rmse(model, walk)
        got.put("depth", layers, "rmse", rm)
        got.put("depth", layers, "max", worst)
        got.put("depth", layers, "secs", secs)
    for layers in s.nets:  # 2. resampling
        for frames in (None, s.short_frames):
            ae, t = r.fit("walk", [walk], seed, model="ae", layers=layers, resample=frames)
            dm, _ = r.fit("walk", [walk], seed, model="aedmp", layers=layers, resample=frames)
            n = frames or walk.n_frames
            got.put("resample", layers, n, "recon", recon_rmse(ae, walk)[0])
            got.put("resample", layers, n, "roll", evaluate(dm, [walk], goal="own").mean_rmse_deg)
            got.put("resample", layers, n, "secs", t)
    clean, _ = r.fit("walk", [walk], seed, model="ae")  # 3. the cost of denoising
    noisy, _ = r.fit("walk", [walk], seed, model="ae", noise="masking", noise_level=MASKING, noise_input="research")
    got.put("denoise", "clean", recon_rmse(clean, walk)[0])
    got.put("denoise", "noisy", recon_rmse(noisy, walk)[0])
    if seed == s.seeds[0]:  # 4. the per-joint DMP: exact, no seed
        y = model_values(walk, clean.channels)
        for n_b in s.bases:
            for fit in ("ridge", "lwr", "rollout"):
                d = DiscreteDMP(n_bases=n_b, fit=fit).fit_demos(y, 1 / walk.fps)
                got.put("basic", fit, n_b, float(per_channel(d.rollout(), y).mean()))
    dae = None  # 5. observer against integrated
    for layers in s.nets:
        for noise in (None, "masking"):
            for kind in ("aedmp-observer", "aedmp"):
                kw = {"noise": "masking", "noise_level": MASKING, "noise_input": "research"} if noise else {}
                model, t = r.fit("walk", [walk], seed, model=kind, layers=layers, **kw)
                got.put("integrated", layers, noise or "-", kind, "roll", evaluate(model, [walk], goal="own").mean_rmse_deg)
                got.put("integrated", layers, noise or "-", kind, "secs", t)
                if layers == REF and noise and kind == "aedmp":
                    dae = model
    assert dae is not None
    y = model_values(walk, dae.channels)
    got.put("integrated", "mean pose", float(per_channel(y, np.broadcast_to(y.mean(axis=0), y.shape)).mean()))
    if seed == s.seeds[0]:
        r.figure("loss", dae, [walk], "exp5-loss")
    base = generate_values(dae, "walk")  # 7. goals, on the denoising integrated model of experiment 5
    g_stored = dae.movement("walk").dmp.goal_
    pose = model_values(walk, dae.channels)[-1].copy()
    j = dae.channels.index("rtibia.rx")
    pose[j] += GOAL_ASKED_DEG
    via_joint = generate_values(dae, "walk", goal=dae.encode(pose[None])[0])  # the research's way
    z_walk = dae.encode(model_values(walk, dae.channels))
    shift = generate_values(dae, "walk", goal=g_stored + 0.5 * np.std(z_walk, axis=0))
    sol = solve_goal(dae, "walk", {"rtibia.rx": float(pose[j])})
    via_solver = generate_values(dae, "walk", goal=sol.goal)
    n_end = max(1, base.shape[0] // 10)
    for name, x in (("joint", via_joint), ("shift", shift), ("solver", via_solver)):
        got.put("goal", f"{name} end", float(x[-n_end:, j].mean() - base[-n_end:, j].mean()))
        got.put("goal", f"{name} whole", rms(x, base))
    got.put("goal", "residual", sol.residual_deg)
    got.put("goal", "stored", sol.unmodified_residual_deg)
    return got


def missing_motions(r: Run) -> tuple[list[Any], list[Any]]:
    """Experiment 6's walks: the training walk and the held-out ones (clipped in the quick run)."""
    s, walk = r.settings, r.walk
    held = [r.trial(n, "walk").frames(0, s.clip_6) for n in s.held_walks_6]
    return [walk.frames(0, None if s.clip_6 is None else round(s.clip_6 * walk.fps / 30)), *held], held


MISSING_METHODS = ("dae", "latent", "mean")


def fig_channel_6(r: Run) -> str:
    s = r.settings
    return "rtibia.rx" if "rtibia" in s.parts else resolve_channels(s.parts[0], r.sk)[0]


def measure_missing(r: Run, seed: int) -> Measured:
    """Experiment 6: a limb-dropping AE-DMP fills a missing joint of the training walk and of held-out walks."""
    s, walk = r.settings, r.walk
    motions, held = missing_motions(r)
    got = Measured()
    dae, _ = r.fit("walk", [walk], seed, model="aedmp", noise="limbs", noise_level=LIMBS)
    for part in s.parts:
        chans = resolve_channels(part, r.sk)
        for m in motions:
            for meth in MISSING_METHODS:
                got.put("missing", part, m.name, meth, reconstruct(dae, m, missing=chans, method=meth).mean_rmse_deg)
    if seed == s.seeds[0]:
        c = fig_channel_6(r)
        r.figure("reconstruction", dae, [held[0]], "exp6-reconstruction", channel=c, missing=(c.split(".")[0],))
    return got


def splits_8(r: Run, seed: int) -> dict[str, tuple[tuple[int, ...], tuple[int, ...]]]:
    """Experiment 8's training and held-out trials per movement for a seed (each seed holds out another run)."""
    s = r.settings
    held_run = s.runs_pool[-1 - s.seeds.index(seed) % len(s.runs_pool)]
    return {"walk": (s.walks_8, s.held_walks_8), "run": (tuple(n for n in s.runs_pool if n != held_run), (held_run,))}


def measure_generalisation(r: Run, seed: int) -> Measured:
    """Experiment 8: one model per movement from several demonstrations, against held-out trials."""
    s = r.settings
    got = Measured()
    for label, (train_ids, held_ids) in splits_8(r, seed).items():
        demos = [r.trial(n, label) for n in train_ids]
        held = [r.trial(n, label) for n in held_ids]
        model, t = r.fit(f"{label} {train_ids}", demos, seed, resample=s.frames_8)
        g = generate_values(model, label)

        def at_len(m):  # type: ignore[no-untyped-def]
            return resample_values(model_values(m, model.channels), s.frames_8)

        vd, vh = [at_len(m) for m in demos], [at_len(m) for m in held]
        avg = np.mean(vd, axis=0)
        got.put("gen", label, "generated", float(np.mean([rms(g, h) for h in vh])))
        got.put("gen", label, "demo", float(np.mean([rms(d, h) for d in vd for h in vh])))
        got.put("gen", label, "mean demo", float(np.mean([rms(avg, h) for h in vh])))
        got.put("gen", label, "secs", t)
        if seed == s.seeds[0] and label == "walk":
            r.figure("joints", model, demos[:1], "exp8-joints", channel="rtibia.rx")
    return got


def walk_run(r: Run) -> tuple[str, list[Any]]:
    s = r.settings
    runs = s.runs_pool[:-1]
    return f"walk {s.walks_8} run {runs}", [r.trial(n, "walk") for n in s.walks_8] + [r.trial(n, "run") for n in runs]


def centres_9(s: Settings) -> tuple[int, int]:
    return s.frames_8 // 6, s.frames_8 // 2


def variants_10(s: Settings) -> list[tuple[float, bool]]:
    return [(mu, True) for mu in s.mus] + [(mu, False) for mu in (0.0, s.mus[-1])]


def measure_walk_run(r: Run, seed: int) -> Measured:
    """Experiments 9 and 10: walk and run in one model, and its sparse variants."""
    s = r.settings
    name, wr = walk_run(r)
    got = Measured()
    both, t = r.fit(name, wr, seed, resample=s.frames_8)  # 9.
    for lab in ("walk", "run"):
        scores = evaluate(both, [m for m in wr if m.label == lab], goal="own").motions
        got.put("walkrun", f"alone {lab}", float(np.mean([x.mean_rmse_deg for x in scores])))
    walk_g = generate_values(both, "walk")
    run_g = generate_values(both, "run", frames=s.frames_8)
    run_mv = both.movement("run").dmp
    from_run = generate_values(both, "walk", start=(run_mv.y0_, run_mv.yd0_))
    tail = slice(int(0.7 * walk_g.shape[0]), None)
    head = slice(0, max(2, walk_g.shape[0] // 10))
    got.put("walkrun", "head", rms(from_run[head], walk_g[head]))
    got.put("walkrun", "tail", rms(from_run[tail], walk_g[tail]))
    jumps = []
    n_end = max(2, s.frames_8 // 15)
    for c in centres_9(s):
        b = blend(both, "walk", "run", center=c, frames=s.frames_8)
        x = both.decode(b.z)
        got.put("walkrun", f"start {c:g}", rms(x[:n_end], walk_g[:n_end]))
        got.put("walkrun", f"end {c:g}", rms(x[-n_end:], run_g[-n_end:]))
        jumps.append(float(np.abs(np.diff(x, axis=0)).max()))
        if seed == s.seeds[0] and c == s.frames_8 // 2:
            render_to_file(both.map.complete(x, b.fill, name="walk-to-run", fps=b.fps, label="walk"),
                           r.out / "reproduction" / "exp9-walk-to-run.png", force=True)  # fmt: skip
    got.put("walkrun", "blend jump", max(jumps))
    got.put("walkrun", "own jump", max(float(np.abs(np.diff(v, axis=0)).max()) for v in (walk_g, run_g)))
    got.put("walkrun", "secs", t)
    if seed == s.seeds[0]:
        r.figure("latent", both, wr, "exp9-latent")
    y = [model_values(m, both.channels) for m in wr]  # 10. (the channels are the data's: the same for every seed)
    for mu, norm in variants_10(s):
        model, t = r.fit(name, wr, seed, resample=s.frames_8, sparsity=mu, decoder_norm=norm)
        spreads = []
        for i, lab in enumerate(("walk", "run")):
            z = np.concatenate([model.encode(v) for v, m in zip(y, wr) if m.label == lab])
            sd = z.std(axis=0)
            got.put("sparsity", mu, norm, "active", i, int((sd > ACTIVE * sd.max()).sum()))
            spreads.append(float(np.sqrt(np.mean(sd**2))))
        net = torch_network(model.config, len(model.channels), model.codec.net.state)
        w = net.first_decoder_weight().detach().double().norm(dim=0).numpy()
        for k, value in (("rmse", evaluate(model, wr, goal="own").mean_rmse_deg), ("spread", float(np.mean(spreads))),
                         ("norm", float(w.mean())), ("norm dev", float(np.abs(w - 1).max())), ("secs", t)):
            got.put("sparsity", mu, norm, k, value)  # fmt: skip
    got.put("sparsity", "mean pose",
            float(np.mean([per_channel(v, np.broadcast_to(np.concatenate(y).mean(axis=0), v.shape)).mean() for v in y])))
    return got


GROUPS: dict[str, Callable[[Run, int], Measured]] = {
    "walk": measure_walk,
    "walk-run": measure_walk_run,
    "generalisation": measure_generalisation,
    "missing": measure_missing,
}
"""The cells of a run, one per group and seed, longest first (so that the workers finish together)."""


_warm: list[bool] = []


def warm_up(r: Run) -> None:
    """Train once, untimed, in a process that has not trained yet: the first training of a process also loads
    what training imports lazily, which would otherwise count in the training time of whichever model came first."""
    if not _warm:
        train([r.walk.frames(0, 12)], TrainConfig(steps=1, layers=REF, dmp_type="discrete", root="in-place"))
        _warm.append(True)


def experiment_cell(shared: tuple[Settings, Path, bool], cell: Cell) -> dict[str, float]:
    """One group of experiments for one seed, as a cell of the sweep service (in any process)."""
    settings, out, quick = shared
    r = Run(settings, out, quick)
    warm_up(r)
    got = GROUPS[cell.params["group"]](r, cell.seed)
    got.put("models", len(r.cache))
    return dict(got)


def report_depth(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s, walk = r.settings, r.walk
    rmse = {k: over_seeds(res, "depth", k, "rmse") for k in s.depths}
    secs = {k: over_seeds(res, "depth", k, "secs") for k in s.depths}
    worst = {k: over_seeds(res, "depth", k, "max") for k in s.depths}
    rows = [[",".join(map(str, k)), pm(rmse[k]), pm(worst[k], 2), pm(secs[k], 1)] for k in s.depths]
    r.section(
        "1. Autoencoder depth",
        f"The autoencoder alone (`ae`), {s.steps} Adam steps on 35_01 ({walk.n_frames} frames at {walk.fps:g} fps, "
        f"{int(res[0][key('walk', 'channels')])} channels), {r.seeds_text}; reconstruction "
        "RMSE per channel, mean and max over channels, in degrees (mean ± standard deviation over seeds).",
        table(["layers", "mean RMSE", "max RMSE", "train (s)"], rows),
        r.add(verdict_depth(rmse, secs, s.depths[-1])),
    )


def report_resample(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s, walk = r.settings, r.walk
    keys = [(layers, frames or walk.n_frames) for layers in s.nets for frames in (None, s.short_frames)]
    recon = {k: over_seeds(res, "resample", *k, "recon") for k in keys}
    roll = {k: over_seeds(res, "resample", *k, "roll") for k in keys}
    secs = {k: over_seeds(res, "resample", *k, "secs") for k in keys}
    rows = [[",".join(map(str, k[0])), k[1], pm(recon[k]), pm(roll[k]), pm(secs[k], 1)] for k in keys]
    r.section(
        f"2. Full {walk.n_frames} frames against resampled to {s.short_frames}",
        "Reconstruction of the `ae` and the free-rollout RMSE of an `aedmp` with the same layers (degrees, "
        f"{r.seeds_text}); {s.short_frames} frames cover the same {walk.duration:.1f} s.",
        table(["layers", "frames", "ae reconstruction", "aedmp rollout", "ae train (s)"], rows),
        r.add(verdict_resample(roll, walk.n_frames, s.short_frames)),
    )


def report_denoise(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s = r.settings
    clean, noisy = over_seeds(res, "denoise", "clean"), over_seeds(res, "denoise", "noisy")
    r.section(
        "3. The reconstruction cost of denoising",
        f"[60,42,25,5] `ae` on 35_01, {s.steps} steps, {r.seeds_text}, without and with masking noise {MASKING:g} (the "
        f"research's form: inputs zeroed, first-layer weights scaled by {1 - MASKING:g} at test time).",
        table(["training", "clean reconstruction RMSE"], [["no noise", pm(clean)], [f"masking {MASKING:g}", pm(noisy)]]),
        r.add(verdict_denoise_cost(clean, noisy)),
    )


def report_basic(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s, walk = r.settings, r.walk
    rows, errors = [], {}
    for n_b in s.bases:
        row: list[object] = [n_b]
        for fit in ("ridge", "lwr", "rollout"):
            errors[(fit, n_b)] = res[0][key("basic", fit, n_b)]
            row.append(f"{errors[(fit, n_b)]:.3f}")
        rows.append(row)
    r.section(
        "4. The per-joint Basic DMP",
        f"One DMP per channel on 35_01 ({walk.n_frames} frames), free rollout from the first position and velocity; "
        "mean per-channel RMSE in degrees. The research used fewer samples than bases and LWR. No training, no "
        "seeds: the numbers are exact.",
        table(["bases", "ridge", "LWR", "rollout (default)"], rows),
        r.add(verdict_basic_dmp(errors, walk.n_frames)),
    )


def report_integrated(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s = r.settings
    keys = [(layers, noise, kind) for layers in s.nets for noise in (None, "masking") for kind in ("aedmp-observer", "aedmp")]
    roll = {k: over_seeds(res, "integrated", k[0], k[1] or "-", k[2], "roll") for k in keys}
    secs = {k: over_seeds(res, "integrated", k[0], k[1] or "-", k[2], "secs") for k in keys}
    mean_pose = res[0][key("integrated", "mean pose")]
    rows = [[k[2], ",".join(map(str, k[0])), k[1] or "-", pm(v), pm(secs[k], 1)] for k, v in roll.items()]
    r.section(
        "5. Non-integrated (observer) against integrated AE-DMP",
        f"Free-rollout RMSE on 35_01 (degrees), {s.steps} steps, {r.seeds_text}, with and without masking noise "
        f"{MASKING:g}; the walk's mean pose is {mean_pose:.3f} degrees from it. The loss figure is seed {s.seeds[0]}'s "
        "denoising integrated model.",
        table(["model", "layers", "noise", "rollout RMSE", "train (s)"], rows),
        figure_link("exp5-loss"),
        r.add(verdict_integrated(roll, mean_pose)),
    )


def report_missing(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s, walk = r.settings, r.walk
    motions, held = missing_motions(r)
    errs = {(part, m.name, meth): over_seeds(res, "missing", part, m.name, meth)
            for part in s.parts for m in motions for meth in MISSING_METHODS}  # fmt: skip
    rows = [[part, len(resolve_channels(part, r.sk))] + [pm(errs[(part, m.name, meth)], 2) for m in motions for meth in MISSING_METHODS]
            for part in s.parts]  # fmt: skip
    held_mean = {
        part: tuple(list(np.mean([errs[(part, m.name, meth)] for m in held], axis=0)) for meth in ("dae", "mean"))
        for part in s.parts
    }
    header = ["missing", "channels"] + [f"{m.name} {meth}" for m in motions for meth in MISSING_METHODS]
    r.section(
        "6. Missing-joint reconstruction with the denoising AE-DMP",
        f"An `aedmp` trained on 35_01 ({walk.fps:g} fps) with limb-dropping noise {LIMBS:g}, {r.seeds_text}; the joint is "
        f"missing in every frame of the training walk and of {len(held)} held-out walk{'s' if len(held) > 1 else ''} "
        + ("(30 fps)" if walk.fps == 30 else f"(30 fps, resampled to the model's {walk.fps:g} fps and back)")
        + ("" if s.clip_6 is None else f", the first {s.clip_6 / 30:.1f} s of each")
        + ". RMS error over the missing values, degrees; the verdict uses the held-out walks only.",
        table(header, rows),
        figure_link("exp6-reconstruction"),
        r.add(verdict_missing(held_mean)),  # type: ignore[arg-type]
    )


def report_goal(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    cols = {name: over_seeds(res, "goal", name) for name in
            ("joint end", "joint whole", "shift end", "shift whole", "solver end", "solver whole", "residual", "stored")}  # fmt: skip
    rows = [
        [f"joint-space goal (+{GOAL_ASKED_DEG:g} degrees knee), encoded", pm(cols["joint end"], 2), pm(cols["joint whole"], 2)],
        ["latent goal moved by half a std", pm(cols["shift end"], 2), pm(cols["shift whole"], 2)],
        [f"latent goal solved for the +{GOAL_ASKED_DEG:g} knee (mocapdmp)", pm(cols["solver end"], 2), pm(cols["solver whole"], 2)],
    ]  # fmt: skip
    r.section(
        "7. Goal change in joint space and in latent space",
        f"The denoising integrated models of experiment 5 ({r.seeds_text}). The walk's goal pose with the knee "
        f"(rtibia.rx) bent {GOAL_ASKED_DEG:g} degrees more: encoded directly (the research), a latent goal moved by "
        "half a standard deviation, and the latent goal solved so that its decoding matches the request (the "
        f"stored goal decodes {pm(cols['stored'], 2)} degrees from it). Change of the knee over the last 10% of "
        "frames, and RMS change of the whole motion (degrees).",
        table(["goal", "knee change at the end", "whole-motion change"], rows),
        r.add(verdict_goal(cols["joint end"], cols["shift whole"], cols["solver end"], cols["residual"])),
    )


def report_generalisation(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s = r.settings
    labels = ("walk", "run")
    gen = {lab: over_seeds(res, "gen", lab, "generated") for lab in labels}
    demo = {lab: over_seeds(res, "gen", lab, "demo") for lab in labels}
    mean_demo = {lab: over_seeds(res, "gen", lab, "mean demo") for lab in labels}
    secs = {lab: over_seeds(res, "gen", lab, "secs") for lab in labels}
    held_names = {lab: sorted({f"35_{n:02d}" for seed in s.seeds for n in splits_8(r, seed)[lab][1]}) for lab in labels}
    rows = [[lab, len(s.walks_8) if lab == "walk" else len(s.runs_pool) - 1, ", ".join(held_names[lab]),
             pm(secs[lab], 0), pm(gen[lab], 2), pm(demo[lab], 2), pm(mean_demo[lab], 2)] for lab in gen]  # fmt: skip
    r.section(
        f"8. Generalisation: several demonstrations at {s.frames_8} frames in one model",
        f"An `aedmp` per movement on the training trials resampled to {s.frames_8} frames ({s.steps} steps, "
        f"{r.seeds_text}); each run model holds out a different run (one per seed), the walk models hold out the "
        "same walks. RMS distance (over channels and frames, degrees) to the held-out trials of the same movement: "
        "of the generated movement (stored start and goal), of each training demonstration (the average over "
        "them), and of the demonstrations' frame-wise mean (a reference, not a model).",
        table(["movement", "demos", "held out", "train (s)", "generated", "a demonstration", "their mean"], rows),
        figure_link("exp8-joints"),
        r.add(verdict_generalisation(gen, demo, mean_demo)),
    )


def report_walk_run(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s = r.settings
    c1, c2 = centres_9(s)
    names = ["alone walk", "alone run", "head", "tail", f"start {c1:g}", f"end {c1:g}", f"start {c2:g}", f"end {c2:g}",
             "blend jump", "own jump", "secs"]  # fmt: skip
    cols = {n: over_seeds(res, "walkrun", n) for n in names}
    n_end = max(2, s.frames_8 // 15)
    rows = [
        ["each movement alone, free rollout (walk / run)", f"{pm(cols['alone walk'], 2)} / {pm(cols['alone run'], 2)}"],
        ["walk started from the run's state: first 10% vs the walk", pm(cols["head"], 2)],
        ["walk started from the run's state: last 30% vs the walk", pm(cols["tail"], 2)],
        [f"walk -> run centred at frame {c1:g}: first / last {n_end} frames vs the walk / the run",
         f"{pm(cols[f'start {c1:g}'], 2)} / {pm(cols[f'end {c1:g}'], 2)}"],
        [f"walk -> run centred at frame {c2:g}: first / last {n_end} frames vs the walk / the run",
         f"{pm(cols[f'start {c2:g}'], 2)} / {pm(cols[f'end {c2:g}'], 2)}"],
        ["largest frame-to-frame change: the blends", pm(cols["blend jump"], 2)],
        ["largest frame-to-frame change: the generated walk and run", pm(cols["own jump"], 2)],
    ]  # fmt: skip
    r.section(
        "9. Walk and run in one model, one shared normaliser",
        f"An `aedmp` on {len(s.walks_8)} walks and {len(s.runs_pool) - 1} runs at {s.frames_8} frames "
        f"({pm(cols['secs'], 0)} s, {s.steps} steps, {r.seeds_text}), one normaliser for both (the research normalised "
        "each movement by its own statistics and could not decode their blend). RMS, degrees. The figures are seed "
        f"{s.seeds[0]}'s.",
        table(["experiment", "RMS (degrees)"], rows),
        "![walk to run](reproduction/exp9-walk-to-run.png)",
        figure_link("exp9-latent"),
        r.add(verdict_attraction(cols["head"], cols["tail"], cols["blend jump"], cols["own jump"])),
    )


def report_sparsity(r: Run, res: Sequence[Mapping[str, float]]) -> None:
    s = r.settings
    variants = variants_10(s)
    active = {v: [[int(x[key("sparsity", *v, "active", i)]) for i in range(2)] for x in res] for v in variants}
    cols = {(k, *v): over_seeds(res, "sparsity", *v, k) for v in variants for k in ("rmse", "spread", "norm", "norm dev", "secs")}
    mean_pose = res[0][key("sparsity", "mean pose")]
    rows = [[f"{mu:g}", "unit-norm" if norm else "free", " ".join("/".join(map(str, c)) for c in active[(mu, norm)]),
             pm(cols[("spread", mu, norm)], 3), pm(cols[("norm", mu, norm)], 3), pm(cols[("rmse", mu, norm)], 2),
             pm(cols[("secs", mu, norm)], 0)] for mu, norm in variants]  # fmt: skip
    dev = max(max(cols[("norm dev", mu, True)]) for mu in s.mus)
    top = s.mus[-1]
    free_shrink = np.mean(cols[("spread", top, False)]) / np.mean(cols[("spread", 0.0, False)])
    norm_shrink = np.mean(cols[("spread", top, True)]) / np.mean(cols[("spread", 0.0, True)])
    free_growth = np.mean(cols[("norm", top, False)]) / np.mean(cols[("norm", 0.0, False)])
    r.section(
        "10. Sparsity",
        f"The walk-and-run model of experiment 9 with mu times the mean absolute latent value added to its loss "
        f"({r.seeds_text}). \"unit-norm\": each latent unit's column of the first decoder weight is projected back "
        f"to norm 1 after every step (`decoder_norm`; largest deviation after training {dev:.1e}), as the dictionary "
        "in sparse coding, so that the decoder's first layer cannot grow to undo a smaller code; \"free\": without "
        "the constraint (the earlier form of this experiment). A latent unit counts as active for a movement when "
        f"its standard deviation over that movement's frames is above {ACTIVE:.0%} of the most active unit's (listed per seed, "
        f"walk/run). Latent spread: the RMS of the units' standard deviations. The mean pose is {mean_pose:.2f} "
        "degrees from the trials.",
        table(["mu", "decoder", "active units per seed", "latent spread", "decoder column norm", "mean rollout RMSE",
               "train (s)"], rows),  # fmt: skip
        f"At mu {top:g} the free model's code spread is {free_shrink:.2f} times its mu-0 value and its first "
        f"decoder columns' norm {free_growth:.2f} times; with unit-norm columns the spread is {norm_shrink:.2f} "
        "times its mu-0 value"
        + (", so the later decoder layers still make up for a smaller code." if norm_shrink < SCALE_HELD else "."),
        r.add(verdict_sparsity(
            {mu: active[(mu, True)] for mu in s.mus}, {mu: cols[("rmse", mu, True)] for mu in s.mus},
            [mean_pose] * len(s.seeds), {mu: cols[("spread", mu, True)] for mu in s.mus},
        )),  # fmt: skip
    )


REPORTS: tuple[tuple[str, Callable[[Run, Sequence[Mapping[str, float]]], None]], ...] = (
    ("walk", report_depth), ("walk", report_resample), ("walk", report_denoise), ("walk", report_basic),
    ("walk", report_integrated), ("missing", report_missing), ("walk", report_goal),
    ("generalisation", report_generalisation), ("walk-run", report_walk_run), ("walk-run", report_sparsity),
)  # fmt: skip
"""Experiments 1 to 10 in order: the group whose cells measured it, and the function that writes its section."""


def run(
    settings: Settings,
    out: Path,
    *,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
    workers: int = 0,
    engine: str = "local",
    threads: int | None = None,
    sweep: Path | None = None,
) -> Path:
    """Run every experiment and write ``out/reproduction.md`` (figures in ``out/reproduction/``).

    Each group of experiments (:data:`GROUPS`) for each seed is a cell of the sweep service
    (:func:`mocapdmp.services.sweep.run_cells`), run ``workers`` at a time (0: in this process); with
    ``sweep``, every cell is kept in that sweep file as it finishes and a rerun reuses it (its figures
    are those the first run drew in ``out``).
    """
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    out.mkdir(parents=True, exist_ok=True)
    r = Run(settings, out, quick)
    cells = [Cell(params={"group": g}, fold=0, seed=seed) for g in GROUPS for seed in settings.seeds]

    def report(event: SweepEvent) -> None:
        if progress is not None and event.row is not None:
            what = f"{event.row.params['group']} seed {event.row.seed}"
            progress(f"{what} {'failed: ' + event.row.error if event.row.error else 'done'} at "
                     f"{time.perf_counter() - t_start:.0f} s ({event.done}/{event.total})")  # fmt: skip

    protocol = {"kind": "benchmarks/reproduce.py", "settings": json.loads(json.dumps(dataclasses.asdict(settings))),
                "out": str(out.resolve())}  # fmt: skip
    result = run_cells(cells, experiment_cell, (settings, out, quick), engine=engine, workers=workers, threads=threads,
                       out=sweep, protocol=protocol, same=("kind", "settings", "out"), progress=report)  # fmt: skip
    failed = [row for row in result.rows if not row.ok]
    if failed:
        raise RuntimeError(f"{failed[0].params['group']} seed {failed[0].seed} failed: {failed[0].error}")
    by_group: dict[str, list[Mapping[str, float]]] = {g: [] for g in GROUPS}
    for row in result.rows:  # cells are planned by group, then seed: each group's list is in the seeds' order
        by_group[row.params["group"]].append(row.metrics)
    for group, write in REPORTS:
        write(r, by_group[group])
    models = int(sum(row.metrics[key("models")] for row in result.rows))

    counts = {o: sum(v.outcome == o for v in r.verdicts) for o in OUTCOMES}
    head = [
        "# Reproducing the research on real data",
        "",
        f"Written by `benchmarks/reproduce.py{' --quick' if quick else ''}` on {today()}, {machine()}; "
        f"torch threads {torch.get_num_threads()}; whole run {time.perf_counter() - t_start:.0f} s ({result.engine}; load average "
        f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end: training times depend on it); {r.seeds_text}; "
        f"{settings.steps} training steps per "
        f"model; {models} models trained. CMU subject 35 from `../shared/data/cmu35` (35_01 at "
        f"{r.walk.fps:g} fps, the other trials at 30 fps); latent 5, 40 bases, the research's 60,42,25,5 network "
        "unless a row says otherwise. Tables give the mean ± standard deviation over seeds.",
        "",
        "How a verdict is decided: each model is trained once per seed and comparisons are paired by seed. A "
        f"difference counts only when its mean exceeds the margin: the larger of a tolerance ({REL_TOL:.0%} of the "
        f"larger mean error, at least {ABS_TOL:g} degrees; {TIME_TOL:.0%} for training times) and the half-width of "
        f"its {CONFIDENCE:.0%} t-interval over the seeds. A claimed difference whose interval lies inside the "
        "tolerance is contradicted (equal within the tolerance); otherwise it is inconclusive. Claims about the "
        "size of one number use the thresholds their evidence states. A claim of several parts is confirmed when "
        "every part is, contradicted when a part is and none is confirmed, partly confirmed when parts go both "
        "ways, inconclusive otherwise.",
        "",
    ]
    if quick:
        head += ["**Quick mode: too few training steps for the verdicts to mean anything.**", ""]
    head += [
        "Outcomes: " + ", ".join(f"{n} {o}" for o, n in counts.items() if n) + ".",
        "",
        "## Verdicts",
        "",
        table(["claim", "verdict", "evidence"], [[v.claim, v.outcome, v.evidence] for v in r.verdicts]),
        "",
    ]
    text = "\n".join(head) + "\n" + "\n\n".join(r.parts) + "\n"
    path = out / "reproduction.md"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a few steps, two seeds, few trials (seconds, for the tests)")
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="folder for reproduction.md and its figures")
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads (default 1: these small networks gain nothing from more, and a shared "
                   "machine makes several threads wait on each other)")  # fmt: skip
    p.add_argument("--workers", type=int, default=1,
                   help="cells (a group of experiments for one seed) at a time, each in a worker process of the sweep "
                   "service (0: in this process)")  # fmt: skip
    p.add_argument("--engine", default="local", help="local or ray (the sweep service's engines)")
    p.add_argument("--sweep", type=Path, default=None, metavar="FILE.h5",
                   help="keep every cell in this sweep file as it finishes; a rerun reuses them")  # fmt: skip
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    t = time.perf_counter()
    path = run(QUICK if args.quick else FULL, args.out, quick=args.quick, progress=lambda m: print(m, file=sys.stderr),
               workers=args.workers, engine=args.engine, threads=args.threads, sweep=args.sweep)  # fmt: skip
    print(f"wrote {path} in {time.perf_counter() - t:.0f} s")


if __name__ == "__main__":
    main()
