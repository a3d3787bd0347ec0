"""AMC parse throughput: the vectorised mocapdmp reader against a line-by-line one.

The input is 35_01.amc (CMU subject 35, walk, 358 frames) repeated 100 times
and renumbered: about 28 MB, 35,800 frames. Both readers run in this one
process on the same bytes; the figure is the median of several runs.

    python benchmarks/amc_parse.py [--repeats 5] [--no-write]
"""

from __future__ import annotations

import argparse

import numpy as np

from _report import CMU35, machine, median_time, table, today, update_section
from mocapdmp.io import parse_amc, read_asf


def big_amc(copies: int = 100) -> bytes:
    lines = (CMU35 / "35_01.amc").read_text().splitlines()
    header = [ln for ln in lines if ln.startswith((":", "#"))]
    frames: list[list[str]] = []
    for ln in lines[len(header):]:
        if ln.strip().isdigit():
            frames.append([])
        else:
            frames[-1].append(ln)
    out = list(header)
    k = 1
    for _ in range(copies):
        for frame in frames:
            out.append(str(k))
            out.extend(frame)
            k += 1
    return ("\n".join(out) + "\n").encode("ascii")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()

    skeleton = read_asf(CMU35 / "35.asf")
    data = big_amc()
    fast = parse_amc(data, skeleton, fps=120)
    plain = parse_amc(data, skeleton, fps=120, strict_lines=True)
    assert np.array_equal(fast.values, plain.values)
    n_frames = fast.n_frames
    mb = len(data) / 1e6
    rows = []
    results = {}
    for label, strict in (("mocapdmp (vectorised)", False), ("line by line", True)):
        t = median_time(lambda: parse_amc(data, skeleton, fps=120, strict_lines=strict), repeats=args.repeats)
        results[label] = t
        rows.append([label, f"{t:.3f}", f"{mb / t:.1f}", f"{n_frames / t:,.0f}"])
    speedup = results["line by line"] / results["mocapdmp (vectorised)"]
    body = "\n\n".join(
        [
            "## AMC parse throughput",
            f"`benchmarks/amc_parse.py`, {today()}, {machine()}.",
            f"Input: 35_01.amc repeated 100 times, {mb:.1f} MB, {n_frames:,} frames of 62 channels; "
            f"median of {args.repeats} runs after one warm-up, both readers in one process, identical results.",
            table(["reader", "seconds", "MB/s", "frames/s"], rows),
            f"The vectorised reader is {speedup:.1f}x the line-by-line one (the strict parser that also "
            "reports errors with their line numbers).",
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('amc_parse', body)}")


if __name__ == "__main__":
    main()
