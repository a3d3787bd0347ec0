"""Online reconstruction (issue 24): causal against offline accuracy, per-frame latency, whole-file throughput.

Accuracy: the CMU subject-35 protocol of ``cmu35_missing.py`` (the test
trial loses its first frame; in its second half the right leg or the upper
body is missing). The models are ``tune_latent.py``'s: for each validation
walk 35_31, 35_32, the protocol's model trained on the 30 fps trials except
that walk and the reported walks 35_28, 35_30, 35_34
(``cmu35_missing.REPORTED``). Each validation walk is filled by its own
model; the reported walks, which neither model saw and nothing here was
chosen on, by both. Offline: ``reconstruct`` (the ``latent`` method, its
defaults, no contacts post-process); online: ``reconstruct --online`` (each
frame from the frames up to it: ``mocapdmp.services.online.reconstruct_online``)
with the ``latent`` method's online form and the frame-wise forms beside it.

``--tune`` first searches the online form's settings on the validation
walks (35_31, 35_32, both parts), one coordinate at a time from the
defaults (as ``tune_latent.py`` does), and the ``anchor`` on the same walks
with the right leg missing in every frame (the case it is for); the table
lists every setting tried. ``LatentOnlineOptions``' defaults should be the
winners.

Timing (its own section, ``online-timing``): per-frame latency of
``Tracker.step`` (the model's channels) and of the ``stream`` command's
work per line (parse a text line, convert the frame, step, format; no
process start), median, 99th percentile and maximum, at 30 and 120 fps, on
35_01 repeated 20 times (at 120 fps: 7,160 frames; at 30 fps: every 4th
frame) with the right leg missing; and the whole command ``mocapdmp
reconstruct MODEL 35_01x20.amc --fps 120 --missing right-leg --online``
three times (wall and CPU seconds, against the file's 59.7 s of real time).
One BLAS thread, as the commands run. The machine is shared: the load
average is recorded beside every timing.

    python benchmarks/online.py [--steps N] [--tune] [--timing] [--cache DIR] [--no-write]

``--timing`` reruns only the timing section, on a model of the protocol's
architecture trained for ``--timing-steps`` steps (the per-frame work does
not depend on the weights). ``--cache DIR`` keeps the trained models there
between runs.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from _report import CMU35, ROOT, machine, table, today, update_section
from cmu35_missing import PARTS, PROTOCOL_CONFIG, REPORTED, test_sequence, train_model
from mocapdmp.core import resolve_channels
from mocapdmp.io import read_amc, read_asf, write_amc
from mocapdmp.models.online import LatentOnlineOptions, SkeletonTracker, Tracker
from mocapdmp.services.models import load_model, save_model
from mocapdmp.services.online import FrameReader, one_blas_thread, reconstruct_online, stream_channels
from mocapdmp.services.reconstruct import reconstruct

VALIDATION = ["35_31", "35_32"]
ONLINE_METHODS = ["latent", "dae", "nearest", "pca", "mean", "interp"]
GRIDS: dict[str, list[float]] = {
    "prior": [1.0, 3.0, 10.0, 30.0, 100.0],
    "harmonics": [0, 2, 4, 6],
    "residual_ridge": [0.1, 0.3, 1.0, 3.0],
    "rate_noise": [1.3e-4, 4e-4, 1.3e-3, 4e-3, 1.3e-2],
    "phase_noise": [2.5e-5, 2.5e-4, 2.5e-3],
    "phase_measurement": [1.3e-3, 5e-3, 2e-2],
    "window": [0.1, 0.2, 0.3],
}
ANCHORS = [0.0, 1.0, 3.0, 10.0, 30.0]
MAX_PASSES = 3
INTEGER = {"harmonics"}


def extend(name: str, grid: list[float], best: float) -> list[float]:
    """The grid with one more value beyond the edge where ``best`` sits (none below 0), as tune_latent.py extends."""
    values = sorted(grid)
    if best == values[-1]:
        return values + [best + 2 if name in INTEGER else best * 3.0]
    if best == values[0] and best > 0:
        return [max(0, best - 2) if name in INTEGER else best / 3.0] + values
    return values
REAL_FPS = 120.0


def models(skeleton, steps: int, cache: Path | None) -> dict[str, object]:  # type: ignore[no-untyped-def]
    """The validation models (tune_latent.py's), trained here (or read from ``cache``)."""
    out = {}
    for trial in VALIDATION:
        path = None if cache is None else cache / f"online-{trial}-{steps}.h5"
        if path is not None and path.exists():
            out[trial] = load_model(path)
            print(f"{trial}: model read from {path}", flush=True)
            continue
        test = CMU35 / "30fps" / f"{trial}.amc"
        model, n_train, secs = train_model(CMU35 / "30fps", test, skeleton, 30.0, steps, exclude=REPORTED)
        print(f"{trial}: model on {n_train} trials (not {', '.join(REPORTED)}) in {secs:.0f} s", flush=True)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            save_model(model, path, force=True)
        out[trial] = model
    return out


def cases(skeleton, trained) -> list[tuple[str, str, object, object, tuple[int, int], tuple[str, ...]]]:  # type: ignore[no-untyped-def]
    """(walk, model name, model, motion, frames, missing) of every protocol case: validation walks, then reported walks."""
    out = []
    for trial in VALIDATION + list(REPORTED):
        motion, frames = test_sequence(CMU35 / "30fps" / f"{trial}.amc", skeleton, 30.0)
        for name, model in trained.items():
            if trial in VALIDATION and name != trial:
                continue  # the other validation model saw this walk
            for part, bones in PARTS.items():
                out.append((trial, name, model, motion, frames, tuple(resolve_channels(bones, skeleton))))
    return out


def online_error(model, motion, frames, missing, method="latent", **options) -> float:  # type: ignore[no-untyped-def]
    r = reconstruct_online(model, motion, missing=missing, frames=frames, method=method,
                           options={k: str(v) for k, v in options.items()}, measure=False)  # fmt: skip
    return float(r.mean_rmse_deg)


def tuning_cases(skeleton, trained) -> list[tuple[str, object, object, tuple[int, int], tuple[str, ...]]]:  # type: ignore[no-untyped-def]
    """(label, model, motion, frames, missing) the search scores: the validation walks' protocol, and another rate and pace.

    Besides the validation walks (30 fps, each by the model that never saw
    it), the first validation model fills the right leg of the second half of
    the walk 35_01 at 120 fps and of the run 35_17 (30 fps): trials it trained
    on, there so that the settings also hold at another frame rate and at a
    run's pace. No reported walk is among them.
    """
    out = [(f"{t} {'leg' if len(miss) < 10 else 'body'}", m, mo, fr, miss)
           for t, _, m, mo, fr, miss in cases(skeleton, trained) if t in VALIDATION]  # fmt: skip
    leg = tuple(resolve_channels(PARTS["leg"], skeleton))
    model = trained[VALIDATION[0]]
    walk = read_amc(CMU35 / "35_01.amc", skeleton, fps=120, label="walk")
    run = read_amc(CMU35 / "30fps" / "35_17.amc", skeleton, fps=30, label="run")
    for name, motion in (("35_01 leg, 120 fps", walk), ("35_17 (run) leg", run)):
        out.append((name, model, motion, (motion.n_frames // 2, motion.n_frames), leg))
    return out


def tune(skeleton, trained) -> tuple[dict[str, object], str]:  # type: ignore[no-untyped-def]
    """Coordinate search of the online form's settings (:func:`tuning_cases`); the anchor on the leg missing throughout."""
    val = tuning_cases(skeleton, trained)
    cache: dict[tuple, np.ndarray] = {}

    def errors(setting: dict[str, object]) -> np.ndarray:
        key = tuple(sorted(setting.items()))
        if key not in cache:
            cache[key] = np.array([online_error(m, mo, fr, miss, **setting) for _, m, mo, fr, miss in val])
            print(f"  {setting}: {cache[key].round(3).tolist()} mean {cache[key].mean():.3f}", flush=True)
        return cache[key]

    defaults = {k: v for k, v in asdict(LatentOnlineOptions()).items() if k in GRIDS}
    current = dict(defaults)
    grids = {k: sorted(set(v) | {defaults[k]}) for k, v in GRIDS.items()}
    passes = 0
    for passes in range(1, MAX_PASSES + 1):
        changed = False
        for name in GRIDS:
            for _ in range(4):  # a best value at an edge of its grid that beats its neighbour: the grid grows past it
                scores = {v: errors({**current, name: v}).mean() for v in grids[name]}
                best = min(scores, key=lambda v: (round(scores[v], 6), v != current[name]))
                values = grids[name]
                inner = values[1] if best == values[0] else values[-2]
                wider = extend(name, values, best)
                if wider == values or scores[best] > scores[inner] - 1e-3 or (name == "window" and max(wider) > 0.5):
                    break
                grids[name] = wider
            if best != current[name]:
                current[name], changed = best, True
        if not changed:
            break
    rows = []
    for key, err in sorted(cache.items(), key=lambda kv: kv[1].mean()):
        s = dict(key)
        label = ", ".join(f"{k}={v:g}" for k, v in s.items())
        marks = (" (defaults)" if s == defaults else "") + (" (chosen)" if s == current else "")
        rows.append([label] + [f"{e:.2f}" for e in err] + [f"{err.mean():.3f}{marks}"])
    header = ["setting"] + [c[0] for c in val] + ["mean"]
    # the anchor: the right leg missing in every frame of each validation walk
    leg = tuple(resolve_channels(PARTS["leg"], skeleton))
    anchor_rows, anchor_scores = [], {}
    for a in ANCHORS:
        errs = [online_error(trained[t], test_sequence(CMU35 / "30fps" / f"{t}.amc", skeleton, 30.0)[0], None, leg,
                             **current, anchor=a) for t in VALIDATION]  # fmt: skip
        anchor_scores[a] = float(np.mean(errs))
        anchor_rows.append([f"{a:g}"] + [f"{e:.2f}" for e in errs] + [f"{anchor_scores[a]:.3f}"])
    best_anchor = min(anchor_scores, key=lambda a: round(anchor_scores[a], 6))
    same = current == defaults
    verdict = ("The defaults of `LatentOnlineOptions` are the chosen setting." if same else
               "The chosen setting differs from the defaults of `LatentOnlineOptions`: "
               + ", ".join(f"{k} {defaults[k]:g} -> {current[k]:g}" for k in current if current[k] != defaults[k]) + ".")  # fmt: skip
    tried = ", ".join(f"`{k}` (" + ", ".join(f"{v:g}" for v in g) + ")" for k, g in grids.items())
    text = "\n\n".join([
        "### Choosing the online form's settings (validation walks)",
        f"Coordinate search from the defaults over {tried}, {passes} pass(es) (a grid whose best value was at its edge "
        "was extended past it; `memory` stays 20 s: the trials are shorter than it, so they cannot tell), on the "
        "validation walks' protocol cases and, with the model without 35_31, the right leg of the second half of the "
        "walk 35_01 at 120 fps and of the run 35_17 (trials it trained on: there so that the settings hold at another "
        "rate and pace; on the validation walks alone the search took `prior` to 2700 and the phase noises to "
        "extremes that did worse on both). No reported walk is among them. RMS error in degrees, every setting tried, "
        "best first:",
        table(header, rows),
        verdict,
        "The `anchor` (the pull towards the encoder's reading where a missing channel has not been observed yet) "
        "on the same walks with the right leg missing in every frame, the chosen setting otherwise:",
        table(["anchor"] + [f"{t} leg, every frame" for t in VALIDATION] + ["mean"], anchor_rows),
        f"Best: {best_anchor:g} (the default is {LatentOnlineOptions().anchor:g}: "
        f"{'the best' if best_anchor == LatentOnlineOptions().anchor else 'NOT the best'}).",
    ])  # fmt: skip
    return {**current, "anchor_best": best_anchor}, text


def accuracy(skeleton, trained) -> tuple[str, list[str]]:  # type: ignore[no-untyped-def]
    rows, checks, ratios = [], [], {}
    for trial, name, model, motion, frames, missing in cases(skeleton, trained):
        part = "leg" if len(missing) < 10 else "body"
        t = time.perf_counter()
        off = float(reconstruct(model, motion, missing=missing, frames=frames, method="latent").mean_rmse_deg)
        t_off = time.perf_counter() - t
        t = time.perf_counter()
        on = {m: online_error(model, motion, frames, missing, method=m) for m in ONLINE_METHODS}
        t_on = time.perf_counter() - t
        ratio = on["latent"] / off
        ratios[(trial, name, part)] = ratio
        which = "validation" if trial in VALIDATION else "reported"
        rows.append([trial, which, f"without {name}", part, f"{off:.2f}", f"{on['latent']:.2f}", f"{ratio:.2f}"]
                    + [f"{on[m]:.2f}" for m in ONLINE_METHODS[1:]] + [f"{t_off:.1f} / {t_on:.1f}"])  # fmt: skip
        print(rows[-1], flush=True)
    for (trial, name, part), ratio in ratios.items():
        if part == "leg":
            checks.append(f"{trial} (model without {name}): {ratio:.2f}x ({'within' if ratio <= 1.2 else 'NOT within'} 1.2)")
    leg = [r for (t, n, p), r in ratios.items() if p == "leg"]
    header = ["walk", "set", "model", "missing", "offline latent", "online latent", "online / offline"] + \
             [f"online {m}" for m in ONLINE_METHODS[1:]] + ["seconds offline / online (all methods)"]  # fmt: skip
    text = "\n\n".join([
        table(header, rows),
        "Right leg, online against offline (done when within 20% on the held-out walks): " + "; ".join(checks)
        + f". Worst {max(leg):.2f}x, mean {np.mean(leg):.2f}x.",
    ])
    return text, checks


def big_file(skeleton, folder: Path) -> Path:  # type: ignore[no-untyped-def]
    """35_01 (120 fps) repeated 20 times: 7,160 frames."""
    walk = read_amc(CMU35 / "35_01.amc", skeleton, fps=120, label="walk")
    path = folder / "35_01x20.amc"
    write_amc(walk.replace(values=np.tile(walk.values, (20, 1)), name="35_01x20"), path)
    return path


def latencies(model, motion, fps: float, repeats: int = 1) -> dict[str, tuple[np.ndarray, np.ndarray]]:  # type: ignore[no-untyped-def]
    """Per-frame (wall, CPU) seconds of Tracker.step (model channels) and of the stream's work per line, right leg missing.

    Each of ``repeats`` passes runs a fresh tracker over the whole motion.
    CPU time is the process's own (``time.process_time``): what the frame
    cost with a core to itself; wall time adds any wait for a core.
    """
    leg = resolve_channels(PARTS["leg"], motion.skeleton)
    values = model.values_of(motion)
    mask = np.ones(values.shape, dtype=bool)
    mask[:, [model.channels.index(c) for c in leg if c in model.channels]] = False
    frames = np.where(mask, values, np.nan)
    channels = stream_channels(model)
    src = motion.select(channels).values.copy()
    src[:, [channels.index(c) for c in leg if c in channels]] = np.nan
    lines = [" ".join("nan" if not np.isfinite(v) else f"{v:.4f}" for v in row) for row in src]
    reader = FrameReader(channels, model.skeleton.channels)
    wall = {"step": [], "stream line": []}
    cpu = {"step": [], "stream line": []}
    clock, process = time.perf_counter, time.process_time
    with one_blas_thread():
        for _ in range(repeats):
            tracker = Tracker(model, label="walk", fps=fps)  # Tracker.step on the model's channels
            for f in frames:
                w, c = clock(), process()
                tracker.step(f)
                cpu["step"].append(process() - c)
                wall["step"].append(clock() - w)
            skel = SkeletonTracker(model, channels, label="walk", fps=fps)  # the stream: a text line in, a line out
            for t, line in enumerate(lines):
                w, c = clock(), process()
                values_, form = reader.parse(line, t + 1)
                reader.format(skel.step(values_), form)
                cpu["stream line"].append(process() - c)
                wall["stream line"].append(clock() - w)
    return {k: (np.array(wall[k]), np.array(cpu[k])) for k in wall}


def command_run(model_path: Path, amc: Path) -> dict[str, float]:
    """``mocapdmp reconstruct ... --online`` as a whole command: wall and CPU seconds, load before and after."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    env["PYTHONPATH"] = str(ROOT / "src")
    out = amc.with_name("35_01x20-online.amc")
    cmd = [sys.executable, "-c", "from mocapdmp.cli import main; main()", "reconstruct", str(model_path), str(amc),
           "--asf", str(CMU35 / "35.asf"), "--fps", "120", "--label", "walk", "--missing", "right-leg", "--online",
           "--out", str(out), "--force"]  # fmt: skip
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"reconstruct --online failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {"wall": wall, "cpu": cpu, "load_before": load, "load_after": os.getloadavg()[0]}


def timing(skeleton, model, model_note: str) -> str:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        amc = big_file(skeleton, folder)
        big = read_amc(amc, skeleton, fps=120, label="walk")
        rows, verdicts = [], []
        for fps, motion, repeats in ((30.0, big.replace(values=big.values[::4], fps=30.0), 4), (120.0, big, 1)):
            load = os.getloadavg()[0]
            times = latencies(model, motion, fps, repeats)
            for what, (wall, cpu) in times.items():
                ms, cms = wall * 1e3, cpu * 1e3
                p99 = float(np.percentile(ms, 99))
                rows.append([f"{fps:g}", what, str(ms.size), f"{np.median(ms):.2f}", f"{p99:.2f}", f"{ms.max():.1f}",
                             f"{np.median(cms):.2f}", f"{np.percentile(cms, 99):.2f}",
                             f"{load:.1f} / {os.getloadavg()[0]:.1f}"])  # fmt: skip
                if what == "step":
                    verdicts.append(f"{fps:g} fps: 99th percentile {p99:.2f} ms ({'within' if p99 <= 5 else 'NOT within'} "
                                    f"5 ms; {np.percentile(cms, 99):.2f} ms of CPU)")  # fmt: skip
            print(rows[-2:], flush=True)
        model_path = save_model(model, folder / "model.h5")
        runs = [command_run(model_path, amc) for _ in range(3)]
        n = big.n_frames
        real = n / REAL_FPS
        walls = [r["wall"] for r in runs]
        speed = real / statistics.median(walls)
        cmd_rows = [[i + 1, f"{r['wall']:.2f}", f"{r['cpu']:.2f}", f"{real / r['wall']:.1f}x",
                     f"{r['load_before']:.1f} / {r['load_after']:.1f}"] for i, r in enumerate(runs)]  # fmt: skip
    return "\n\n".join([
        "## Online reconstruction: latency and throughput (issue 24)",
        f"`benchmarks/online.py`, {today()}, {machine()}; whole timing run {time.perf_counter() - t0:.0f} s. "
        f"{model_note} The machine is shared with other sessions: the load average (1 minute) before / after each "
        "measurement says how busy it was (2 cores: a load above 2 means this process waited for a core).",
        "Per frame, right leg missing, 35_01 repeated 20 times (120 fps: 7,160 frames; 30 fps: every 4th frame, "
        "four passes of a fresh tracker), the `latent` method's online form, one BLAS thread. `step`: `Tracker.step` "
        "on the model's channels; `stream line`: what `mocapdmp stream` does per line, in process (parse a line of "
        "numbers, convert the frame, step, format the filled line). Milliseconds of wall time and of the process's "
        "CPU time (what the frame cost with a core to itself; the difference is time spent waiting for a core):",
        table(["fps", "what", "frames", "median", "99th percentile", "max", "CPU median", "CPU 99th percentile",
               "load before / after"], rows),  # fmt: skip
        "Latency (done when the 99th percentile step is at most 5 ms on 2 cores): " + "; ".join(verdicts) + ".",
        f"The whole command `mocapdmp reconstruct MODEL 35_01x20.amc --asf 35.asf --fps 120 --label walk --missing "
        f"right-leg --online --out OUT.amc --force` ({n:,} frames, {real:.1f} s of real time at 120 fps; start-up, "
        "reading the model and the file, filling, writing the AMC), three runs:",
        table(["run", "wall (s)", "CPU, user + system (s)", "faster than real time", "load before / after"], cmd_rows),
        f"Median {statistics.median(walls):.2f} s: {speed:.1f}x real time "
        f"({'at least' if speed >= 10 else 'NOT at least'} 10x, the issue's goal).",
    ])  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=PROTOCOL_CONFIG["steps"], help="training steps of the models")
    parser.add_argument("--tune", action="store_true", help="also search the online form's settings")
    parser.add_argument("--timing", action="store_true", help="only the timing section")
    parser.add_argument("--timing-steps", type=int, default=300, help="training steps of --timing's model")
    parser.add_argument("--cache", type=Path, default=None, help="keep the trained models in this folder")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    skeleton = read_asf(CMU35 / "35.asf")
    if args.timing:
        test = CMU35 / "30fps" / f"{VALIDATION[0]}.amc"
        model, n_train, secs = train_model(CMU35 / "30fps", test, skeleton, 30.0, args.timing_steps, exclude=REPORTED)
        note = (f"Model: the protocol's architecture ({PROTOCOL_CONFIG['model']}, 5 latent dimensions) trained for "
                f"{args.timing_steps} steps on {n_train} trials (timing only: a frame's work does not depend on the weights).")  # fmt: skip
        body = timing(skeleton, model, note)
        print(body)
        if not args.no_write:
            print(f"wrote {update_section('online-timing', body)}")
        return
    trained = models(skeleton, args.steps, args.cache)
    parts = [
        "## Online reconstruction: causal against offline (issue 24)",
        f"`benchmarks/online.py`, {today()}, {machine()}; load average {load0:.1f} at the start; {args.steps} "
        "training steps.",
        "The CMU subject-35 protocol (right leg: 7 channels, upper body: 30, missing in the second half of the test "
        f"trial, RMS error in degrees over them). Models: {', '.join(f'`without {t}`' for t in VALIDATION)}, each "
        f"trained on the 30 fps trials except that walk and the reported walks {', '.join(REPORTED)} "
        "(`tune_latent.py`'s). Each validation walk is filled by the model that never saw it; the reported walks, "
        "which neither model saw and on which nothing here was chosen, by both. `offline latent`: `reconstruct` with "
        "its defaults (contacts off); `online`: `reconstruct --online`, each output frame from the input frames up to "
        "it; the frame-wise online forms beside it (`interp` online holds the last observed value).",
    ]
    tuned_text = ""
    if args.tune:
        _, tuned_text = tune(skeleton, trained)
    acc, _ = accuracy(skeleton, trained)
    parts.append(acc)
    if tuned_text:
        parts.append(tuned_text)
    parts.append("The online form's settings are `LatentOnlineOptions`' defaults"
                 + (", chosen on the validation walks by the search above." if tuned_text else
                    " (`python benchmarks/online.py --tune` searches them on the validation walks)."))  # fmt: skip
    body = "\n\n".join(parts) + f"\n\nWhole run {time.perf_counter() - t0:.0f} s."
    print(body)
    model = trained[VALIDATION[0]]
    timed = timing(skeleton, model, f"Model: `without {VALIDATION[0]}` of the section above.")
    print(timed)
    if not args.no_write:
        print(f"wrote {update_section('online', body)}")
        print(f"wrote {update_section('online-timing', timed)}")


if __name__ == "__main__":
    main()
