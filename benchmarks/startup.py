"""Whole-process cost of the file commands: start-up, a 28 MB import, peak memory (issue 15, rows 1-3).

Every figure is a fresh process, as a user runs it, timed from spawn to
exit; each is the best of ``--repeats`` runs, the commands taking turns so
that a busy moment of a shared machine hits them alike.

- start-up: ``mocapdmp import-amc 35_01.amc`` (0.36 MB, 358 frames) against
  ``python -c "import numpy, h5py"``; goal <= 2x.
- a 28 MB AMC (35_01 repeated 100 times and renumbered, as
  ``benchmarks/amc_parse.py`` makes it): ``mocapdmp import-amc`` against a
  plain line reader (a 20-line Python script: split, float(), np.array)
  parsing it, whole process; goal >= 1.5x faster.
- peak memory (max RSS) of that import, above the CLI's baseline (the same
  command on 35_01), in units of the array it fills (35,800 x 62 float64,
  17.8 MB); goal <= 5x.

The CLI runs as the console script does (``from mocapdmp.cli import main;
main()``) from ``--src`` (default: this checkout); ``--before SRC`` measures
another checkout in the same rounds, for a before/after table, with
``--before-python`` if it needs other dependencies (an older checkout wants
the typer it was written for).

Python runs with its bytecode cache, as an installed package has it (pip
compiles the modules it installs; an editable checkout caches them on first
use): the benchmark unsets ``PYTHONDONTWRITEBYTECODE``, which some shells and
containers set and which makes every start compile the project's modules
again, and runs each command once before it counts.

    python benchmarks/startup.py [--repeats 7] [--before /path/to/old/src --before-label COMMIT [--before-python PY]] [--no-write]

About 1-2 minutes on 2 cores (twice that with --before).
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

from _report import CMU35, ROOT, machine, table, today, update_section
from amc_parse import big_amc

LINE_READER = '''
import sys
import numpy as np
rows, row = [], None
with open(sys.argv[1]) as fh:
    for line in fh:
        tokens = line.split()
        if not tokens or line[0] in "#:":
            continue
        if len(tokens) == 1 and tokens[0].isdigit():
            if row is not None:
                rows.append(row)
            row = []
            continue
        row.extend(float(t) for t in tokens[1:])
rows.append(row)
values = np.array(rows)
print(values.shape)
'''
# the console script's two lines, and the process's own peak memory (VmHWM) written on exit: ru_maxrss
# of a child would count the pages it shared with this (larger) process before exec
CLI = """import atexit, sys
def _peak():
    try:
        kb = next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM:'))
    except OSError:
        import resource
        kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // (1024 if sys.platform == 'darwin' else 1)
    sys.stderr.write(f'PEAK_KB {kb}\\n')
atexit.register(_peak)
from mocapdmp.cli import main
main()
"""


def run_once(argv: list[str], env: dict[str, str], remove: Path | None = None) -> tuple[float, float, int]:
    """Wall seconds, CPU seconds (user + system) and peak resident memory (bytes; 0 if not reported) of one process."""
    if remove is not None and remove.exists():
        remove.unlink()
    start = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate()
    seconds = time.perf_counter() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = usage.ru_utime + usage.ru_stime - _cpu_before[0]
    _cpu_before[0] = usage.ru_utime + usage.ru_stime
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv[:4])}... failed ({proc.returncode}): {err}")
    peak = [line for line in err.splitlines() if line.startswith("PEAK_KB ")]
    rss = int(peak[-1].split()[1]) * 1024 if peak else 0
    return seconds, cpu, rss


_cpu_before = [0.0]  # children's CPU time so far: each run's is the difference


def add_tree_arguments(parser: argparse.ArgumentParser) -> None:
    """``--src`` (the tree to measure), and ``--before``, ``--before-label``, ``--before-python`` (another, alike)."""
    parser.add_argument("--src", type=Path, default=ROOT / "src", help="the mocapdmp source tree to measure")
    parser.add_argument("--before", type=Path, default=None, help="another source tree, measured alike")
    parser.add_argument("--before-label", default="before", help="its name in the table, e.g. a commit")
    parser.add_argument("--before-python", default=sys.executable, help="the interpreter (environment) for --before")


def source_trees(args: argparse.Namespace) -> dict[str, tuple[Path, str]]:
    """Label -> (source tree, interpreter): ``now`` and, with ``--before``, the other tree."""
    now = {"now": (args.src, sys.executable)}
    return now | ({args.before_label: (args.before, args.before_python)} if args.before else {})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    add_tree_arguments(parser)
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()
    t_all = time.perf_counter()

    py = sys.executable
    asf, small = CMU35 / "35.asf", CMU35 / "35_01.amc"
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        big = tmp / "big.amc"
        data = big_amc()
        big.write_bytes(data)
        reader = tmp / "line_reader.py"
        reader.write_text(LINE_READER)
        out = tmp / "out.h5"
        trees = source_trees(args)
        plain = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
        jobs: dict[str, tuple[list[str], dict[str, str], Path | None]] = {
            "bare": ([py, "-c", "import numpy, h5py"], plain, None),
            "line reader": ([py, str(reader), str(big)], plain, None),
        }
        for k, (src, python) in trees.items():
            env = {**plain, "PYTHONPATH": str(src)}
            jobs[f"small {k}"] = ([python, "-c", CLI, "import-amc", str(small), "--asf", str(asf), "--fps", "120", "--out", str(out)], env, out)
            jobs[f"big {k}"] = ([python, "-c", CLI, "import-amc", str(big), "--asf", str(asf), "--fps", "120", "--out", str(out)], env, out)
        for argv, env, remove in jobs.values():  # bytecode caches written, files in the page cache
            run_once(argv, env, remove)
        best: dict[str, tuple[float, int]] = {}
        cpu: dict[str, float] = {}
        for _ in range(args.repeats):
            for name, (argv, env, remove) in jobs.items():
                seconds, used, rss = run_once(argv, env, remove)
                s0, r0 = best.get(name, (float("inf"), 1 << 62))
                best[name] = (min(s0, seconds), min(r0, rss))
                cpu[name] = min(cpu.get(name, float("inf")), used)
    array_mb = 35_800 * 62 * 8 / 1e6
    bare = best["bare"][0]
    line = best["line reader"][0]
    rows = []
    for k in trees:
        small_s, small_rss = best[f"small {k}"]
        big_s, big_rss = best[f"big {k}"]
        rows.append(
            [
                k,
                f"{small_s:.2f} s ({small_s / bare:.1f}x the bare import); CPU {cpu[f'small {k}']:.2f} s "
                f"({cpu[f'small {k}'] / cpu['bare']:.1f}x)",
                f"{big_s:.2f} s ({line / big_s:.2f}x faster than the line reader); CPU {cpu[f'big {k}']:.2f} s "
                f"({cpu['line reader'] / cpu[f'big {k}']:.2f}x)",
                f"{big_rss / 1e6:.0f} MB; {(big_rss - small_rss) / 1e6:.0f} MB above the baseline = "
                f"{(big_rss - small_rss) / 1e6 / array_mb:.1f}x the array",
            ]
        )
    elapsed = time.perf_counter() - t_all
    body = "\n\n".join(
        [
            "## Start-up, whole-process import and peak memory",
            f"`benchmarks/startup.py`, {today()}, {machine()}; whole run {elapsed:.0f} s.",
            f"Fresh processes with bytecode caches, as an installed package has them, after one run each that is "
            f"not counted; best of {args.repeats} runs each (the commands take turns); wall time, and CPU time "
            f"(user + system, which a busy machine inflates less). Anchors: `python -c \"import numpy, h5py\"` "
            f"{bare:.2f} s (CPU {cpu['bare']:.2f} s); the plain line reader on the 28 MB AMC ({len(data) / 1e6:.1f} MB, "
            f"35,800 frames) {line:.2f} s (CPU {cpu['line reader']:.2f} s); load average when the run ended "
            f"{os.getloadavg()[0]:.1f}. Memory is the peak resident size; the "
            f"baseline is the same command importing 35_01.amc; the array is {array_mb:.1f} MB.",
            table(
                ["code", "import-amc 35_01.amc (goal <= 2x)", "import-amc 28 MB (goal >= 1.5x)", "peak memory, 28 MB (goal <= 5x)"],
                rows,
            ),
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('startup', body)}")


if __name__ == "__main__":
    main()
