"""Choosing the constraints' root weight by the dynamics, on trials no physics or dynamics figure reports.

A default ``train`` on CMU subject 35's walks 35_07-12 and runs 35_24-26 at
30 fps (the physics and dynamics benchmarks report models of walks 35_01-06
and runs 35_17, 35_19-23). For each setting of :class:`ConstraintWeights`
tried, a 150-frame walk and run are generated with the constraints and
measured from outside: the MuJoCo root residual and its torque
(:mod:`mocapdmp.dynamics`), the COM residual, and issue 22's kinematic checks
(:mod:`mocapdmp.core.measures`). The goal: every kinematic check met, then the
lowest root residual relative to issue 23's allowance (1.25 x the training
trials' + 0.02 body weight), walk and run averaged. The constraints serve
every model kind, so the same walk and run of the per-channel DMP kinds
(``--model dmp``, discrete and rhythmic: no latent space to move in, only
the residual and the root) must keep their feet as well (no frame below,
skating at most 0.25 m/s).

    python benchmarks/tune_constraints.py [--no-write]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import time
from collections.abc import Iterator

import numpy as np

from _report import CMU35, machine, table, today, update_section
from mocapdmp.core.contacts import learn_ground
from mocapdmp.core.measures import Baseline, measure
from mocapdmp.io import read_amc, read_asf
from mocapdmp.models import TrainConfig
from mocapdmp.models import constraints
from mocapdmp.models.constraints import Constraints, ConstraintWeights
from mocapdmp.models.generation import generate
from mocapdmp.models.pipeline import Travel
from mocapdmp.services import train
from mocapdmp.services.dynamics import _body_for, motion_dynamics

WALKS = range(7, 13)
RUNS = (24, 25, 26)
TRIED = [{}, {"root": 10.0}, {"root": 30.0}, {"root": 100.0}, {"smooth": 10.0}, {"smooth": 100.0},
         {"residual_smooth": 3000.0}, {"slide": 1.0}, {"rest": 0.3}, {"data": 3.0}, {"root": 10.0, "slide": 1.0},
         {"root": 30.0, "slide": 1.0}, {"root": 10.0, "root_speed": 0.1}, {"root": 30.0, "root_speed": 0.1}, {"root": 3.0}, {"root": 5.0}, {"root": 3.0, "slide": 1.0},
         {"root": 3.0, "slide": 1.0, "limits": 10000.0},
         *({"root": 3.0, "slide": 1.0, "limits": 10000.0, "balance": b} for b in (10.0, 30.0, 100.0, 300.0, 1000.0)),
         *({"root": 3.0, "slide": 1.0, "limits": 10000.0, "balance": b, "skim": k} for k in (3.0, 10.0)
           for b in (0.0, 100.0, 300.0, 1000.0))]  # fmt: skip
"""Each a change from the weights the constraints issue chose (``{}``: those), in the order they were tried."""
DEFAULTS = {k: getattr(ConstraintWeights(), k) for k in ("root", "slide", "limits", "balance", "skim")}
"""The constraints' defaults, as a change of the grid above."""
SOLVER = [{**DEFAULTS, "solver": s} for s in ("unscaled", (0.1, 1.0), (0.3, 3.0))]
"""The defaults again with the solver's units changed (``constraints.ROOT_SCALE``, ``RESIDUAL_SCALE``; unscaled:
skeleton units and raw channel values, as before they existed)."""
TIE = 0.02
"""Scores (root residual over allowance) closer than this to the lowest count as level with it."""


def name_of(change: dict[str, object], current: ConstraintWeights) -> str:
    if not change:
        return "as in issue 22 (" + ", ".join(f"{k}={getattr(current, k):g}" for k in ("root", "smooth", "slide")) + ")"
    solver = change.get("solver")
    weights = ", ".join(f"{k}={v:g}" for k, v in change.items() if k != "solver")
    if solver is None:
        return weights
    units = "skeleton units" if solver == "unscaled" else "root in {:g} m, residual in {:g} spreads".format(*solver)
    return f"the defaults, solver units: {units}"


@contextlib.contextmanager
def solver_units(solver: object) -> Iterator[None]:
    """The constraints solved in other units for the block (None: as they are)."""
    saved = constraints.ROOT_SCALE, constraints.RESIDUAL_SCALE, constraints.build_problem
    if solver == "unscaled":
        build = constraints.build_problem

        def unscaled(*a: object, **k: object) -> constraints.Problem:
            problem = build(*a, **k)
            return dataclasses.replace(problem, scale=np.ones_like(problem.x0))

        constraints.build_problem = unscaled
    elif solver is not None:
        constraints.ROOT_SCALE, constraints.RESIDUAL_SCALE = solver  # type: ignore[misc]
    try:
        yield
    finally:
        constraints.ROOT_SCALE, constraints.RESIDUAL_SCALE, constraints.build_problem = saved


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    t0, load0 = time.perf_counter(), os.getloadavg()[0]
    sk = read_asf(CMU35 / "35.asf")
    motions = [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="walk") for n in WALKS]
    motions += [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="run") for n in RUNS]
    model = train(motions, TrainConfig())
    others = {"dmp, discrete": train(motions, TrainConfig(model="dmp", n_bases=20, dmp_type="discrete")),
              "dmp, rhythmic": train(motions, TrainConfig(model="dmp", n_bases=15, dmp_type="rhythmic"))}  # fmt: skip
    base, ground = Baseline.from_motions(motions), learn_ground(motions)
    g = model.grounding.ground
    body = _body_for(model.skeleton, g)
    allowance = {}
    rows: list[list[object]] = []
    for label in ("walk", "run"):
        d = [motion_dynamics(m, g, body).summary() for m in motions if m.label == label]
        src = float(np.mean([x.residual_mean_bw for x in d]))
        allowance[label] = 1.25 * src + 0.02
        rows.append([f"source {label}s", label, "-", f"{src:.3f}", f"{np.mean([x.residual_torque_mean_bwh for x in d]):.3f}",
                     f"{np.mean([x.com_residual_mean_bw for x in d]):.3f}", "-", "-", "-", "-", "-", "-"])  # fmt: skip
    issue22 = ConstraintWeights(root=1.0, slide=3.0, limits=100.0, skim=1.0, balance=0.0)  # the weights of issue 22
    scored = []
    raw: dict[str, np.ndarray] = {}
    angles = [i for i, c in enumerate(model.skeleton.channels) if c.rsplit(".", 1)[-1] in ("rx", "ry", "rz")]
    solved = []
    for change in [None, *TRIED, *SOLVER]:
        score, ok = [], True
        solver = None if change is None else change.get("solver")
        weights = {k: v for k, v in (change or {}).items() if k != "solver"}
        with solver_units(solver):
            for label in ("walk", "run"):
                steps = [Travel()] if change is None else [Travel(), Constraints(weights=dataclasses.replace(issue22, **weights))]
                m = generate(model, label, frames=150, steps=steps).motion
                values = m.values[:, [m.channels.index(model.skeleton.channels[i]) for i in angles]]
                if change is None:
                    raw[label] = values
                moved = float(np.sqrt(np.mean((values - raw[label]) ** 2)))
                r = measure(m, base, ground=ground)
                dy = motion_dynamics(m, g, body).summary()
                checks = r.frames_below == 0 and r.skating <= 0.25 and r.limit_excess <= 1e-6 and r.step_ratio <= 1
                kinds = []
                for other in others.values():
                    o = measure(generate(other, label, frames=150, steps=steps).motion, base, ground=ground)
                    kinds.append((o.skating, o.frames_below))
                worst = max(k[0] for k in kinds)
                feet = all(b == 0 for _, b in kinds) and worst <= 0.25
                ok &= checks and feet
                score.append(dy.residual_mean_bw / allowance[label])
                rows.append(["raw (`--contacts off`)" if change is None else name_of(change, issue22), label,
                             f"{moved:.2f}", f"{dy.residual_mean_bw:.3f}", f"{dy.residual_torque_mean_bwh:.3f}", f"{r.com_residual:.3f}",
                             r.frames_below, f"{r.skating:.3f}", f"{r.limit_excess:.2f}", f"{r.step_ratio:.2f}",
                             "met" if checks else "NOT met",
                             f"{worst:.3f}, {sum(b for _, b in kinds)} below" + ("" if feet or change is None else " (NOT met)")])  # fmt: skip
        if solver is not None:
            solved.append((float(np.mean(score)), name_of(change, issue22), ok))
        elif change is not None and ok:
            scored.append((float(np.mean(score)), name_of(change, issue22)))
        print(rows[-2], rows[-1], flush=True)
    best = min(scored)
    mine = next((x for x in scored if x[1] == name_of(DEFAULTS, issue22)), None)
    body_text = "\n\n".join([
        "## Choosing the constraints' root weight by the dynamics",
        f"`benchmarks/tune_constraints.py`, {today()}, {machine()}; load average {load0:.1f} at the start; whole run "
        f"{time.perf_counter() - t0:.0f} s.",
        "A default `train` on CMU subject 35's walks 35_07-12 and runs 35_24-26 at 30 fps, trials that no physics "
        "or dynamics figure on this page reports (those models train on walks 35_01-06 and runs 35_17, 35_19-23). "
        "Each setting: `generate` of 150 frames of the walk and of the run with the constraints at that setting, "
        "measured from outside: MuJoCo's root residual (mean, body weights) and its torque (body weight x "
        "height), the COM residual, and issue 22's kinematic checks (no frame more than 5 mm below the floor, "
        "skating <= 0.25 m/s, no limit excess, step ratio <= 1); the last column, the same walk and run of "
        "the per-channel DMP kinds (`--model dmp`, discrete with 20 bases and rhythmic with 15, trained on the "
        "same trials), whose feet the same constraints must keep: no frame below, skating <= 0.25 m/s. *change*: "
        "how far the setting moved the model's output, the RMSE of its joint angles from the raw output's (degrees). Allowance (issue 23): 1.25 x the training "
        f"trials' residual + 0.02: walk {allowance['walk']:.3f}, run {allowance['run']:.3f}.",
        table(["setting", "movement", "change (deg)", "root residual", "residual torque", "COM residual", "frames below",
               "skating (m/s)", "limit excess (deg)", "step ratio", "kinematic checks",
               "dmp kinds: worst skating (m/s), frames below"], rows),
        f"Chosen (every kinematic check met, the dmp kinds' feet kept, the lowest root residual over its allowance, walk and run averaged: "
        f"{best[0]:.2f}): {best[1]}. Among the kinematic terms alone, most of the gain was the smoothness of the root's correction (the weight "
        "on its second difference): a root moved to keep the feet planted with little regard to its acceleration "
        "asks forces of it that no floor contact supplies; a softer slide term lets the planted feet give a little "
        "(skating still within 0.25 m/s) for a smoother body. The constraints' defaults (`ConstraintWeights`): "
        f"root={ConstraintWeights().root:g}, slide={ConstraintWeights().slide:g}, and limits="
        f"{ConstraintWeights().limits:g} (the grid above ran at limits=100): the joint limits are meant as hard, "
        "and at 100 the quadratic penalty left a walk-to-run transition of the physics section's model a third of "
        "a degree beyond a limit; that setting on this model is the row with limits=10000 alone. The rows "
        "with `balance` add the constraints' balance term (mocapdmp.models.balance: what the planted feet could "
        "not push, in body weights, on point masses) at that weight; it does for the root residual what no "
        "weight of the kinematic terms did, at a little more change (its column); at the higher weights it moved the dmp "
        "kinds' swinging feet along the floor, which the `skim` term (the swing foot near the floor moves "
        "slowly or rises) holds at the weights its rows show. The defaults: "
        f"balance={ConstraintWeights().balance:g}, skim={ConstraintWeights().skim:g}"
        + (f" ({mine[0]:.2f}: within {TIE:g} of the lowest, where the table's settings differ by no more than the "
           "solver's stopping point moves them (the last rows), the lowest balance weight)" if mine and mine[0] - best[0] <= TIE
           else f" ({mine[0]:.2f}: NOT within {TIE:g} of the lowest)" if mine else " (NOT among the rows meeting every check)")
        + ".",
        "The solver's units (the last rows: the defaults' weights, L-BFGS from the identity in each unit; its "
        "150 iterations stop short of the optimum, so the units change where it stops): root residual over its "
        "allowance, walk and run averaged, "
        + "; ".join(f"{name.split(': ', 1)[1]} {score:.2f}" + ("" if ok else " (a check not met)") for score, name, ok in solved)
        + f"; the defaults' row (root in {constraints.ROOT_SCALE:g} m, residual in {constraints.RESIDUAL_SCALE:g} "
        f"spreads) is the one with {name_of(DEFAULTS, issue22)} above.",
    ])  # fmt: skip
    print(body_text)
    if not args.no_write:
        update_section("tune_constraints", body_text)


if __name__ == "__main__":
    main()
