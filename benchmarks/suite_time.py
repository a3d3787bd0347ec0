"""How long the README's test command takes on this machine (issue 15: "the suite stays under 2 minutes on 2 cores").

Runs ``python -m pytest -q -n auto`` in this checkout (``--before ROOT``:
also in another checkout, the two taking turns) ``--repeats`` times, and
records pytest's own figure (its ``N passed in S s`` line), the wall time
of the whole process, its CPU time (user + system of every process it
started: the workers and the commands they run) and the load average
before and after each run, so that a busy moment of a shared machine shows.

The shared data is found as the tests find it (``../shared/data`` beside
the checkout, or ``$MOCAPDMP_CMU35`` and ``$MOCAPDMP_BANDAI1``).

    python benchmarks/suite_time.py [--repeats 1] [--before /path/to/old/checkout --before-label COMMIT] [--no-write]

Two to three minutes per run on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

from _report import CMU35, ROOT, machine, table, today, update_section

COMMAND = [sys.executable, "-m", "pytest", "-q", "-n", "auto"]


def run_suite(root: Path) -> dict[str, object]:
    """One run of the test command in ``root``: pytest's summary, wall and CPU seconds, load before and after."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(root / "src")
    env.setdefault("MOCAPDMP_CMU35", str(CMU35))
    env.setdefault("MOCAPDMP_BANDAI1", str(CMU35.parent / "bandai1"))
    load_before = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(COMMAND, cwd=root, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    summary = [ln for ln in proc.stdout.splitlines() if re.search(r"\d+ (passed|failed)", ln)]
    if proc.returncode != 0 or not summary:
        raise SystemExit(f"the suite failed in {root} ({proc.returncode}):\n{proc.stdout[-3000:]}{proc.stderr[-2000:]}")
    reported = re.search(r"in ([\d.]+)s", summary[-1])
    return {
        "summary": summary[-1].strip("= "),
        "pytest": float(reported.group(1)) if reported else float("nan"),
        "wall": wall,
        "cpu": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime),
        "load": (load_before, os.getloadavg()[0]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--before", type=Path, default=None, help="another checkout (its root), run alike")
    parser.add_argument("--before-label", default="before", help="its name in the table, e.g. a commit")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()
    t_all = time.perf_counter()
    trees = {"now": ROOT} | ({args.before_label: args.before} if args.before else {})
    runs: list[tuple[str, dict[str, object]]] = []
    for _ in range(args.repeats):
        for name, root in trees.items():
            runs.append((name, run_suite(root)))
            print(name, runs[-1][1], flush=True)
    rows = [
        [name, str(r["summary"]), f"{r['pytest']:.0f} s", f"{r['wall']:.0f} s", f"{r['cpu']:.0f} s",
         f"{r['load'][0]:.1f} / {r['load'][1]:.1f}"]  # type: ignore[index]
        for name, r in runs
    ]  # fmt: skip
    best = min(float(r["pytest"]) for name, r in runs if name == "now")  # type: ignore[arg-type]
    elapsed = time.perf_counter() - t_all
    body = "\n\n".join(
        [
            "## The test suite's time",
            f"`benchmarks/suite_time.py`, {today()}, {machine()}; whole run {elapsed:.0f} s.",
            f"The README's test command, `{' '.join(['python', *COMMAND[1:]])}`, run {args.repeats} time(s)"
            + (f", taking turns with {args.before_label}" if args.before else "")
            + ". CPU is user + system time of every process the run started; the load average (1 minute) is read "
            "before and after each run. Goal (issue 15): under 2 minutes on 2 cores.",
            table(["code", "pytest's summary", "pytest's time", "wall", "CPU", "load before / after"], rows),
            f"Best run of this checkout: {best:.0f} s (goal under 120 s: {'met' if best < 120 else 'not met'}).",
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('suite_time', body)}")


if __name__ == "__main__":
    main()
