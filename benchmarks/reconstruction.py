"""Reconstruction benchmark: the CMU subject-35 missing-data protocol on held-out walks,
and the research's missing-joint demonstrations on the training walk 35_01.

    python benchmarks/reconstruction.py [--steps 3000] [--no-write]
"""

from __future__ import annotations

import argparse
import time


from _report import CMU35, machine, table, today, update_section
from cmu35_missing import ALL_METHODS, PARTS, PROTOCOL_CONFIG, run_protocol, test_sequence, train_model
from mocapdmp.core import resolve_channels
from mocapdmp.io import read_amc, read_asf
from mocapdmp.models import TrainConfig
from mocapdmp.services import train
from mocapdmp.services.reconstruct import reconstruct

HELD_OUT = ["35_28", "35_30", "35_34"]
PUBLISHED = {  # Lawrence, AISTATS 2007, on 35_29, as printed in GPmat's README
    "GP-LVM (q=3)": (3.40, 2.49),
    "nearest neighbour (scaled)": (4.44, 2.62),
    "nearest neighbour": (4.11, 3.20),
    "training mean": (10.5, 4.3),
}
CONTACTS_ON = "latent, `--contacts on` (the default of the command)"
DEMOS = ["rradius", "right-forearm", "rtibia", "right-foreleg"]


def protocol(skeleton, steps: int) -> tuple[str, dict]:
    results: dict[tuple[str, str, str], float] = {}
    info = []
    for trial in HELD_OUT:
        test = CMU35 / "30fps" / f"{trial}.amc"
        model, n_train, secs = train_model(CMU35 / "30fps", test, skeleton, 30.0, steps)
        motion, frames = test_sequence(test, skeleton, 30.0)
        info.append(f"{trial}: {motion.n_frames} frames after dropping the first, missing {frames[0]}:{frames[1]}, "
                    f"model trained on {n_train} trials in {secs:.0f} s")  # fmt: skip
        for row in run_protocol(model, motion, frames, ALL_METHODS):
            results[(trial, str(row["part"]), str(row["method"]))] = float(row["rmse_deg"])
        for part, bones in PARTS.items():  # the command's default: the fill solved with the floor, limits and steps
            missing = resolve_channels(bones, motion.skeleton)
            r = reconstruct(model, motion, missing=missing, frames=frames, method="latent", contacts=True)
            results[(trial, part, CONTACTS_ON)] = float(r.mean_rmse_deg)
        print(info[-1], flush=True)
    rows = []
    for method in [*ALL_METHODS, CONTACTS_ON]:
        row = [method]
        for trial in HELD_OUT:
            row += [f"{results[(trial, 'leg', method)]:.2f}", f"{results[(trial, 'body', method)]:.2f}"]
        rows.append(row)
    header = ["method"] + [f"{t} {p}" for t in HELD_OUT for p in ("leg", "body")]
    pub = table(["published on 35_29", "leg", "body"], [[k, f"{a:.2f}", f"{b:.2f}"] for k, (a, b) in PUBLISHED.items()])
    default = "latent"
    checks = []
    for trial in HELD_OUT:
        leg, body = results[(trial, "leg", default)], results[(trial, "body", default)]
        beats = all(
            results[(trial, part, default)] < results[(trial, part, other)]
            for part in ("leg", "body")
            for other in ("nearest", "pca")
        )
        checks.append(f"{trial}: leg {leg:.2f} ({'below' if leg < 3.0 else 'NOT below'} 3.0), body {body:.2f} "
                      f"({'below' if body < 2.2 else 'NOT below'} 2.2), "
                      f"{'beats' if beats else 'does NOT beat'} nearest and pca on both parts")  # fmt: skip
    text = "\n\n".join(
        [
            "### The CMU subject-35 missing-data protocol",
            "Each held-out walk in turn: the model is trained from scratch on the other 30 trials at 30 fps "
            f"(walks and runs; `{PROTOCOL_CONFIG}`), the test trial loses its first frame, and in its second half "
            "either the right leg (7 channels) or the upper body (30 channels) is removed. Figures: RMS error in "
            "degrees over the missing frames and channels (`benchmarks/cmu35_missing.py` prints the same per run).",
            "; ".join(info) + ".",
            table(header, rows),
            pub,
            "Against the targets (the default method `latent` below GP-LVM's figures, leg 3.0 and body 2.2, and "
            "better than `nearest` and `pca`): " + "; ".join(checks) + ".",
            "Contacts (issue 22: a missing leg at least as well with them as without): " + "; ".join(
                f"{t} leg {results[(t, 'leg', CONTACTS_ON)]:.2f} on, {results[(t, 'leg', 'latent')]:.2f} off "
                f"({'at least as well' if results[(t, 'leg', CONTACTS_ON)] <= results[(t, 'leg', 'latent')] + 0.005 else 'WORSE'}), "
                f"body {results[(t, 'body', CONTACTS_ON)]:.2f} on, {results[(t, 'body', 'latent')]:.2f} off" for t in HELD_OUT) + ". "
            "The rows above the last are `--contacts off`; the last is `reconstruct`'s default, `--contacts on` "
            "(only the filled values change, solved in latent space with the floor, the joint limits and the "
            "steps between frames as constraints).",
            "The `latent` method runs with its defaults, which `benchmarks/tune_latent.py` chose on the validation "
            "walks 35_31 and 35_32 (its section of this page); none of the three walks above was used to choose any "
            "setting. The baselines have no tuned settings "
            "(`pca` keeps the components explaining 95% of the training variance).",
        ]
    )
    return text, results


def research_demos(skeleton, steps: int) -> str:
    walk = read_amc(CMU35 / "35_01.amc", skeleton, fps=120, label="walk")
    t = time.perf_counter()
    model = train([walk], TrainConfig(**{**PROTOCOL_CONFIG, "steps": steps}))
    secs = time.perf_counter() - t
    methods = ["latent", "dae", "nearest", "pca", "mean"]
    rows = []
    for name in DEMOS:
        chans = resolve_channels(name, skeleton)
        row = [name, len(chans)]
        for method in methods:
            row.append(f"{reconstruct(model, walk, missing=chans, method=method).mean_rmse_deg:.2f}")
        rows.append(row)
    return "\n\n".join(
        [
            "### The research's demonstrations: missing joints on the training walk",
            f"35_01 at 120 fps (358 frames), the same denoising AE-DMP trained on it ({secs:.0f} s); the joint is "
            "missing in every frame, so `interp` has nothing to bridge and the periodic residual nothing to learn "
            "from. `nearest` searches the training frames, which here include the test frames themselves with the "
            "missing joint present: its figure is a lower bound no real use would see.",
            table(["missing", "channels"] + methods, rows),
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=PROTOCOL_CONFIG["steps"])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    t0 = time.perf_counter()
    skeleton = read_asf(CMU35 / "35.asf")
    p1, results = protocol(skeleton, args.steps)
    p2 = research_demos(skeleton, args.steps)
    body = "\n\n".join(
        [
            "## Reconstruction of missing joints",
            f"`benchmarks/reconstruction.py`, {today()}, {machine()}; whole run {time.perf_counter() - t0:.0f} s.",
            p1,
            p2,
        ]
    )
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('reconstruction', body)}")


if __name__ == "__main__":
    main()
