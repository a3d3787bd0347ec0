"""Whole-process time of the commands that run a trained model (issue 15: what a docs or tutorial session waits for).

Each command is a fresh process, as a user runs it, on one denoising
AE-DMP of walk and run (the README's ``dae.h5``: CMU 35_01-06 walks and
35_17-23 runs at 30 fps, ``--noise limbs --noise-level 0.5 --dmp-share
demo``, ``--steps`` training steps); best of ``--repeats`` runs, the
commands taking turns; wall and CPU time (user + system). ``--before SRC``
times another checkout on the same model file in the same rounds (the
checkpoint format did not change), for a before/after table.

- ``generate``: a walk of the model's own length;
- ``generate --goal rtibia.rx=40``: the goal-pose solver (L-BFGS through the decoder);
- ``evaluate``: free rollouts of the 13 training trials;
- ``interpolate``: the 150-frame walk-to-run blend;
- ``reconstruct``: the right leg of 35_30 (a walk it never saw) from frame 51 on, the default method ``latent``;
- ``reconstruct --method dae``: the same with the denoising encoder alone.

    python benchmarks/model_commands.py [--repeats 5] [--steps 300] [--before /path/to/old/src --before-label COMMIT] [--no-write]

About 2 minutes on 2 cores (twice that with --before).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _report import CMU35, machine, table, today, update_section
from startup import CLI, add_tree_arguments, run_once, source_trees

WALKS = [f"35_{n:02d}" for n in range(1, 7)]
RUNS = [f"35_{n:02d}" for n in range(17, 24) if n != 18]


def commands(model: Path, data: Path, tmp: Path) -> dict[str, list[str]]:
    asf = str(CMU35 / "35.asf")
    unseen = str(CMU35 / "30fps" / "35_30.amc")
    return {
        "generate": ["generate", str(model), "--movement", "walk", "--out", str(tmp / "g.amc"), "--force"],
        "generate --goal": ["generate", str(model), "--movement", "walk", "--goal", "rtibia.rx=40",
                            "--out", str(tmp / "goal.amc"), "--force"],
        "evaluate": ["evaluate", str(model), str(data)],
        "interpolate": ["interpolate", str(model), "--from", "walk", "--to", "run", "--center", "75", "--frames", "150",
                        "--out", str(tmp / "i.amc"), "--force"],
        "reconstruct (latent)": ["reconstruct", str(model), unseen, "--asf", asf, "--fps", "30", "--label", "walk",
                                 "--missing", "right-leg", "--frames", "51:", "--out", str(tmp / "r.amc"), "--force"],
        "reconstruct --method dae": ["reconstruct", str(model), unseen, "--asf", asf, "--fps", "30", "--label", "walk",
                                     "--missing", "right-leg", "--frames", "51:", "--method", "dae",
                                     "--out", str(tmp / "d.amc"), "--force"],
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300, help="training steps of the model the commands run")
    add_tree_arguments(parser)
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()
    t_all = time.perf_counter()
    plain = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    trees = source_trees(args)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        data, model = tmp / "walk-run.h5", tmp / "dae.h5"
        now_env = {**plain, "PYTHONPATH": str(args.src)}
        trials = CMU35 / "30fps"
        for label, names in (("walk", WALKS), ("run", RUNS)):
            subprocess.run([sys.executable, "-c", CLI, "import-amc", *(str(trials / f"{n}.amc") for n in names),
                            "--asf", str(CMU35 / "35.asf"), "--fps", "30", "--label", label, "--out", str(data)],
                           env=now_env, check=True, capture_output=True)  # fmt: skip
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", CLI, "train", str(data), "--noise", "limbs", "--noise-level", "0.5",
                        "--dmp-share", "demo", "--steps", str(args.steps), "--out", str(model)],
                       env=now_env, check=True, capture_output=True)  # fmt: skip
        train_s = time.perf_counter() - t
        jobs = {}
        for k, (src, python) in trees.items():
            env = {**plain, "PYTHONPATH": str(src)}
            out = tmp / k
            out.mkdir()
            for name, argv in commands(model, data, out).items():
                jobs[(name, k)] = ([python, "-c", CLI, *argv], env)
        for argv, env in jobs.values():  # bytecode caches written, files in the page cache
            run_once(argv, env)
        wall: dict[tuple[str, str], float] = {}
        cpu: dict[tuple[str, str], float] = {}
        for _ in range(args.repeats):
            for key, (argv, env) in jobs.items():
                seconds, used, _rss = run_once(argv, env)
                wall[key] = min(wall.get(key, float("inf")), seconds)
                cpu[key] = min(cpu.get(key, float("inf")), used)
    names = list(commands(Path("m"), Path("d"), Path("t")))
    header = ["command", *(f"{k}: wall / CPU (s)" for k in trees)]
    if args.before:
        header.append(f"now vs {args.before_label} (wall)")
    rows = []
    for name in names:
        row = [f"`{name}`", *(f"{wall[(name, k)]:.2f} / {cpu[(name, k)]:.2f}" for k in trees)]
        if args.before:
            ratio = wall[(name, args.before_label)] / wall[(name, "now")]
            row.append(f"{ratio:.1f}x faster" if ratio >= 1 else f"{1 / ratio:.1f}x slower")
        rows.append(row)
    elapsed = time.perf_counter() - t_all
    body = "\n\n".join(
        [
            "## Start-up of the commands that run a trained model",
            f"`benchmarks/model_commands.py`, {today()}, {machine()}; whole run {elapsed:.0f} s; load average when "
            f"the run ended {os.getloadavg()[0]:.1f}.",
            f"Fresh processes with bytecode caches, after one run each that is not counted; best of {args.repeats} "
            f"runs each (the commands take turns). The model: the README's denoising AE-DMP of 6 walks and 6 runs "
            f"(35_01-06, 35_17-23 at 30 fps), {args.steps} training steps ({train_s:.0f} s). The right leg of 35_30, "
            f"a walk it never saw, is missing from frame 51 on.",
            table(header, rows),
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('model_commands', body)}")


if __name__ == "__main__":
    main()
