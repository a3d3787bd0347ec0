"""BVH in, measured on the Bandai-Namco walks and runs: import, round trip, a style never seen, generation.

On the 18 files of ../shared/data/bandai1 (or $MOCAPDMP_BANDAI1), through
the services the commands call:

1. Import (``import-bvh``: read, root chain merged) of the 12 walks and 6
   runs, and import -> ``export-bvh`` -> read: the largest joint position
   error of every joint from the hips down and every End Site (the body),
   and, imported with ``--keep-root-chain``, of every joint including the
   ROOT ``joint_Root``.
2. Leave one style out, over all six styles (the protocol was fixed before
   any result was seen: every style is held out once, and no setting is
   tuned here). For each style a default ``train`` (``TrainConfig()``: the
   AE-DMP, 3000 steps) learns from the other five styles' 10 walks and 5
   runs; each of the held-out style's two walks loses its right leg
   (``--missing right-leg``: UpperLeg_R, LowerLeg_R, Foot_R, Toes_R, 12
   angles and 12 position channels) in its second half, and is
   reconstructed with the default method ``latent`` and with ``nearest``
   (``pca`` and ``mean`` for scale). Figures: RMS over the missing angles
   (degrees, a whole turn apart counting as equal) and the mean distance of
   the knee, ankle, toe and toe-tip positions from the truth (mm, forward
   kinematics), over the missing frames; and whether every other channel
   came back bit for bit.
3. ``generate --movement walk --out walk.bvh`` (and run) from each fold's
   model, read back from the file: its hierarchy against the training
   data's, its frame rate, and its lowest foot point (``feet(skeleton)``:
   ankle, toes, toe tip; forward kinematics) against the source's floor,
   the lowest foot point of the training motions; as the command does, with
   the root's travel and the contact correction on (the defaults), and the
   raw output (``--contacts off``) beside it.

Writes the section ``bvh`` of docs/benchmarks.md. About 6 x the time of one
default training on 15 motions (about 40 s each on 2 quiet cores).

    python benchmarks/bvh.py [--steps 3000] [--styles normal happy ...] [--threads N] [--no-write]

(``--threads 1`` is much faster than torch's default on a busy machine; the
section names the thread count it ran with.)

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from _report import ROOT, machine, table, today, update_section

from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.core.naming import feet
from mocapdmp.io import read_dataset
from mocapdmp.io.bvh import format_bvh_hierarchy, read_bvh, read_bvh_raw
from mocapdmp.models import TrainConfig
from mocapdmp.services import export_bvh, generate_to_file, import_bvh, train
from mocapdmp.services.reconstruct import reconstruct

BANDAI1 = Path(os.environ.get("MOCAPDMP_BANDAI1", ROOT.parent / "shared" / "data" / "bandai1"))
STYLES = ("normal", "active", "tired", "happy", "sad", "childish")
METHODS = ("latent", "nearest", "pca", "mean")
LEG_POINTS = ("LowerLeg_R", "Foot_R", "Toes_R", "Toes_R/end")
"""The right leg's points that move when its angles do (the hip joint rides on the hips)."""
ATTRIBUTION = "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0."


def files(kind: str, style: str) -> list[Path]:
    return sorted(BANDAI1.glob(f"{kind}_{style}_00*.bvh"))


def round_trip(tmp: Path) -> dict[str, object]:
    """Import every file (merged and kept), export each motion, read it back: joint position errors (mm)."""
    walks = [p for s in STYLES for p in files("walk", s)]
    runs = [p for s in STYLES for p in files("run", s)]
    t = time.perf_counter()
    merged = tmp / "merged.h5"
    import_bvh(walks, out=merged, label="walk")
    import_bvh(runs, out=merged, label="run")
    seconds = time.perf_counter() - t
    kept = tmp / "kept.h5"
    import_bvh(walks + runs, out=kept, merge=False)
    out: dict[str, object] = {"walks": len(walks), "runs": len(runs), "seconds": seconds}
    body = carrier = whole = 0.0
    moved = []
    for which, path in (("merged", merged), ("kept", kept)):
        ds = read_dataset(path)
        for m in ds.motions:
            src = read_bvh_raw(BANDAI1 / f"{m.name}.bvh")
            back = read_bvh_raw(export_bvh(m, tmp / "x.bvh", force=True).path)
            assert back.joints == src.joints
            err = np.abs(back.positions() - src.positions()).max(axis=(0, 2)) * m.skeleton.metres_per_unit * 1000
            root = src.joints.index("joint_Root")
            if which == "merged":
                body = max(body, float(np.delete(err, root).max()))
                carrier = max(carrier, float(err[root]))
                if err[root] > 1.0:
                    moved.append(m.name)
            else:
                whole = max(whole, float(err.max()))
    out.update(body_mm=body, carrier_mm=carrier, moved=moved, whole_mm=whole)
    frames = sum(read_bvh(p).n_frames for p in walks + runs)
    out["frames"] = frames
    return out


def leg_error(truth, filled, frames: tuple[int, int]) -> float:
    """Mean distance (mm) of the right leg's moving points over the missing frames."""
    a, b = frames
    pt, pf = forward_kinematics(truth), forward_kinematics(filled)
    idx = [pt.names.index(n) for n in LEG_POINTS]
    d = np.linalg.norm(pt.positions[a:b, idx] - pf.positions[a:b, idx], axis=-1)
    return float(d.mean()) * truth.skeleton.metres_per_unit * 1000


def floor_of(motions) -> float:
    """The lowest foot point of the motions (up axis, file units)."""
    low = np.inf
    for m in motions:
        pose = forward_kinematics(m)
        pts = [pose.names.index(n) for side in feet(m.skeleton).values() for n in side]
        low = min(low, float(pose.positions[:, pts, "XYZ".index(m.skeleton.up_axis)].min()))
    return low


def training_data(style: str, tmp: Path):
    data = tmp / f"without-{style}.h5"
    if not data.exists():
        others = [s for s in STYLES if s != style]
        import_bvh([p for s in others for p in files("walk", s)], out=data, label="walk")
        import_bvh([p for s in others for p in files("run", s)], out=data, label="run")
    return read_dataset(data).motions


def generated(model, motions, label: str, out: Path, *, contacts: bool = True) -> dict[str, object]:
    """``generate --movement LABEL --out X.bvh``, read back: hierarchy, fps, the lowest foot point against the floor."""
    floor = floor_of(motions)
    generate_to_file(model, out, label=label, contacts=contacts)
    raw = read_bvh_raw(out)
    back = read_bvh(out)
    pose = forward_kinematics(back)
    pts = [pose.names.index(n) for side in feet(back.skeleton).values() for n in side]
    low = pose.positions[:, pts, "XYZ".index(back.skeleton.up_axis)].min(axis=1)
    mm = back.skeleton.metres_per_unit * 1000
    return {
        "hierarchy": out.read_text().split("MOTION")[0] == format_bvh_hierarchy(model.skeleton),
        "fps": 1.0 / raw.frame_time, "frames": back.n_frames, "floor_cm": floor,
        "below_mm": (floor - float(low.min())) * mm, "frames_below_5mm": int(((floor - low) * mm > 5).sum()),
    }  # fmt: skip


def fold(style: str, steps: int, tmp: Path) -> dict[str, object]:
    """Train on the other five styles, reconstruct the held-out walks, generate a walk and a run."""
    motions = training_data(style, tmp)
    t = time.perf_counter()
    model = train(motions, TrainConfig(steps=steps))
    seconds = time.perf_counter() - t
    rows = []
    untouched = True
    tests = import_bvh(files("walk", style), out=tmp / f"test-{style}.h5", label="walk").path
    for walk in read_dataset(tests).motions:
        n = walk.n_frames
        frames = (n // 2, n)
        row: dict[str, object] = {"walk": walk.name, "frames": n, "missing": f"{frames[0]}:{frames[1]}"}
        for method in METHODS:
            r = reconstruct(model, walk, missing=["right-leg"], frames=frames, method=method)
            leg = [walk.channels.index(c) for c in r.missing]
            other = np.ones(walk.n_channels, dtype=bool)
            other[leg] = False
            same = np.array_equal(r.motion.values[:, other], walk.values[:, other])
            same = same and np.array_equal(r.motion.values[: frames[0]], walk.values[: frames[0]])
            untouched = untouched and same
            row[method] = (float(r.mean_rmse_deg), leg_error(walk, r.motion, frames))
        rows.append(row)
    gen = {label: generated(model, motions, label, tmp / f"{label}-{style}.bvh") for label in ("walk", "run")}
    return {
        "style": style, "train": [m.name for m in motions], "seconds": seconds, "rows": rows,
        "untouched": untouched, "floor_cm": gen["walk"]["floor_cm"], "generated": gen,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=TrainConfig().steps)
    parser.add_argument("--styles", nargs="+", default=list(STYLES), choices=STYLES)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's own choice)")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args()
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    threads = torch.get_num_threads()
    paths = sorted(BANDAI1.glob("*.bvh"))
    if len(paths) != 18:
        raise SystemExit(f"expected the 18 Bandai-Namco files in {BANDAI1}, found {len(paths)}")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        rt = round_trip(Path(tmp))
        folds = []
        for style in args.styles:
            folds.append(fold(style, args.steps, Path(tmp)))
            print(f"# {style}: trained in {folds[-1]['seconds']:.0f} s", flush=True)
        motions = training_data(args.styles[0], Path(tmp))
        raw = train(motions, TrainConfig(steps=args.steps))
        travel = {
            label: generated(raw, motions, label, Path(tmp) / f"{label}-raw.bvh", contacts=False)
            for label in ("walk", "run")
        }
    total = time.perf_counter() - start
    body = report(rt, folds, travel, args.steps, total, threads)
    print(body)
    if not args.no_write:
        update_section("bvh", body)
        print("wrote docs/benchmarks.md")


def report(
    rt: dict[str, object], folds: list[dict[str, object]], travel: dict[str, dict[str, object]], steps: int,
    total: float, threads: int,
) -> str:
    default = TrainConfig()
    what = "the default `TrainConfig()`" + ("" if steps == default.steps else f" with {steps} steps")
    rows = []
    wins = 0
    walks = 0
    for f in folds:
        for r in f["rows"]:  # type: ignore[union-attr]
            walks += 1
            lat, near = r["latent"], r["nearest"]
            wins += lat[0] < near[0] and lat[1] < near[1]
            rows.append(
                [f["style"], r["walk"], r["frames"], r["missing"]]
                + [f"{r[m][0]:.2f} / {r[m][1]:.0f}" for m in METHODS]
            )
    mean = {m: (np.mean([r[m][0] for f in folds for r in f["rows"]]), np.mean([r[m][1] for f in folds for r in f["rows"]]))
            for m in METHODS}  # fmt: skip
    rows.append(["mean", f"{walks} walks", "", ""] + [f"{mean[m][0]:.2f} / {mean[m][1]:.0f}" for m in METHODS])
    untouched = all(f["untouched"] for f in folds)
    gen_rows = []
    for f in folds:
        for label, g in f["generated"].items():  # type: ignore[union-attr]
            gen_rows.append([f["style"], label, g["frames"], f"{g['fps']:g}", "yes" if g["hierarchy"] else "NO",
                             f"{g['floor_cm']:.2f}", f"{g['below_mm']:.1f}", g["frames_below_5mm"]])  # fmt: skip
    for label, g in travel.items():
        gen_rows.append([f"{folds[0]['style']}, raw (`--contacts off`)", label, g["frames"], f"{g['fps']:g}",
                         "yes" if g["hierarchy"] else "NO", f"{g['floor_cm']:.2f}", f"{g['below_mm']:.1f}",
                         g["frames_below_5mm"]])  # fmt: skip
    worst = max(g["below_mm"] for f in folds for g in f["generated"].values())  # type: ignore[union-attr]
    times = ", ".join(f"{f['style']} {f['seconds']:.0f} s" for f in folds)
    moved = ", ".join(rt["moved"]) or "none"  # type: ignore[arg-type]
    parts = [
        "## BVH: Bandai-Namco walks and runs",
        f"`benchmarks/bvh.py`, {today()}, {machine()}, torch threads {threads}; whole run {total:.0f} s.",
        f"**Import.** `import-bvh` reads all {rt['walks']} walks and {rt['runs']} runs ({rt['frames']} frames, "
        f"three header variants, 30 fps from Frame Time) in {rt['seconds']:.1f} s; every leave-one-style-out "
        f"fold below trains on 10 walks and 5 runs of them. **Round trip** import -> `export-bvh` -> read, "
        f"every file: every joint from the hips down and every End Site within {rt['body_mm']:.1e} mm of the "
        f"source file's (target 1 mm). The ROOT `joint_Root`, a carrier without a bone, is left at rest by "
        f"the import's merge of the root chain; in the files where it moves ({moved}) it lies up to "
        f"{rt['carrier_mm'] / 1000:.2f} m from where the file had it (its travel is the hips' now). Imported "
        f"with `--keep-root-chain`, every joint including `joint_Root` is within {rt['whole_mm']:.1e} mm.",
        f"**A style never seen.** Each style held out in turn (the protocol fixed before any result: every "
        f"style once, nothing tuned here): {what} on the other five styles' 10 walks and 5 runs (training "
        f"time {times}); each held-out walk loses its right leg (`--missing right-leg`: 12 angles, 12 "
        f"position channels) in its second half. Each cell: RMS over the missing angles in degrees (a whole "
        f"turn counting as no difference) / mean distance of knee, ankle, toes and toe tip from the truth in mm.",
        table(["held-out style", "walk", "frames", "missing"] + [f"`{m}`" for m in METHODS], rows),
        f"`latent` (the default) is better than `nearest` on both figures for {wins} of {walks} walks "
        f"(mean {mean['latent'][0]:.2f} against {mean['nearest'][0]:.2f} degrees, {mean['latent'][1]:.0f} against "
        f"{mean['nearest'][1]:.0f} mm). Every other channel, and every frame before the gap, came back bit for "
        f"bit in every reconstruction: {'yes' if untouched else 'NO'}.",
        f"**Generation.** `generate --movement walk|run --out X.bvh` from each fold's model, read back from the "
        f"file; the floor is the lowest foot point (ankle, toes, toe tip: `feet(skeleton)`) of the training "
        f"motions; \"below\" is how far the generated motion's lowest foot point goes under it (negative: "
        f"it stays above). As `generate` writes it (root travel and contact correction on, the defaults); the "
        f"last rows are the raw model output of the first fold (`--contacts off`).",
        table(["model without", "movement", "frames", "fps", "source hierarchy", "floor (cm)",
               "lowest foot below the floor (mm)", "frames > 5 mm below"], gen_rows),  # fmt: skip
        f"Worst of the default models: {worst:.1f} mm below the floor (target: at most 5 mm).",
        ATTRIBUTION,
    ]
    return "\n\n".join(parts)


if __name__ == "__main__":
    main()
