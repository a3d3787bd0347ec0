"""BVH on the Bandai-Namco files: Euler jumps, the continuous coding, import -> export -> import, read speed.

For each of the 18 files of ../shared/data/bandai1 (or $MOCAPDMP_BANDAI1):
how often a plain per-channel Euler angle jumps by more than 180 degrees
from one frame to the next, how many jumps remain after per-channel
unwrapping (branch flips), the largest frame-to-frame step of the
continuous rotation-vector coding against the largest true turn of a
joint, the largest joint position error of import -> export -> import
and of decode(encode(.)), and the read time. Writes the section
``bvh-bandai`` of docs/bvh.md (about 10 s on 2 cores).

    python benchmarks/bvh_rotations.py [--repeats 5] [--no-write]

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
from _report import ROOT, machine, median_time, table, today, update_section

from mocapdmp.core.kinematics import forward_kinematics, merge_root_chain
from mocapdmp.core.motion import unwrap_angles
from mocapdmp.core.rotations import (
    angle_jumps,
    constant_channels,
    decode_rotations,
    encode_rotations,
    euler_to_quat,
    rotation_coding,
)
from mocapdmp.io.bvh import read_bvh, write_bvh

BANDAI1 = Path(os.environ.get("MOCAPDMP_BANDAI1", ROOT.parent / "shared" / "data" / "bandai1"))
DOC = ROOT / "docs" / "bvh.md"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/bvh.md alone")
    args = parser.parse_args()

    paths = sorted(BANDAI1.glob("*.bvh"))
    if len(paths) != 18:
        raise SystemExit(f"expected the 18 Bandai-Namco files in {BANDAI1}, found {len(paths)}")
    raw = [read_bvh(p) for p in paths]
    motions = [merge_root_chain(m) for m in raw]
    sk = motions[0].skeleton
    angles = [c for c in sk.channels if c.rsplit(".", 1)[1].startswith("r")]
    coding = rotation_coding(sk, sk.channels, [m.values for m in motions])
    cindex = {c: i for i, c in enumerate(coding.coded)}
    rows = []
    totals = {"frames": 0, "jumps": 0, "flips": 0}
    by_channel = dict.fromkeys(angles, 0)
    worst = {"roundtrip": 0.0, "coding": 0.0, "ratio": 0.0, "step": 0.0}
    fastest = ""
    with tempfile.TemporaryDirectory() as tmp:
        for path, m_raw, m in zip(paths, raw, motions):
            euler = m.select(angles).values
            jumps = angle_jumps(euler)
            for c, n in zip(angles, jumps):
                by_channel[c] += int(n)
            flips = int(angle_jumps(unwrap_angles(euler), threshold=90).sum())
            coded = encode_rotations(m.values, coding)
            step, turn = 0.0, 0.0
            for j, order, names in zip(coding.joints, coding.orders, coding.euler):
                k = cindex[f"{j}.vx"]
                s = np.linalg.norm(np.diff(coded[:, k : k + 3], axis=0), axis=1)
                q = euler_to_quat(m.select(names).values, order)
                t = 2 * np.arccos(np.clip(np.abs(np.einsum("ti,ti->t", q[1:], q[:-1])), 0, 1))
                step, turn = max(step, float(s.max())), max(turn, float(t.max()))
                if s.max() > worst["step"]:
                    worst["step"], fastest = float(s.max()), f"`{j}` in {path.stem}"
                worst["ratio"] = max(worst["ratio"], float(np.max(s / np.maximum(t, 1e-12), initial=0.0)))
            to_mm = sk.metres_per_unit * 1000
            fk = forward_kinematics(m_raw).positions
            back = read_bvh(write_bvh(m_raw, Path(tmp) / "out.bvh", force=True))
            roundtrip = float(np.abs(forward_kinematics(back).positions - fk).max()) * to_mm
            decoded = m.replace(values=decode_rotations(coded, coding, start=m.values[0]))
            coding_err = float(np.abs(forward_kinematics(decoded).positions[:, 1:] - fk[:, 1:]).max()) * to_mm
            seconds = median_time(lambda p=path: read_bvh(p), repeats=args.repeats)
            totals["frames"] += m.n_frames
            totals["jumps"] += int(jumps.sum())
            totals["flips"] += flips
            worst["roundtrip"] = max(worst["roundtrip"], roundtrip)
            worst["coding"] = max(worst["coding"], coding_err)
            rows.append([
                path.stem, m.n_frames, int(jumps.sum()), int((jumps > 0).sum()), flips,
                f"{np.degrees(step):.1f}", f"{np.degrees(turn):.1f}", f"{roundtrip:.1e}", f"{coding_err:.1e}",
                f"{seconds * 1000:.1f}",
            ])  # fmt: skip
    fill = constant_channels([m.values for m in motions], sk.channels)
    loose = constant_channels([m.values for m in motions], sk.channels, tol=0.05)
    positions = [c for c in sk.channels if not c.rsplit(".", 1)[1].startswith("r")]
    pooled = np.concatenate([m.values for m in motions])
    near = ", ".join(
        f"`{c}` range {np.ptp(pooled[:, sk.channel_index[c]]):.3f} cm" for c in positions if c in loose and c not in fill
    )
    flips = "no Tait-Bryan branch flips in this data" if not totals["flips"] else "branch flips"
    jumping = ", ".join(f"`{c}` {n}" for c, n in sorted(by_channel.items(), key=lambda kv: -kv[1]) if n)
    body = "\n\n".join(
        [
            f"Measured by `benchmarks/bvh_rotations.py` on {today()}; {machine()}.",
            f"The 18 files hold {totals['frames']} frames of {len(angles)} Euler angles (ZXY, 22 joints). "
            f"Plain per-channel Euler angles jump by more than 180 degrees between two frames "
            f"**{totals['jumps']} times** ({jumping}: angles that cross +-180 degrees); after unwrapping "
            f"each channel over time {totals['flips']} jumps of more than 90 degrees remain ({flips}). "
            f"The rotation-vector coding "
            f"(`mocapdmp.core.rotations.encode_rotations`, each joint relative to its mean rotation over the "
            f"18 files) never moves more than {worst['ratio']:.2f} times the joint's true turn between two "
            f"frames, so it has no jumps; its largest step, {np.degrees(worst['step']):.1f} degrees, is {fastest} "
            f"turning that fast. Decoding it gives every "
            f"joint below `joint_Root` back within {worst['coding']:.1e} mm, and import -> export -> import "
            f"every joint within {worst['roundtrip']:.1e} mm (the 1 mm target).",
            f"Of the {len(positions)} position channels, {len(fill)} never change over the 18 files "
            f"(range at most 1e-4 cm: fill values, the bone lengths); within 0.05 cm {len(loose)} do "
            f"({near}: the files come with three header variants, whose OFFSETs differ there); the others "
            f"vary ({', '.join(f'`{c}`' for c in positions if c not in loose)}).",
            table(
                ["file", "frames", "Euler jumps > 180 deg", "channels that jump", "jumps > 90 deg after unwrap",
                 "largest coded step (deg)", "largest joint turn (deg)", "round trip error (mm)",
                 "coding error (mm)", "read (ms)"],
                rows,
            ),  # fmt: skip
            "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.",
        ]
    )
    print(body)
    if not args.no_write:
        update_section("bvh-bandai", body, doc=DOC)
        print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
