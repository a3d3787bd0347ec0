"""Feet, floor, joint limits and smoothness, measured from outside: source trials, raw model, default output.

Every figure comes from :mod:`mocapdmp.core.measures` against a
:class:`~mocapdmp.core.measures.Baseline` learned from the model's training
motions only, never from what a correction produced (issue 22). Models
(default ``train``, ``TrainConfig()``):

- CMU subject 35, 6 walks (35_01-06) and 6 runs (35_17, 35_19-23) at 30 fps;
- CMU 35_01 at 120 fps alone (the only trial at that rate: a walk);
- Bandai-Namco, all 18 shared files (12 walks, 6 runs, 30 fps).

Outputs, through the services the commands call, written and read back:
``generate --movement walk|run`` at its own length and with ``--frames 150``
(120 fps: 150 and 600 frames), and on CMU 30 fps ``interpolate --from walk
--to run --center 75 --frames 150``; each with ``--contacts off`` (raw) and
with the default (the latent-space constraints of ``models/constraints.py``).
Checks: issue 22's "Done when" thresholds, the centre-of-mass residual
(``core/com.py``) among them.

    python benchmarks/physics.py [--steps 3000] [--threads N] [--no-write]

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from _report import CMU35, ROOT, machine, table, today, update_section

from mocapdmp.core.contacts import learn_ground
from mocapdmp.core.fk import Kinematics
from mocapdmp.core.measures import (
    BELOW_TOLERANCE,
    BVH_LIMIT_MARGIN,
    CONTACT_BAND,
    CONTACT_SPEED,
    FLOOR_BAND,
    STEP_TOLERANCE,
    Baseline,
    Measures,
    TrialSummary,
    measure,
)
from mocapdmp.io import read_amc, read_asf
from mocapdmp.io.bvh import read_bvh
from mocapdmp.models import TrainConfig
from mocapdmp.services import train
from mocapdmp.services.dataset import read_bvh_motion
from mocapdmp.services.models import generate_to_file, interpolate_to_file

BANDAI1 = Path(os.environ.get("MOCAPDMP_BANDAI1", ROOT.parent / "shared" / "data" / "bandai1"))
ATTRIBUTION = "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0."
WALKS = [1, 2, 3, 4, 5, 6]
RUNS = [17, 19, 20, 21, 22, 23]
SKATING_LIMIT = {"cmu": 0.25, "bandai": 0.30}
"""Issue 22: foot skating at most 0.25 m/s on CMU, 0.30 m/s on Bandai."""
SPEED_TOLERANCE = 0.15
OTHER_HEADER = ("walk_normal_002", "run_normal_001")
"""The Bandai files whose header puts the toe's End Site below the toe joint (the other sixteen: on it)."""
COM_LIMIT = 0.05
HEADER = ["output", "frames", "lowest foot (mm)", "frames > 5 mm below", "skating (m/s)", "contact fraction",
          "root speed (m/s)", "speed / training", "limit excess (deg)", "step ratio", "COM residual"]  # fmt: skip


def fmt(x: float | None, digits: int) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def source_row(name: str, s: TrialSummary) -> list[object]:
    def span(k: str, d: int) -> str:
        return f"{fmt(s.mean[k], d)} ({fmt(s.low[k], d)}-{fmt(s.high[k], d)})"

    return [f"source {name} (mean of {s.trials}, range)", "-", span("lowest_mm", 1), f"{s.mean['frames_below']:.0f}",
            span("skating", 3), span("contact_fraction", 2), span("root_speed", 2), "-", fmt(s.mean["limit_excess"], 2),
            f"{fmt(s.mean['step_ratio'], 2)} (max {fmt(s.high['step_ratio'], 2)})", span("com_residual", 3)]  # fmt: skip


def output_row(name: str, r: Measures, speed: float | None) -> list[object]:
    ratio = "-" if speed is None else f"{r.root_speed / speed:.2f}"
    limit = fmt(r.limit_excess, 2) + (f" ({r.limit_channel})" if r.limit_channel else "")
    return [name, r.frames, f"{r.lowest_mm:.1f}", r.frames_below, fmt(r.skating, 3), f"{r.contact_fraction:.2f}",
            f"{r.root_speed:.2f}", ratio, limit, f"{r.step_ratio:.2f} ({r.step_channel})", fmt(r.com_residual, 3)]  # fmt: skip


def failures(r: Measures, speed: float | None, data: str) -> list[str]:
    """What ``r`` misses of issue 22's "Done when" (empty: all met)."""
    out = []
    if r.frames_below:
        out.append(f"{r.frames_below} frames more than 5 mm below the floor")
    if np.isfinite(r.skating) and r.skating > SKATING_LIMIT[data]:
        out.append(f"skating {r.skating:.2f} > {SKATING_LIMIT[data]:.2f} m/s")
    if speed is not None and abs(r.root_speed / speed - 1) > SPEED_TOLERANCE:
        out.append(f"speed {r.root_speed / speed:.2f} x training")
    if np.isfinite(r.limit_excess) and r.limit_excess > 1e-6:
        out.append(f"{r.limit_channel} {r.limit_excess:.1f} deg beyond the limits")
    if r.step_ratio > 1:
        out.append(f"step ratio {r.step_ratio:.2f} ({r.step_channel})")
    if r.com_residual is not None and r.com_residual > COM_LIMIT:
        out.append(f"COM residual {r.com_residual:.3f}")
    return out


class Study:
    """One model, its baseline and its outputs, raw and default, measured."""

    def __init__(self, key: str, title: str, data: str, motions: list, steps: int, read_back: Callable,  # type: ignore[type-arg]
                 dmp: str = "auto") -> None:  # fmt: skip
        self.key, self.title, self.data, self.read_back = key, title, data, read_back
        self.baseline = Baseline.from_motions(motions)
        self.ground = learn_ground(motions)  # the COM residual's floor and rest heights: the training motions' own
        t = time.perf_counter()
        self.model = train(motions, TrainConfig(steps=steps, dmp_type=dmp))
        self.seconds = time.perf_counter() - t
        self.rows: list[list[object]] = [source_row(f"{label}s", s) for label, s in self.baseline.training.items()]
        self.verdicts: list[str] = []
        self.measured: dict[tuple[str, str], Measures] = {}
        self.json: dict[str, dict] = {}  # type: ignore[type-arg]

    def output(self, what: str, label: str | None, make: Callable) -> None:  # type: ignore[type-arg]
        speed = None if label is None else self.baseline.training[label].mean["root_speed"]
        for contacts in (False, True):
            result = make(contacts)
            back = self.read_back(result.path)
            r = measure(back, self.baseline, ground=self.ground)
            kind = "default" if contacts else "raw (`--contacts off`)"
            self.rows.append(output_row(f"{what}, {kind}", r, speed))
            self.measured[(what, "default" if contacts else "raw")] = r
            if contacts:
                missed = failures(r, speed, self.data)
                self.verdicts.append(f"{self.title}, {what}: " + ("met" if not missed else "NOT met: " + "; ".join(missed)))
                if result.physics is not None and result.physics.output is not None:
                    self.json[what] = {"output": result.physics.output.to_json(),
                                       "training": {k: v.to_json() for k, v in result.physics.training.items()}}  # fmt: skip


def cmu_study(steps: int, tmp: Path, fps: int, dmp: str = "auto") -> Study:
    sk = read_asf(CMU35 / "35.asf")
    if fps == 30:
        motions = [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="walk") for n in WALKS]
        motions += [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label="run") for n in RUNS]
    else:
        motions = [read_amc(CMU35 / "35_01.amc", sk, fps=120, label="walk")]
    title = ("CMU 30 fps" if fps == 30 else "CMU 120 fps") + ("" if dmp == "auto" else f", --dmp {dmp}")
    study = Study(f"cmu{fps}{dmp}", title, "cmu", motions, steps, lambda p: read_amc(p, sk, fps=fps), dmp=dmp)
    lengths = (None, 150) if fps == 30 else (150, 600)
    for label in ("walk", "run") if fps == 30 else ("walk",):
        for n in lengths:
            what = f"{label}, {'own length' if n is None else f'{n} frames'}"
            study.output(what, label, lambda c, label=label, n=n, what=what: generate_to_file(
                study.model, tmp / f"{study.key}-{what}-{c}.amc", label=label, frames=n, contacts=c))  # fmt: skip
    if fps == 30:
        study.output("walk -> run, centre 75 of 150", None, lambda c: interpolate_to_file(
            study.model, tmp / f"{study.key}-w2r-{c}.amc", from_label="walk", to_label="run", center=75, frames=150,
            contacts=c))  # fmt: skip
    return study


def bandai_study(steps: int, tmp: Path) -> Study:
    paths = sorted(BANDAI1.glob("*.bvh"))
    if len(paths) != 18:
        raise SystemExit(f"expected the 18 Bandai-Namco files in {BANDAI1}, found {len(paths)}")
    motions = [read_bvh_motion(p, label=p.stem.split("_")[0]) for p in paths if p.stem.startswith("walk")]
    motions += [read_bvh_motion(p, label="run") for p in paths if p.stem.startswith("run")]
    study = Study("bandai", "Bandai", "bandai", motions, steps, read_bvh)
    for label in ("walk", "run"):
        for n in (None, 150):
            what = f"{label}, {'own length' if n is None else f'{n} frames'}"
            study.output(what, label, lambda c, label=label, n=n, what=what: generate_to_file(
                study.model, tmp / f"bandai-{what}-{c}.bvh", label=label, frames=n, contacts=c))  # fmt: skip
    # the floor two other ways: each file on its own skeleton, and only the files of the common header
    own = [Baseline.from_motions([m], skeleton=m.skeleton) for m in motions]
    own_floor = min(o.floor for o in own)
    near = sum(np.isfinite(measure(m, dataclasses.replace(o, floor=own_floor)).skating) for m, o in zip(motions, own))
    drop = []  # how much lower the toe's End Site reaches than the toe joint, in the other header's files
    for m in motions:
        if m.name in OTHER_HEADER:
            for side in "LR":
                x = Kinematics(m.skeleton, m.channels, [f"Toes_{side}", f"Toes_{side}/end"]).positions(m.values)[..., 1]
                drop.append((x[:, 0].min() - x[:, 1].min()) * m.skeleton.metres_per_unit * 1000)
    grounding = getattr(study.model, "grounding", None)
    study.floors = {  # type: ignore[attr-defined]
        "own": own_floor, "near": near, "drop": (min(drop), max(drop)),
        "model": None if grounding is None or grounding.ground is None else grounding.ground.floor,
        "common": Baseline.from_motions([m for m in motions if m.name not in OTHER_HEADER],
                                        skeleton=study.model.skeleton).floor,
    }  # fmt: skip
    return study


def issue_table(cmu: Study, bandai: Study) -> str:
    """Issue 22's table of today's figures, beside what this run measures with the definitions above."""
    c, b = cmu.measured, bandai.measured
    run, w2r, bw = c[("run, 150 frames", "default")], c[("walk -> run, centre 75 of 150", "default")], b[("walk, 150 frames", "default")]
    bw_raw = b[("walk, 150 frames", "raw")]
    walks = bandai.baseline.training["walk"]
    j = bandai.json.get("walk, 150 frames", {})
    jo, jt = j.get("output", {}), j.get("training", {}).get("walk", {})
    rows = [
        ["CMU run, 150 frames: worst limit excess over the training trials'", "rfemur.rx +4.8 deg",
         f"{run.limit_channel or '-'} {run.limit_excess:+.1f} deg (raw {c[('run, 150 frames', 'raw')].limit_excess:+.1f})"],
        ["CMU run, 150 frames: largest per-frame change / (training's largest + 1 deg)", "1.55 (lfemur.rx)",
         f"{run.step_ratio:.2f} ({run.step_channel})"],
        ["CMU walk -> run: the same", "2.45 (rradius.rx)", f"{w2r.step_ratio:.2f} ({w2r.step_channel})"],
        ["Bandai walk, 150 frames: lowest foot point against the floor", "-33 mm, 28 frames > 5 mm below",
         f"{bw.lowest_mm:.1f} mm, {bw.frames_below} frames (raw {bw_raw.lowest_mm:.1f} mm, {bw_raw.frames_below})"],
        ["the same against the common header's floor "
         f"({bandai.floors['common']:.2f} cm)", "",  # type: ignore[attr-defined]
         f"{bw.lowest_mm - (bandai.floors['common'] - bandai.baseline.floor) * bandai.baseline.metres_per_unit * 1000:.1f} mm"],  # type: ignore[attr-defined]
        ["Bandai walk skating (source walks)", "1.38 m/s, raw 2.63 (source 0.11-0.21)",
         f"{fmt(bw.skating, 2)} m/s, raw {fmt(bw_raw.skating, 2)} (source {walks.low['skating']:.2f}-{walks.high['skating']:.2f})"],
        ["Bandai walk root speed (training walks)", "1.55 m/s (1.15)", f"{bw.root_speed:.2f} m/s ({walks.mean['root_speed']:.2f})"],
        ["`generate --json` today (the correction's own floor and contacts), Bandai walk",
         "0 mm below, skating 0.067 m/s, contacts 11% against 48% in training",
         f"{max(0.0, -jo.get('lowest_foot_mm', float('nan'))):.0f} mm below, skating {jo.get('foot_skating_m_s')} m/s, "
         f"contacts {100 * jo.get('contact_fraction', float('nan')):.0f}% against {100 * jt.get('contact_fraction', float('nan')):.0f}%"],
        ["centre-of-mass residual (BW)", "CMU run 0.065, Bandai walk 0.36",
         f"CMU run {fmt(run.com_residual, 3)} (raw {fmt(c[('run, 150 frames', 'raw')].com_residual, 3)}), Bandai walk "
         f"{fmt(bw.com_residual, 3)} (raw {fmt(bw_raw.com_residual, 3)})"],
    ]  # fmt: skip
    return table(["figure", "issue 22 (today, its review)", "this run"], rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=TrainConfig().steps)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's own choice)")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cmu30 = cmu_study(args.steps, Path(tmp), 30)
        print(f"# CMU 30 fps: trained in {cmu30.seconds:.0f} s", flush=True)
        cmu120 = cmu_study(args.steps, Path(tmp), 120)
        print(f"# CMU 120 fps: trained in {cmu120.seconds:.0f} s", flush=True)
        cmu120r = cmu_study(args.steps, Path(tmp), 120, dmp="rhythmic")
        bandai = bandai_study(args.steps, Path(tmp))
        print(f"# Bandai: trained in {bandai.seconds:.0f} s", flush=True)
    total = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    b = bandai.baseline
    floors = bandai.floors  # type: ignore[attr-defined]
    parts = [
        "## Feet and floor, joint limits and smoothness, measured from outside",
        f"`benchmarks/physics.py`, {today()}, {machine()}, torch threads {torch.get_num_threads()}; "
        f"{args.steps} training steps; whole run {total:.0f} s (training: CMU 30 fps {cmu30.seconds:.0f} s, "
        f"120 fps {cmu120.seconds:.0f} s, Bandai {bandai.seconds:.0f} s); load average {load0:.1f} at the start, "
        f"{load1:.1f} at the end (a shared machine: the times are noisy, the figures are not).",
        "Every figure is `mocapdmp.core.measures` against a baseline learned from the model's training motions "
        "only, never from what a correction produced (issue 22, \"measure it from outside the correction\"). "
        "Foot points: ankle, ball and toe (CMU: the ends of ltibia, lfoot, ltoes and their right twins; Bandai: "
        "Foot, Toes and the toe's End Site). The floor: the lowest foot point of all training frames, every "
        "training motion evaluated on the skeleton the outputs are written on (the model's). *Lowest foot*: the "
        f"output's lowest foot point above it; a frame is below when its lowest point is more than "
        f"{BELOW_TOLERANCE * 1000:.0f} mm under it. *Skating*: the mean horizontal speed of a foot point over "
        f"every pair of consecutive frames in which it is within {FLOOR_BAND * 1000:.0f} mm of the floor in both. "
        f"*Contact fraction*: the mean over the two feet of the fraction of frames in which one of its points is "
        f"less than {CONTACT_BAND * 1000:.0f} mm above its rest height (its 5th-percentile height in training) "
        f"and moves slower than {CONTACT_SPEED:g} m/s (the slower of its steps to the previous and next frame): "
        "contacts by height and speed on the motion itself. *Root speed*: the body root's horizontal path length "
        "over the duration; *speed / training*: over the mean of the movement's training trials. *Limit excess*: "
        "the worst channel's distance beyond its limits minus the training trials' own largest distance beyond "
        f"them (CMU: the ASF limits; Bandai: the training range plus {BVH_LIMIT_MARGIN:g} degrees each side; the "
        "root chain is not judged). *Step ratio*: the worst channel's largest change between two frames over the "
        f"training trials' largest plus {STEP_TOLERANCE:g} degree (compared per training frame). *COM residual*: "
        "issue 22's centre-of-mass force residual (`core/com.py`: de Leva's masses, the floor's friction cone "
        "where a foot point is within 40 mm of its rest height), mean over the frames, in body weights. *Raw* is "
        "`--contacts off`, *default* what the commands write by default (the constraints solved in latent space, "
        "`models/constraints.py`). Each output is written by the command's service and read back.",
        f"**CMU subject 35, 30 fps**: a default `train` on walks 35_01-06 and runs 35_17, 35_19-23.",
        table(HEADER, cmu30.rows),
        "**CMU 35_01 at 120 fps** (the only trial at that rate, a walk), a default `train` on it alone:",
        table(HEADER, cmu120.rows),
        "With one demonstration per movement, `--dmp auto` keeps a discrete DMP (the thesis's reproduction of "
        "35_01), and a discrete DMP's `--frames N` is its duration (temporal scaling: 150 frames of a 358-frame "
        "walk is the whole walk 2.4 times as fast, 600 frames 0.6 times as fast): its speed follows `--frames` by "
        "design. The same trial with `--dmp rhythmic` walks on at its own cadence for any length:",
        table(HEADER, cmu120r.rows[len(cmu120r.baseline.training):]),
        "**Bandai-Namco**: a default `train` on all 18 shared files (12 walks, 6 runs, 30 fps). Floor "
        f"{b.floor:.2f} cm on the model's skeleton. Two of the files ({', '.join(OTHER_HEADER)}) have "
        "another header, whose toe End Sites lie ahead of the toe joint (the other sixteen's: on it) and reach "
        f"{floors['drop'][0]:.0f} to {floors['drop'][1]:.0f} mm lower than it. Each file measured on its own "
        f"skeleton, the floor would be {floors['own']:.2f} cm"
        + ("" if floors["model"] is None else f" (the floor the model keeps today: {floors['model']:.2f} cm)")
        + f", and only {floors['near']} of the 18 trials would come within 30 mm of it (the others: no skating "
        "to measure); on the skeleton the outputs are written on, source and output share one geometry. The "
        f"sixteen files of the common header alone put the floor at {floors['common']:.2f} cm.",
        table(HEADER, bandai.rows),
        "Issue 22's table of today's figures beside this run's, with the definitions above (one training run "
        "each; the issue's review trained its own models, so the same definition gives other numbers on other "
        "models):",
        issue_table(cmu30, bandai),
        "Done when (issue 22, default settings): no output frame more than 5 mm below the floor; skating <= "
        f"{SKATING_LIMIT['cmu']} m/s on CMU and <= {SKATING_LIMIT['bandai']} m/s on Bandai; walk and run speed "
        "within 15% of their training trials'; no channel beyond the limits by more than the training trials go; "
        "no per-frame change above the training trials' largest + 1 degree; COM residual <= 0.05 body weight. "
        "The reconstruction criteria are measured by the reconstruction benchmarks.\n\n"
        + "\n".join(f"- {v}" for v in cmu30.verdicts + cmu120.verdicts + cmu120r.verdicts + bandai.verdicts),
        ATTRIBUTION,
    ]
    body = "\n\n".join(parts)
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('physics', body)}")


if __name__ == "__main__":
    main()
