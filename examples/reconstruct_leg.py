"""Train a denoising AE-DMP on all but one walk, then fill that walk's right leg in its second half.

    python examples/reconstruct_leg.py --cmu ../shared/data/cmu35/30fps --fps 30 --test 35_30
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mocapdmp.io import read_amc, read_asf, write_amc
from mocapdmp.models import TrainConfig
from mocapdmp.services import train
from mocapdmp.services.reconstruct import reconstruct

RUNS = {17, 19, 20, 21, 22, 23, 24, 25, 26}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cmu", type=Path, required=True)
    p.add_argument("--asf", type=Path)
    p.add_argument("--fps", type=float, required=True)
    p.add_argument("--test", default="35_30", help="the held-out trial")
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--out", type=Path, default=Path("reconstructed.amc"))
    args = p.parse_args()
    asf = args.asf or next(iter(sorted(args.cmu.glob("*.asf")) or sorted(args.cmu.parent.glob("*.asf"))))
    skeleton = read_asf(asf)
    train_set, test = [], None
    for path in sorted(args.cmu.glob("35_*.amc")):
        label = "run" if int(path.stem.split("_")[1]) in RUNS else "walk"
        m = read_amc(path, skeleton, fps=args.fps, label=label)
        if path.stem == args.test:
            test = m
        else:
            train_set.append(m)
    if test is None:
        raise SystemExit(f"{args.test}.amc is not in {args.cmu}")
    model = train(train_set, TrainConfig(noise="limbs", noise_level=0.5, dmp_share="demo", steps=args.steps))
    half = test.n_frames // 2
    for method in ("latent", "dae", "nearest"):
        r = reconstruct(model, test, missing=["right-leg"], frames=(half, test.n_frames), method=method)
        print(f"{method:8s} right leg RMSE over frames {half}:{test.n_frames}: {r.mean_rmse_deg:.2f} degrees")
        if method == "latent":
            write_amc(r.motion, args.out, force=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
