"""Training speed: default ``train`` on 35_01 against the plain prototype, quiet and beside two busy processes.

Every timed run is a fresh Python process (so one-off costs such as
imports inside torch count each time, as they do for a user), best of
``--repeats``. Training time is measured inside the process, from the
prepared motions to the trained model (the prototype: from the joint values
to its evaluated rollout); the whole-command rows time ``mocapdmp train``
and ``mocapdmp evaluate`` as processes. RMSE: the free rollout from the
first state, mean over the 50 joint channels of the per-channel RMSE in
degrees (``mocapdmp evaluate``).

Rows:

1. the prototype (``benchmarks/prototype_aedmp.py``: Adam at 1e-3, 3000 steps), with torch's default
   threads and with one (the goal compares with the faster of the two);
2. the trainer before this work (commit ``7b1b3ca``, extracted with ``git archive``): torch.optim.Adam,
   3000 steps, torch's default threads;
3. from there one change at a time: Adam on one flat vector (no torch.optim), the thread policy,
   L-BFGS for all 3000 steps, the plateau stop (the default);
4. the default and the trainer before beside two busy processes (``python -c "while True: pass"``).

    python benchmarks/train_speed.py [--repeats 3] [--device cpu|cuda] [--threads-sweep] [--no-write]

About 6 minutes on 2 quiet cores at ``--repeats 3`` (the section records its own time);
``--device cuda`` (or ``benchmarks/gpu.py``) trains on the GPU and names it, or says that
there is none.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from _report import CMU35, ROOT, machine, table, today, update_section

BEFORE = "7b1b3ca"  # the last commit before the thread policy, the flat optimisers and L-BFGS
HERE = Path(__file__).resolve().parent
AMC, ASF = CMU35 / "35_01.amc", CMU35 / "35.asf"


# -- one measurement, in a child process ------------------------------------------------
def child(spec: dict) -> dict:
    """Run one measurement described by ``spec`` in this (fresh) process; returns its figures."""
    import torch

    default_threads = torch.get_num_threads()
    if spec["kind"] == "prototype":
        sys.path.insert(0, str(HERE))
        from prototype_aedmp import run

        r = run(spec.get("steps", 3000), spec.get("threads"), spec.get("seed", 0), device=spec.get("device", "cpu"))
        return {**r, "default_threads": default_threads}
    import mocapdmp
    from mocapdmp.io import read_amc, read_asf
    from mocapdmp.models import TrainConfig
    from mocapdmp.services import evaluate, train

    walk = read_amc(AMC, read_asf(ASF), fps=120, label="walk")
    config = dict(spec.get("config", {}))
    if config.get("threads") == "torch-default":
        config["threads"] = default_threads
    seen: set[int] = set()
    t0 = time.perf_counter()
    model = train([walk], TrainConfig(**config), progress=lambda e: seen.add(torch.get_num_threads()))
    seconds = time.perf_counter() - t0
    rmse = evaluate(model, [walk]).mean_rmse_deg
    return {
        "seconds": seconds, "rmse_deg": rmse, "steps": int(getattr(model, "steps_done", 0)),
        "threads": sorted(seen), "default_threads": default_threads, "code": str(Path(mocapdmp.__file__).parent),
    }  # fmt: skip


TIMEOUT = 900.0  # seconds one measurement may take (--timeout)


def measure(spec: dict, repeats: int, env: dict | None = None) -> dict:
    """Best of ``repeats`` fresh processes (the fastest run; RMSE and steps from it).

    A run that takes longer than TIMEOUT is stopped and reported as such.
    """
    runs = []
    for _ in range(repeats):
        try:
            out = subprocess.run(
                [sys.executable, __file__, "--child", json.dumps(spec)],
                capture_output=True, text=True, env={**os.environ, **(env or {})}, check=False, timeout=TIMEOUT,
            )  # fmt: skip
        except subprocess.TimeoutExpired:
            return {"seconds": float("inf"), "rmse_deg": float("nan"), "timed_out": TIMEOUT, "all_seconds": []}
        if out.returncode != 0:
            raise RuntimeError(f"measurement {spec} failed:\n{out.stderr[-3000:]}")
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    best = min(runs, key=lambda r: r["seconds"])
    return {**best, "all_seconds": [r["seconds"] for r in runs]}


def measure_cli(repeats: int, extra: tuple[str, ...] = ()) -> dict:
    """Best of ``repeats``: ``mocapdmp train`` (whole process) on 35_01 with default settings, then its RMSE."""
    exe = shutil.which("mocapdmp") or "mocapdmp"
    times, rmse = [], None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "walk.h5"
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run([exe, "train", str(AMC), "--asf", str(ASF), "--fps", "120", "--label", "walk", "--out", str(out),
                            "--force", *extra], check=True, capture_output=True)  # fmt: skip
            times.append(time.perf_counter() - t)
        r = subprocess.run([exe, "evaluate", str(out), str(AMC), "--asf", str(ASF), "--fps", "120", "--json"],
                           check=True, capture_output=True, text=True)  # fmt: skip
        rmse = json.loads(r.stdout)["mean_rmse_deg"]
    return {"seconds": min(times), "all_seconds": times, "rmse_deg": rmse}


@contextmanager
def busy_processes(n: int = 2):
    """``n`` processes that spin on a core each, for as long as the block runs."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        time.sleep(2.0)  # let them reach the run queue
        yield procs
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait()


@contextmanager
def before_code():
    """The package as of commit BEFORE, extracted to a temporary folder (None if git cannot give it)."""
    tmp = tempfile.mkdtemp(prefix="mocapdmp-before-")
    try:
        arc = subprocess.run(["git", "-C", str(ROOT), "archive", BEFORE, "src"], capture_output=True, check=False)
        if arc.returncode != 0:
            yield None
            return
        subprocess.run(["tar", "-x", "-C", tmp], input=arc.stdout, check=True)
        yield {"PYTHONPATH": str(Path(tmp) / "src")}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def load_line() -> str:
    try:
        one, five, _ = os.getloadavg()
        return f"load average {one:.2f} (1 min), {five:.2f} (5 min) when the run began"
    except OSError:
        return "load average unknown"


def secs(r: dict) -> str:
    return f"> {r['timed_out']:.0f} (stopped)" if r.get("timed_out") else f"{r['seconds']:.2f}"


def fmt(r: dict) -> list[str]:
    if r.get("timed_out"):
        return [secs(r), "", "", ""]
    threads = r.get("threads") or [r.get("default_threads")]
    return [secs(r), f"{r['rmse_deg']:.3f}", str(r.get("steps", "")), ",".join(map(str, threads))]


# -- the report -------------------------------------------------------------------------------
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="fresh processes per timing (best of them)")
    parser.add_argument("--device", default="cpu", help="cpu or cuda: where the networks train")
    parser.add_argument("--threads-sweep", action="store_true", help="also time 1 and 2 threads on larger problems")
    parser.add_argument("--timeout", type=float, default=TIMEOUT, help="seconds one measurement may take")
    parser.add_argument("--no-write", action="store_true")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    globals()["TIMEOUT"] = args.timeout
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    if args.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            print("no CUDA device is available to torch on this machine: nothing to measure on a GPU "
                  "(the CPU figures come from `python benchmarks/train_speed.py`)")  # fmt: skip
            return
    report(args)


def report(args: argparse.Namespace) -> None:
    t_start = time.perf_counter()
    n, dev = args.repeats, args.device
    cfg = {"device": dev}
    v: dict = {"started": load_line()}

    def run(key: str, spec: dict, repeats: int = n, env: dict | None = None) -> dict:
        v[key] = measure(spec, repeats, env)
        print(f"{key}: {v[key]}", flush=True)
        return v[key]

    run("proto", {"kind": "prototype", "device": dev})
    run("proto_1", {"kind": "prototype", "device": dev, "threads": 1})
    run("default", {"kind": "project", "config": cfg})
    with before_code() as env:
        if env is not None and dev == "cpu":
            run("before", {"kind": "project", "config": {}}, env=env)
            run("quiet_300", {"kind": "project", "config": {"steps": 300}}, env=env)
    v["abl"] = []
    for i, (name, kw) in enumerate(ABLATION):
        r = v["default"] if not kw else run(f"ablation {i}", {"kind": "project", "config": {**cfg, **kw}})
        v["abl"].append((name, r))
    v["seeds"] = [run(f"seed {s}", {"kind": "project", "config": {**cfg, "seed": s}}, 1) for s in (1, 2)]
    if dev == "cpu":
        v["cli"] = measure_cli(n)
        print(f"cli: {v['cli']}", flush=True)
    with busy_processes(2):
        run("busy_default", {"kind": "project", "config": cfg})
        if dev == "cpu":
            v["busy_cli"] = measure_cli(n)
            print(f"busy cli: {v['busy_cli']}", flush=True)
            with before_code() as env:
                if env is not None:
                    run("busy_before", {"kind": "project", "config": {"steps": 300}}, 1, env)
                    run("busy_before_1", {"kind": "project", "config": {"steps": 300}}, 1, {**env, "OMP_NUM_THREADS": "1"})
    if args.threads_sweep and dev == "cpu":
        v["sweep"] = threads_sweep(n)
    write(args, v, time.perf_counter() - t_start)


ABLATION = [
    ("Adam on one flat vector (no torch.optim), 3000 steps, torch's default threads",
     {"optimizer": "adam", "plateau": 0.0, "threads": "torch-default"}),
    ("+ thread policy (one thread at this size)", {"optimizer": "adam", "plateau": 0.0}),
    ("L-BFGS instead of Adam, all 3000 steps", {"optimizer": "lbfgs", "plateau": 0.0}),
    ("+ stop on a plateau (the default)", {}),
]


def threads_sweep(n: int) -> str:
    """Seconds per training step at 1 and 2 threads for growing problems (to place WORK_PER_THREAD)."""
    rows = []
    for frames in (358, 1432, 5728):
        r = {}
        for threads in (1, 2):
            spec = {"kind": "sweep", "frames": frames, "threads": threads}
            r[threads] = measure_sweep(spec, n)
        from mocapdmp.models.threads import step_work

        work = step_work(frames, (50, 60, 42, 25, 5))
        rows.append([frames, f"{work:.1e}", f"{r[1] * 1e3:.2f}", f"{r[2] * 1e3:.2f}", f"{r[1] / r[2]:.2f}"])
    return table(["frames", "multiply-adds per step", "ms/step, 1 thread", "ms/step, 2 threads", "speed-up"], rows)


def measure_sweep(spec: dict, n: int) -> float:
    code = (
        "import sys, time, json, numpy as np, torch\n"
        "from mocapdmp.io import read_amc, read_asf\n"
        "from mocapdmp.core import Motion\n"
        "from mocapdmp.models import TrainConfig, prepare\n"
        "from mocapdmp.models.neural import AEDMPModel, Trainer\n"
        "from mocapdmp.core import no_progress\n"
        f"spec = {spec!r}\n"
        f"walk = read_amc({str(AMC)!r}, read_asf({str(ASF)!r}), fps=120, label='walk')\n"
        "reps = -(-spec['frames'] // walk.n_frames)\n"
        "demos = [walk] * reps\n"
        "cfg = TrainConfig(steps=0, threads=spec['threads'])\n"
        "torch.set_num_threads(spec['threads'])\n"
        "tr = Trainer(AEDMPModel, prepare(demos, cfg), cfg, no_progress, None)\n"
        "for _ in range(20): tr.evaluate()\n"
        "t = time.perf_counter()\n"
        "for _ in range(100): tr.evaluate()\n"
        "print(json.dumps((time.perf_counter() - t) / 100))\n"
    )
    best = float("inf")
    for _ in range(n):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        best = min(best, json.loads(out.stdout.strip().splitlines()[-1]))
    return best


def write(args: argparse.Namespace, v: dict, seconds: float) -> None:
    proto, default, before, abl, seeds = v["proto"], v["default"], v.get("before"), v["abl"], v["seeds"]
    cli, busy_default, busy_cli = v.get("cli"), v["busy_default"], v.get("busy_cli")
    dev = args.device
    head = ["", "train (s)", "rollout RMSE (deg)", "steps", "threads"]
    proto_1 = v["proto_1"]
    rows = [["prototype (Adam 1e-3, 3000 steps, torch's default threads)", *fmt(proto)],
            ["prototype, one thread", *fmt(proto_1)]]  # fmt: skip
    if before:
        rows.append([f"trainer before (commit {BEFORE}, Adam 3000 steps)", *fmt(before)])
    rows += [[name, *fmt(r)] for name, r in abl]
    best_proto = min(proto["seconds"], proto_1["seconds"])  # the prototype at its faster thread count
    ratio = default["seconds"] / best_proto
    busy_ratio = busy_default["seconds"] / default["seconds"]
    worst = max([default["rmse_deg"]] + [s["rmse_deg"] for s in seeds])
    goal1 = "met" if worst <= 0.35 and ratio <= 0.5 else "NOT met"
    goal2 = "met" if busy_ratio <= 2.5 else "NOT met"
    parts = [
        f"## Training speed{' on ' + dev.upper() if dev != 'cpu' else ''}",
        f"`benchmarks/train_speed.py{'' if dev == 'cpu' else ' --device ' + dev}`, {today()}, {machine()}"
        + (f", {gpu_name()}" if dev == "cuda" else "")
        + f"; {v['started']}; best of {args.repeats} fresh processes per row; whole run {seconds:.0f} s.",
        f"Default `train` on 35_01 (358 frames at 120 fps, 60,42,25,5, 40 bases) on {dev}: "
        f"{default['seconds']:.2f} s to {default['rmse_deg']:.3f} degrees (seeds 1 and 2: "
        + ", ".join(f"{s['rmse_deg']:.3f} in {s['seconds']:.2f} s" for s in seeds)
        + f"), {ratio:.2f}x the prototype's time at its faster thread count ({best_proto:.2f} s; "
        f"{secs(proto)} s with torch's default threads) to {proto_1['rmse_deg']:.3f}. "
        f"Goal (at most 0.35 degrees in at most 0.5x the prototype's time): {goal1}.",
        "### Which change bought what",
        "From the trainer before, each row adds one change to the row above it; "
        "`steps` is the loss-and-gradient evaluations the run made, `threads` the torch threads it trained with.",
        table(head, rows),
    ]
    if cli:
        parts.append(
            f"The whole command, `mocapdmp train 35_01.amc --asf 35.asf --fps 120 --label walk --out walk.h5` "
            f"(start-up, reading, training, writing): {cli['seconds']:.2f} s, `mocapdmp evaluate ... --json`: "
            f"{cli['rmse_deg']:.3f} degrees."
        )
    busy = [
        "### Beside two busy processes",
        "Two `python -c \"while True: pass\"` processes run for the whole block (started 2 s before it).",
    ]
    brow = [["default `train` (training only)", secs(default), secs(busy_default),
             f"{busy_ratio:.2f}x", ",".join(map(str, busy_default.get("threads", [])))]]  # fmt: skip
    if cli and busy_cli:
        brow.append(["`mocapdmp train` (whole command)", f"{cli['seconds']:.2f}", f"{busy_cli['seconds']:.2f}",
                     f"{busy_cli['seconds'] / cli['seconds']:.2f}x", ""])  # fmt: skip
    if v.get("busy_before") and v.get("quiet_300"):
        q, b, b1 = v["quiet_300"], v["busy_before"], v["busy_before_1"]
        brow.append([f"trainer before ({BEFORE}), 300 steps, default threads", secs(q), secs(b),
                     f"{b['seconds'] / q['seconds']:.1f}x", str(b.get("default_threads"))])  # fmt: skip
        brow.append([f"trainer before ({BEFORE}), 300 steps, OMP_NUM_THREADS=1", "", secs(b1),
                     f"{b1['seconds'] / q['seconds']:.1f}x", "1"])  # fmt: skip
    busy.append(table(["", "quiet (s)", "two busy processes (s)", "ratio", "threads"], brow))
    busy.append(f"Goal (at most 2.5x the quiet time): {goal2}.")
    parts += busy
    if v.get("sweep"):
        parts += ["### Threads against problem size",
                  "One `aedmp` loss-and-gradient evaluation on 35_01 repeated to the given frames, quiet:", v["sweep"]]
    body = "\n\n".join(parts)
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('train_speed' if dev == 'cpu' else 'train_speed_' + dev, body)}")


def gpu_name() -> str:
    import torch

    return f"GPU {torch.cuda.get_device_name(0)}, CUDA {torch.version.cuda}"


if __name__ == "__main__":
    main()
