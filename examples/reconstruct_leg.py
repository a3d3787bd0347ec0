"""Train a denoising AE-DMP on all but one walk, then fill that walk's right leg in its second half.

    python examples/reconstruct_leg.py --cmu ../shared/data/cmu35/30fps --fps 30 --test 35_30
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mocapdmp.io import write_amc
from mocapdmp.models import TrainConfig
from mocapdmp.services import train
from mocapdmp.services.cmu import cmu_folder
from mocapdmp.services.reconstruct import reconstruct


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cmu", type=Path, required=True)
    p.add_argument("--asf", type=Path)
    p.add_argument("--fps", type=float, required=True)
    p.add_argument("--test", default="35_30", help="the held-out trial")
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--out", type=Path, default=Path("reconstructed.amc"))
    args = p.parse_args()
    motions = cmu_folder(args.cmu, asf=args.asf).read(args.fps)
    test = next((m for m in motions if m.name == args.test), None)
    train_set = [m for m in motions if m.name != args.test]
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
