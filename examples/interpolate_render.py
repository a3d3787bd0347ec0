"""Blend a walk into a run with a rhythmic AE-DMP and render it as a stick figure (GIF) and BVH for Blender.

    python examples/interpolate_render.py --cmu ../shared/data/cmu35/30fps --fps 30
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mocapdmp.models import TrainConfig
from mocapdmp.services import export_bvh, interpolate_to_file, train
from mocapdmp.services.cmu import cmu_folder
from mocapdmp.services.figures import render_to_file


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cmu", type=Path, required=True)
    p.add_argument("--asf", type=Path)
    p.add_argument("--fps", type=float, required=True)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--frames", type=int, default=150)
    p.add_argument("--out", type=Path, default=Path("walk-to-run"))
    args = p.parse_args()
    motions = cmu_folder(args.cmu, asf=args.asf).read(args.fps)
    model = train(motions, TrainConfig(dmp_type="rhythmic", n_bases=20, steps=args.steps))
    args.out.mkdir(exist_ok=True)
    result = interpolate_to_file(model, args.out / "walk-to-run.amc", from_label="walk", to_label="run",
                                 center=args.frames / 2, frames=args.frames, force=True)  # fmt: skip
    export_bvh(result.motion, args.out / "walk-to-run.bvh", scale="metres", force=True)
    render_to_file(result.motion, args.out / "walk-to-run.gif", force=True)
    print(f"wrote walk-to-run.amc, .bvh and .gif in {args.out}")


if __name__ == "__main__":
    main()
