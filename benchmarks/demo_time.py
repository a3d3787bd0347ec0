"""The README's first command, measured: how long `mocapdmp demo` takes and what its data and figures show (issue 26).

- **Time.** ``mocapdmp demo --out DIR --force`` run as a user runs it (a
  fresh process of the console script, from this checkout), ``--repeats``
  times: wall time, CPU time (user + system) and the load average before
  and after each run, so that a busy moment of a shared machine shows.
  Goal: <= 60 s on a quiet 2-core machine.
- **Reconstruction.** The demo's right-leg figure (walk_01, second half)
  with the default ``--contacts on`` against ``--contacts off``, both from
  the model the timed run trained (so only the constraints
  differs); and the same for every synthetic walk, so the one the figure
  shows is not the only one reported. Goal: default within 10% of off.
- **Data.** The embedded walks and runs against CMU subject 35 (walks
  35_01-06, runs 35_17, 19-23 at 30 fps) under one definition that depends
  on no correction (:func:`mocapdmp.services.synthetic.gait_statistics`):
  foot skating (horizontal speed of a foot point while within 30 mm of the
  floor in two frames running), the fraction of such frame pairs, root
  speed and the least knee flexion; beside them the project's own contact
  measure (:func:`mocapdmp.core.contacts.measure`, training floor and rest
  heights).

    python benchmarks/demo_time.py [--repeats 1] [--no-write]

About 40 s per repeat on 2 quiet cores, plus 20 s for the rest.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _report import CMU35, ROOT, machine, table, today, update_section

COMMAND = [sys.executable, "-c", "from mocapdmp.cli import main; main()", "demo"]


def timed_demo(out: Path) -> dict[str, float]:
    """One run of ``mocapdmp demo --out OUT --force``: wall and CPU seconds, load before and after."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    env["PYTHONPATH"] = str(ROOT / "src")
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([*COMMAND, "--out", str(out), "--force"], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"mocapdmp demo failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {"wall": wall, "cpu": cpu, "load_before": load, "load_after": os.getloadavg()[0]}


def reconstructions(out: Path) -> list[list[object]]:
    """The right leg of every synthetic walk, second half, with contacts on and off, on the demo's own model."""
    from mocapdmp.io import read_dataset
    from mocapdmp.services import load_model
    from mocapdmp.services.reconstruct import reconstruct

    model = load_model(out / "model.h5")
    rows = []
    for m in read_dataset(out / "dataset.h5").motions:
        if m.label != "walk":
            continue
        n = m.n_frames
        on, off = (reconstruct(model, m, missing=["right-leg"], frames=(n // 2, n), contacts=c).mean_rmse_deg
                   for c in (True, False))  # fmt: skip
        assert on is not None and off is not None
        rows.append([m.name + (" (the demo's figure)" if m.name == "walk_01" else ""), f"{on:.3f}", f"{off:.3f}",
                     f"{on / off:.2f}"])  # fmt: skip
    return rows


def gait_rows() -> list[list[object]]:
    """Synthetic and CMU walks and runs under one definition (see the module docstring)."""
    from mocapdmp.core.contacts import foot_points, learn_ground, measure, point_positions
    from mocapdmp.io import read_amc, read_asf
    from mocapdmp.services.synthetic import demo_motion, demo_skeleton, gait_statistics

    asf = read_asf(CMU35 / "35.asf")
    demo = demo_skeleton()
    sources = {
        "CMU-35 walks 01-06": [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", asf, fps=30) for n in range(1, 7)],
        "demo walks (4)": [demo_motion(demo, "walk", k) for k in range(1, 5)],
        "CMU-35 runs 17, 19-23": [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", asf, fps=30)
                                  for n in (17, 19, 20, 21, 22, 23)],  # fmt: skip
        "demo runs (4)": [demo_motion(demo, "run", k) for k in range(1, 5)],
    }
    rows = []
    for name, motions in sources.items():
        stats = [gait_statistics(m) for m in motions]
        ground = learn_ground(motions)
        own = [measure(m, ground) for m in motions]
        per_point = []  # each foot point within 30 mm of its own lowest: how long the feet are down, markers aside
        for m in motions:
            h = point_positions(m, foot_points(m.skeleton)[0])[0][..., 1] * m.skeleton.metres_per_unit
            per_point.append(float((h - h.min(axis=0) < 0.03).mean()))
        rows.append([
            name, f"{np.mean([s.skating for s in stats]):.3f}", f"{np.mean([s.near_floor for s in stats]):.2f}",
            f"{np.mean(per_point):.2f}", f"{np.mean([s.root_speed for s in stats]):.2f}",
            f"{min(s.knee_min for s in stats):.1f}",
            f"{np.nanmean([p.skating for p in own]):.3f}", f"{np.mean([p.contact_fraction for p in own]):.2f}",
        ])  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1, help="timed runs of the demo (default 1)")
    parser.add_argument("--no-write", action="store_true", help="print the section instead of writing it")
    args = parser.parse_args()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        runs = [timed_demo(out) for _ in range(args.repeats)]
        rec = reconstructions(out)
    gait = gait_rows()
    rows = [[i + 1, f"{r['wall']:.1f}", f"{r['cpu']:.1f}", f"{r['load_before']:.2f} / {r['load_after']:.2f}"]
            for i, r in enumerate(runs)]  # fmt: skip
    body = "\n".join([
        "## The demo: time, reconstruction and its data",
        "",
        f"`benchmarks/demo_time.py`, {today()}, {machine()}; whole run {time.perf_counter() - started:.0f} s.",
        "",
        "`mocapdmp demo --out DIR --force` (the README's first command after the install), a fresh process each "
        "time. The machine is shared: the load average (1 minute) before and after each run says how busy it was; "
        "the CPU time is the demo's own work. Goal: 60 s on a quiet 2-core machine.",
        "",
        table(["run", "wall (s)", "CPU, user + system (s)", "load before / after"], rows),
        "",
        "The right leg removed from the second half of each synthetic walk and reconstructed by the demo's model "
        "(RMSE over the missing angles, degrees), with the default constraints (`--contacts on`: the fill solved with the floor, joint limits and steps) and with `--contacts off`; "
        "goal: the demo's figure (walk_01) within 10% of off.",
        "",
        table(["walk", "contacts on (default)", "contacts off", "on / off"], rec),
        "",
        "The embedded data against CMU subject 35 at 30 fps, each measured from its own joint positions: skating is "
        "the mean horizontal speed of a foot point (CMU: the ends of lfoot and ltoes) over pairs of frames in which "
        "it is within 30 mm of the floor (the motion's lowest foot point) in both, *near floor* the fraction of such "
        "pairs, knee the least flexion over every frame (negative: bent backwards); then the project's own measure "
        "(a point within 10 mm of its rest height for 0.1 s, floor and rest heights from these motions). CMU's ball "
        "markers sit higher above the floor than its lowest toe point, so fewer of its frames fall inside either "
        "band than its feet are down; *down per point* counts the frames in which each point is within 30 mm of its "
        "own lowest (the demo's feet are down for 0.62 of a walking cycle and 0.36 of a running one).",
        "",
        table(["motions", "skating (m/s)", "near floor", "down per point", "root speed (m/s)", "least knee flexion (deg)",
               "project: skating in contact (m/s)", "project: contact fraction"], gait),  # fmt: skip
    ])  # fmt: skip
    if not args.no_write:
        update_section("demo_time", body)
    print(body)


if __name__ == "__main__":
    main()
