"""The guide's Bandai example (docs/guide.md, "Your own BVH data"), measured at several training lengths (issue 26).

The example imports the walks and runs of five styles (``walk_{normal,active,
tired,sad,childish}_00?.bvh``, ``run_..._001.bvh``: 10 walks, 5 runs) and
trains ``train bandai.h5 --rhythmic --basis 20 --latent K --steps N``. For
each ``K:N`` of ``--runs``: the training's wall time, the free-rollout RMSE
on the training motions, and what ``generate --movement walk|run --cycles
4`` writes, with the contact correction (the default) and without it
(``--contacts off``), against the training motions of that movement, each
measured from joint positions:

- **trunk lean**: the angle of the hips-to-neck line from the vertical, mean
  over frames (degrees);
- **root speed**: the hips' horizontal path length over the duration (m/s);
- **knee swing**: the range of the knees' flexion, from the hip, knee and
  ankle positions (degrees; a run that looks like standing has little).

Done when (the guide's choice): every generated movement, as ``generate``
writes it by default, has its lean within 5 degrees of its training
motions', its root speed within 15% and its knee swing within 20%. The
section also names the machine and its load (the machine is shared: the
times are noisy). The grounded checks of issue 22 (feet, floor, joint
limits) are made as well, from outside the constraints
(:mod:`mocapdmp.core.measures`, the guide's motions as the baseline): no
frame more than 5 mm below the floor, skating at most 0.30 m/s (Bandai's
goal), no limit excess, step ratio at most 1, COM residual at most 0.05.

    python benchmarks/bandai_guide.py [--runs 5:500 5:3000 10:500 10:1500] [--no-write]

About 30 s per 500 steps of training on 2 busy cores.

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from _report import CMU35, machine, table, today, update_section

from mocapdmp.core.contacts import learn_ground
from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.core.measures import Baseline, measure
from mocapdmp.core.naming import group_joints
from mocapdmp.core.skeleton import body_root
from mocapdmp.models import TrainConfig
from mocapdmp.services import evaluate, generate_to_file, train
from mocapdmp.services.dataset import read_bvh_motion

BANDAI = Path(os.environ.get("MOCAPDMP_BANDAI1", CMU35.parent / "bandai1"))
STYLES = ("normal", "active", "tired", "sad", "childish")


def guide_motions() -> list:  # type: ignore[type-arg]
    """The motions the guide's two import commands read, with their labels."""
    walks = [p for s in STYLES for p in sorted(BANDAI.glob(f"walk_{s}_00?.bvh"))]
    runs = [BANDAI / f"run_{s}_001.bvh" for s in STYLES]
    return [read_bvh_motion(p, label="walk") for p in walks] + [read_bvh_motion(p, label="run") for p in runs]


def shape(motion) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """Trunk lean (deg), root speed (m/s) and knee swing (deg) of a motion, from its joint positions."""
    sk = motion.skeleton
    pose = forward_kinematics(motion)
    index = {n: i for i, n in enumerate(pose.names)}
    up = "XYZ".index(sk.up_axis)
    flat = [a for a in range(3) if a != up]
    hips = pose.positions[:, index[body_root(sk)]]
    neck = pose.positions[:, index[group_joints("head", sk)[0]]]
    trunk = neck - hips
    lean = np.degrees(np.arccos(np.clip(trunk[:, up] / np.linalg.norm(trunk, axis=1), -1, 1)))
    mpu = sk.metres_per_unit
    seconds = (motion.n_frames - 1) / motion.fps
    speed = float(np.linalg.norm(np.diff(hips[:, flat], axis=0), axis=1).sum() * mpu / seconds)
    swings = []
    for leg in ("left-leg", "right-leg"):
        h, k, a = (pose.positions[:, index[n]] for n in group_joints(leg, sk)[:3])
        u, w = k - h, a - k
        cos = np.sum(u * w, axis=1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        bend = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        swings.append(float(np.ptp(bend)))
    return {"lean": float(lean.mean()), "speed": speed, "knee": float(np.mean(swings))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", default=["5:500", "5:3000", "10:500", "10:1500"],
                        help="LATENT:STEPS of each training (default: the guide's old and new examples and more steps)")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    started = time.perf_counter()
    motions = guide_motions()
    source = {label: [shape(m) for m in motions if m.label == label] for label in ("walk", "run")}
    reference = {label: {k: float(np.mean([s[k] for s in v])) for k in ("lean", "speed", "knee")}
                 for label, v in source.items()}  # fmt: skip
    rows = [[f"training {label}s ({len(source[label])})", "-", "-", "-", f"{r['lean']:.1f}", f"{r['speed']:.2f}",
             f"{r['knee']:.0f}", "-"] for label, r in reference.items()]  # fmt: skip
    verdicts = []
    base, ground = Baseline.from_motions(motions), learn_ground(motions)
    rows = [[*r, "-", "-"] for r in rows]
    for run in args.runs:
        latent, steps = (int(x) for x in run.split(":"))
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        model = train(motions, TrainConfig(dmp_type="rhythmic", n_bases=20, latent=latent, steps=steps))
        seconds = time.perf_counter() - t0
        rmse = evaluate(model, motions).mean_rmse_deg
        met, grounded = True, True
        with tempfile.TemporaryDirectory() as tmp:
            for label in ("walk", "run"):
                for contacts in (True, False):
                    g = generate_to_file(model, Path(tmp) / f"{label}.bvh", label=label, cycles=4, contacts=contacts,
                                         force=True).motion  # fmt: skip
                    s, r = shape(g), reference[label]
                    ok = (abs(s["lean"] - r["lean"]) <= 5 and abs(s["speed"] / r["speed"] - 1) <= 0.15
                          and abs(s["knee"] / r["knee"] - 1) <= 0.2)  # fmt: skip
                    p = measure(g, base, ground=ground)
                    missed = [what for what, bad in (
                        (f"{p.frames_below} frames below", p.frames_below > 0),
                        (f"skating {p.skating:.2f}", np.isfinite(p.skating) and p.skating > 0.30),
                        (f"{p.limit_channel} {p.limit_excess:.1f} deg over", np.isfinite(p.limit_excess) and p.limit_excess > 1e-6),
                        (f"step ratio {p.step_ratio:.2f}", p.step_ratio > 1),
                        (f"COM {p.com_residual:.3f}", p.com_residual is not None and p.com_residual > 0.05)) if bad]  # fmt: skip
                    if contacts:
                        met &= ok
                        grounded &= not missed
                    what = f"--latent {latent} --steps {steps}: {label}" + ("" if contacts else ", --contacts off")
                    rows.append([what, f"{seconds:.0f}", f"{load:.1f}", f"{rmse:.2f}", f"{s['lean']:.1f}",
                                 f"{s['speed']:.2f}", f"{s['knee']:.0f}", ("met" if ok else "not met"),
                                 f"{p.lowest_mm:.0f} mm, skating {p.skating:.2f}, limits +{p.limit_excess:.1f}, steps "
                                 f"{p.step_ratio:.2f}, COM {p.com_residual:.3f}",
                                 "met" if not missed else "not met: " + "; ".join(missed)])  # fmt: skip
                    print(rows[-1], flush=True)
        verdicts.append(f"- --latent {latent} --steps {steps} ({seconds:.0f} s at load {load:.1f}): "
                        f"shape {'met' if met else 'not met'}; grounded checks {'met' if grounded else 'not met'}")  # fmt: skip
    body = "\n".join([
        "## The guide's Bandai example: how long it must train",
        "",
        f"`benchmarks/bandai_guide.py`, {today()}, {machine()}; whole run {time.perf_counter() - started:.0f} s. "
        "The machine is shared with other sessions: the load average (1 minute) at the start of each training "
        "says how busy it was, and the times are that busy machine's.",
        "",
        "docs/guide.md's walks and runs of five styles (10 walks, 5 runs; Bandai-Namco-Research-Motiondataset, "
        "Bandai Namco Research Inc., CC BY-NC 4.0) trained as the guide does (`--rhythmic --basis 20`) with K "
        "latent dimensions for N steps; `generate --movement walk|run --cycles 4` (its defaults: travel and the "
        "contact correction on; and with `--contacts off`) against the "
        "training motions of its movement, each from its joint positions: trunk lean (hips-to-neck line from the "
        "vertical, mean), root speed (hips, horizontal), knee swing (range of the knee flexion, mean of both legs). "
        "Goal, for what `generate` writes by default: lean within 5 degrees, speed within 15%, knee swing within 20% "
        "of the training motions'. Issue 22's grounded checks, from outside the constraints (core.measures, the "
        "guide's motions as the baseline): no frame more than 5 mm below the floor, skating <= 0.30 m/s, no "
        "joint-limit excess, step ratio <= 1, COM residual <= 0.05 body weight.",
        "",
        table(["what", "training (s)", "load", "rollout RMSE (deg)", "trunk lean (deg)", "root speed (m/s)",
               "knee swing (deg)", "goal", "lowest foot, skating (m/s), limit excess (deg), step ratio, COM (BW)",
               "grounded checks"], rows),  # fmt: skip
        "",
        *verdicts,
    ])  # fmt: skip
    if not args.no_write:
        update_section("bandai_guide", body)
    print(body)


if __name__ == "__main__":
    main()
