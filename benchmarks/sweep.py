"""Sweep engines (issue 25): the same cells on any engine and number of workers, their speed, and a rerun.

One sweep, run several ways on the shared CMU subject-35 data: six trials
at 30 fps (walks 35_02-04, runs 35_17, 35_19, 35_20, whole), two settings
(``--grid dmp.basis=10,20``), three folds, seed 0, ``rollout`` and
``observe:10``, trainings of ``--steps`` steps (default 500). Runs, each
into a sweep file of its own and timed whole (worker start-up included):

1. the local engine, 1 worker (its share of the cores: every core);
2. the local engine, 2 workers (one core each);
3. a rerun of 2 into its own file: every cell reused;
   (runs 1 and 2 are timed ``--repeats`` times, in turn, the fastest of each kept; their figures must repeat bit
   for bit);
4. the local engine, 1 worker held to 1 thread (the threads of run 2's
   workers: it tells whether a difference between 1 and 2 comes from the
   thread count);
5. the Ray engine on a local cluster of 2 CPUs it starts (``--no-ray``
   leaves it out).

The figures of every cell are compared with run 1's: the largest relative
difference, and how many are bit for bit the same. Targets (issue 25):
every difference <= 0.5%; run 2 <= 0.75 x run 1's time; run 3 <= 0.2 x
run 2's.

    python benchmarks/sweep.py [--steps N] [--no-ray] [--no-write]

Timings on a shared machine are noisy: the load average is recorded at the
start and end of every run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import CMU35, machine, table, today, update_section  # noqa: E402
from mocapdmp.core.dataset import Dataset  # noqa: E402
from mocapdmp.io import read_amc, read_asf, write_dataset  # noqa: E402
from mocapdmp.services.sweep import default_threads, sweep  # noqa: E402

TRIALS = ((2, "walk"), (3, "walk"), (4, "walk"), (17, "run"), (19, "run"), (20, "run"))
GRID = ["dmp.basis=10,20"]
METRICS = ["rollout", "observe:10"]
FOLDS = 3


def dataset(folder: Path) -> Path:
    skeleton = read_asf(CMU35 / "35.asf")
    motions = [read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", skeleton, fps=30, label=label) for n, label in TRIALS]
    return write_dataset(folder / "six.h5", Dataset(skeleton=skeleton, motions=tuple(motions)))


def burn(n: int) -> float:
    """Pure-Python work of ``n`` steps (the control: no library, no threads)."""
    x = 0
    for i in range(n):
        x += i * i
    return float(x)


def control(n: int = 10_000_000) -> float:
    """The machine's own parallel ratio: two processes of CPU-bound work at once against the same two in turn.

    1.0 means no free core for a second process (a busy machine), 0.5 two free cores: the best a sweep can do.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    t = time.perf_counter()
    for _ in range(2):
        p = ctx.Process(target=burn, args=(n,))
        p.start()
        p.join()
    serial = time.perf_counter() - t
    t = time.perf_counter()
    procs = [ctx.Process(target=burn, args=(n,)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    return (time.perf_counter() - t) / serial


def timed(name: str, data: Path, out: Path, steps: int, **engine: object) -> dict[str, object]:
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    result = sweep(data, out, folds=FOLDS, grid=GRID, metrics=METRICS, overrides=[f"training.steps={steps}"], **engine)  # type: ignore[arg-type]
    seconds = time.perf_counter() - t
    rows = result.cells.rows
    failed = [r.error for r in rows if not r.ok]
    if failed:
        raise SystemExit(f"{name}: {len(failed)} cells failed: {failed[0]}")
    print(f"{name}: {seconds:.1f} s ({result.cells.engine}; {result.cells.reused} reused)", flush=True)
    return {"name": name, "seconds": seconds, "engine": result.cells.engine, "reused": result.cells.reused,
            "values": np.array([[r.metrics[m] for m in METRICS] for r in rows]), "load": (load0, os.getloadavg()[0]),
            "cell_seconds": [r.seconds for r in rows]}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--steps", type=int, default=500, help="training steps per cell (default 500)")
    parser.add_argument("--repeats", type=int, default=2,
                        help="time the 1- and 2-worker runs this many times each, in turn, and keep the fastest of each "
                        "(default 2: a shared machine's load comes and goes)")  # fmt: skip
    parser.add_argument("--no-ray", action="store_true", help="leave the Ray engine out")
    parser.add_argument("--no-write", action="store_true", help="print the section, do not write docs/benchmarks.md")
    args = parser.parse_args()
    t0 = time.perf_counter()
    ratios = [control()]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        data = dataset(folder)
        runs = [
            timed("local, 1 worker", data, folder / "one.h5", args.steps, workers=1),
            timed("local, 2 workers", data, folder / "two.h5", args.steps, workers=2),
            timed("rerun of the 2-worker sweep", data, folder / "two.h5", args.steps, workers=2),
            timed("local, 1 worker, 1 thread", data, folder / "one-thread.h5", args.steps, workers=1, threads=1),
        ]
        ratios.append(control())
        extra = []
        for rep in range(1, args.repeats):  # more timings of runs 1 and 2, in turn
            extra.append(timed(f"local, 1 worker (again, {rep + 1})", data, folder / f"one-{rep}.h5", args.steps, workers=1))
            extra.append(timed(f"local, 2 workers (again, {rep + 1})", data, folder / f"two-{rep}.h5", args.steps, workers=2))
        if not args.no_ray:
            runs.append(timed("Ray, a local cluster of 2 CPUs", data, folder / "ray.h5", args.steps, engine="ray", workers=2))
    base = runs[0]["values"]
    assert isinstance(base, np.ndarray)
    rows = []
    worst = 0.0
    for r in runs:
        v = r["values"]
        assert isinstance(v, np.ndarray)
        rel = np.abs(v - base) / np.abs(base)
        worst = max(worst, float(rel.max()))
        same = int((v == base).sum())
        load = r["load"]
        rows.append([f"{len(rows) + 1}. {r['name']}", r["engine"], f"{r['seconds']:.1f}", f"{r['seconds'] / runs[0]['seconds']:.2f}",  # type: ignore[operator]
                     f"{rel.max():.1e}", f"{same}/{v.size}", f"{load[0]:.1f} / {load[1]:.1f}"])  # type: ignore[index]  # fmt: skip
    two, rerun, one_thread = runs[1], runs[2], runs[3]
    ones = [float(runs[0]["seconds"])] + [float(r["seconds"]) for r in extra[0::2]]  # type: ignore[arg-type]
    twos = [float(two["seconds"])] + [float(r["seconds"]) for r in extra[1::2]]  # type: ignore[arg-type]
    for r in extra:
        assert np.array_equal(r["values"], (base if "1 worker" in str(r["name"]) else two["values"]))  # type: ignore[arg-type]
    speed = min(twos) / min(ones)
    reuse = float(rerun["seconds"]) / float(two["seconds"])  # type: ignore[arg-type]
    cores = default_threads(1)
    groups: dict[bytes, list[str]] = {}
    for i, r in enumerate(runs, 1):
        groups.setdefault(np.asarray(r["values"]).tobytes(), []).append(str(i))
    if len(groups) == 1:
        why = "bit for bit the same whichever engine and number of workers"
    else:
        same_as_two = np.array_equal(one_thread["values"], two["values"])  # type: ignore[arg-type]
        why = (f"not bit for bit the same: {len(groups)} sets of runs with bit-identical figures (runs " +
               "; runs ".join(", ".join(g) for g in groups.values()) + f"); 1 worker runs with its share of the cores, "
               f"{cores} threads, 2 workers and Ray's one-CPU tasks with 1 each; " +
               ("held to 1 thread, 1 worker gives the 2-worker figures bit for bit: the thread count (the order in "
                "which multi-threaded BLAS adds its products up) is the whole difference" if same_as_two else
                "held to 1 thread, 1 worker still differs from 2 workers: the thread count is not the whole difference"))
    verdict = (
        f"Same cells, same figures: largest relative difference {worst:.1e} ({'met' if worst <= 5e-3 else 'NOT met'}: "
        f"<= 0.5%), {why}. 2 workers on 2 cores: {speed:.2f} x the time of 1, the fastest of {len(twos)} runs each "
        f"({', '.join(f'{t:.1f}' for t in twos)} s against {', '.join(f'{t:.1f}' for t in ones)} s, run in turn; "
        f"{'met' if speed <= 0.75 else 'NOT met'}: <= 0.75). Rerun into the same file: {reuse:.3f} x ({'met' if reuse <= 0.2 else 'NOT met'}: <= 0.2), every cell "
        f"reused ({rerun['reused']} of {len(base)})."
    )
    verdict += (f" Control (the machine's own): two CPU-bound processes at once took {ratios[0]:.2f} and "
                f"{ratios[1]:.2f} x the time of the same two in turn, before the runs and after run 4 (0.5: two free "
                "cores; 1.0: none free).")
    cell_time = np.median(runs[0]["cell_seconds"])  # type: ignore[arg-type]
    body = f"""## Sweeps: engines, workers and reruns (issue 25)

`benchmarks/sweep.py`: one sweep of CMU subject 35 at 30 fps, six whole trials (walks 35_02-04, runs 35_17, 35_19,
35_20), `--grid dmp.basis=10,20 --folds 3 --metric rollout --metric observe:10`, seed 0, {args.steps} training steps
per cell (6 cells, a median {cell_time:.1f} s each in run 1), run whole each time (worker start-up and torch's import
included). Relative difference: the largest over the 12 figures (6 cells, 2 metrics) against the first run's;
same: figures equal to the first run's bit for bit. Load: the 1-minute load average at the start / end of the run
(a shared machine: the times are noisy).

{table(["run", "engine", "seconds", "x run 1", "largest relative difference", "same", "load"], rows)}

{verdict}

Machine: {machine()}; {today()}; {(time.perf_counter() - t0) / 60:.1f} min in all.
"""
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('sweep', body)}")


if __name__ == "__main__":
    main()
