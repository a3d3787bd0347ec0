"""Generalisation benchmark (issue 12): reproduce, continue and vary trials the model never saw.

Held-out folds over the 31 shared trials of CMU subject 35 at 30 fps (22 walks,
9 runs): in fold k the i-th walk (by number) and the j-th run with i, j = k
(mod 9) are unseen; the fold's model is trained with default settings
(``train``: AE-DMP, ``--dmp auto``) on the other 27-29 trials, walk and run
labels. Every trial is unseen in exactly one fold. The split, the metric and
every default were fixed by the research for issue 12 on its tuning trials
(every other trial of each label); nothing here is tuned, and the REPORT
columns are the other half, never used for a choice.

Rows (mean over the channels of the per-channel RMSE in degrees, over all T
frames for a free rollout and over frames K..T-1 for prediction; ratio = the
label's mean RMSE / the floor's):

* floor: the label's training trials of the fold, time-normalised to the
  unseen trial's length and averaged (the mean demonstration);
* nearest demonstration: the training trial (time-normalised) closest to the
  whole unseen trial (an oracle), and the closest on the first K frames;
* today: the same network with the discrete DMP of the movement (what
  ``train`` fitted before ``--dmp auto``), ``evaluate --goal own`` (the goal
  from the unseen trial's last frame, as issue 12 measured) and ``--goal
  stored``; and today's ``--rhythmic`` DMP (every demonstration at phase 0);
* each part of the default: the phase-aligned rhythmic DMP started at phase
  0, the cadence scaled by the trial's length, and the default (the phase of
  the first pose on the decoded limit cycle, the label's period);
* prediction from K = 10 and 30 frames: today's ``reconstruct --method
  latent`` with every channel missing from K on, the phase fitted to the K
  frames, and the default (phase, then the anchor's posterior);
* sampling: 40 variants per fold and label, plain Gaussian draws and the
  default (rejection outside the ASF joint limits widened by the training
  data's own excess).

    python benchmarks/generalise.py [--quick] [--folds 0,1,2] [--steps N] [--workers N] [--sweep FILE.h5] [--no-write]

``--quick``: folds 0-2, 500 training steps (a check that it runs; its numbers
are not the section's). Run the full mode under ``nice`` on a shared machine.
Each fold is a cell of the sweep service (:func:`mocapdmp.services.sweep.run_cells`):
``--workers N`` runs N folds at a time, and with ``--sweep FILE.h5`` every
fold is kept as it finishes, so that an interrupted run picks up where it
stopped.
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from pathlib import Path

import numpy as np

from _report import CMU35, machine, table, today, update_section
from mocapdmp.core import resample_values
from mocapdmp.core.skeleton import is_rotation
from mocapdmp.dmp import RhythmicDMP
from mocapdmp.io import read_amc, read_asf
from mocapdmp.models import TrainConfig, prepare
from mocapdmp.models.evaluation import encode_state, reproduce
from mocapdmp.models.generation import generate_values
from mocapdmp.models.inference import phase_of, predict, sample
from mocapdmp.models.movements import Movement, MovementSet
from mocapdmp.models.data import model_values
from mocapdmp.models.periodic import fit_dmp, joint_limits, limit_excess, make_dmp
from mocapdmp.services import train
from mocapdmp.services.reconstruct import reconstruct
from mocapdmp.services.sweep import Cell, SweepEvent, run_cells

WALKS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 28, 30, 31, 32, 33, 34]
RUNS = [17, 19, 20, 21, 22, 23, 24, 25, 26]
N_FOLDS = 9
REPORT = set(WALKS[1::2]) | set(RUNS[1::2])  # the research's report half (its choices used the other half)
KS = (10, 30)
N_SAMPLES = 40
WINDOW = 60  # frames compared when measuring how far a sample is from a demonstration


def label_of(n: int) -> str:
    return "walk" if n in WALKS else "run"


def fold_of(n: int) -> int:
    return (WALKS.index(n) if n in WALKS else RUNS.index(n)) % N_FOLDS


def rmse(truth: np.ndarray, pred: np.ndarray) -> float:
    return float(np.sqrt(np.mean((truth - pred) ** 2, axis=0)).mean())


def aligned_distance(a: np.ndarray, b: np.ndarray) -> float:
    """RMS distance of ``a``'s first WINDOW frames to the best-aligned WINDOW frames of ``b``."""
    n = min(WINDOW, len(a), len(b))
    return min(float(np.sqrt(np.mean((a[:n] - b[k : k + n]) ** 2))) for k in range(len(b) - n + 1))


def discrete_copy(model, data):
    """The same network with each movement's discrete DMP, as ``train`` fitted it before ``--dmp auto``."""
    today_model = copy.copy(model)
    today_model.movements = MovementSet()
    for lab in data.labels:
        dmp = fit_dmp(model.config, lab, model.encode, None)
        learned = getattr(model, "layer_params", {}).get(f"{lab.label}.w")
        if learned is not None and learned.shape == dmp.weights_.shape:
            dmp.weights_ = learned
        today_model.movements[lab.label] = Movement(label=lab.label, dmp=dmp, fill=lab.fill, names=lab.names)
    return today_model


def phase0_rhythmic_copy(model, data):
    """The same network with today's ``--rhythmic`` DMP: resampled demonstrations, all taken to start at phase 0."""
    out = copy.copy(model)
    out.movements = MovementSet(model.movements)
    for lab in data.labels:
        dmp = make_dmp(model.config, True)
        assert isinstance(dmp, RhythmicDMP)
        dmp.fit_demos(model.encode(lab.demos), lab.dt)
        out.movements[lab.label] = Movement(label=lab.label, dmp=dmp, fill=lab.fill, names=lab.names)
    return out


def run_fold(k: int, motions: dict[int, object], steps: int, scores: dict, sampling: dict) -> None:
    held = [n for n in WALKS + RUNS if fold_of(n) == k]
    seen = [n for n in WALKS + RUNS if n not in held]
    config = TrainConfig(steps=steps)
    model = train([motions[n] for n in seen], config)
    data = prepare([motions[n] for n in seen], config)
    rot = np.array([is_rotation(c) for c in model.channels])
    today_model = discrete_copy(model, data)
    rhythmic0 = phase0_rhythmic_copy(model, data)
    values = {n: model_values(motions[n], model.channels)[:, rot] for n in WALKS + RUNS}
    for n in held:
        lab = label_of(n)
        truth_all = model_values(motions[n], model.channels)
        truth = truth_all[:, rot]
        T = len(truth)
        train_vals = [values[m] for m in seen if label_of(m) == lab]
        normalised = [resample_values(v, T) for v in train_vals]
        floor = np.mean(normalised, axis=0)
        row = scores.setdefault(n, {})
        row["floor"] = rmse(truth, floor)
        row["nn"] = min(rmse(truth, c) for c in normalised)
        row["today-own"] = rmse(truth, reproduce(today_model, motions[n], goal="own").generated[:, rot])
        row["today-stored"] = rmse(truth, reproduce(today_model, motions[n], goal="stored").generated[:, rot])
        mv = model.movement(lab)
        z, z0, zd0, _ = encode_state(model, truth_all, mv.dt)
        row["today-rhythmic"] = rmse(truth, generate_values(rhythmic0, lab, frames=T, start=(z0, zd0))[:, rot])
        row["phase0"] = rmse(truth, generate_values(model, lab, frames=T, start=(z0, zd0), phase=0.0)[:, rot])
        phase = phase_of(model, truth_all[0], lab)
        scale = T / mv.dmp.n_frames_  # a cadence scaled by the trial's length, as time normalisation would
        row["length-cadence"] = rmse(
            truth, generate_values(model, lab, frames=T, start=(z0, zd0), phase=phase, tau=scale)[:, rot]
        )
        row["default"] = rmse(truth, reproduce(model, motions[n]).generated[:, rot])
        for K in KS:
            row[f"floor{K}"] = rmse(truth[K:], floor[K:])
            row[f"nn{K}"] = rmse(truth[K:], min(normalised, key=lambda c: rmse(truth[:K], c[:K]))[K:])
            row[f"phase{K}"] = rmse(truth[K:], predict(model, truth_all[:K], lab, T, anchor=False)[K:, rot])
            row[f"predict{K}"] = rmse(truth[K:], reproduce(model, motions[n], observe=K).generated[K:, rot])
            row[f"frames{K}"] = rmse(truth[K:], reproduce(model, motions[n], observe=K, tempo_from="frames").generated[K:, rot])
            latent = reconstruct(today_model, motions[n], missing=list(model.channels), frames=f"{K}:", method="latent")
            row[f"latent{K}"] = rmse(truth[K:], model_values(latent.motion, model.channels)[K:, rot])
    # sampling: every label of the fold
    low, high = joint_limits(model.channels, model.skeleton)
    for lab in ("walk", "run"):
        demos = [model_values(motions[m], model.channels) for m in seen if label_of(m) == lab]
        data_excess = limit_excess(np.concatenate(demos), low, high)
        demo_nn = [min(aligned_distance(d, o) for j, o in enumerate(demos) if j != i) for i, d in enumerate(demos)]
        for kind, limits in (("plain", False), ("within", True)):
            drawn = sample(model, lab, N_SAMPLES, np.random.default_rng(k), limits=limits)
            beyond = max(float((limit_excess(v, low, high) - data_excess).max()) for v in drawn.values)
            entry = sampling.setdefault((lab, kind), {"folds": 0, "beyond": [], "rejected": 0, "shrunk": 0, "nn": [], "demo_nn": []})
            entry["folds"] += 1
            entry["beyond"].append(max(beyond, 0.0))
            entry["rejected"] += drawn.rejected
            entry["shrunk"] += drawn.shrunk
            entry["nn"] += [min(aligned_distance(v, d) for d in demos) for v in drawn.values]
            entry["demo_nn"] += demo_nn


SAMPLING_KEYS = ("folds", "beyond", "rejected", "shrunk", "nn", "demo_nn")


def fold_cell(shared: tuple[dict[int, object], int], cell) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """Fold ``cell.fold`` as a cell of the sweep service: every number :func:`run_fold` measures, by name.

    ``TRIAL/ROW`` for the unseen trials' scores, ``sampling/LABEL/KIND/KEY[/i]`` for the sampling statistics
    (lists numbered), so that the folds can run in any process and come back as one sweep file's rows.
    """
    motions, steps = shared
    scores: dict[int, dict[str, float]] = {}
    sampling: dict = {}
    run_fold(cell.fold, motions, steps, scores, sampling)
    out = {f"{n}/{key}": v for n, row in scores.items() for key, v in row.items()}
    for (lab, kind), entry in sampling.items():
        for key in SAMPLING_KEYS:
            value = entry[key]
            if isinstance(value, list):
                out.update({f"sampling/{lab}/{kind}/{key}/{i}": float(x) for i, x in enumerate(value)})
            else:
                out[f"sampling/{lab}/{kind}/{key}"] = float(value)
    return out


def merge_fold(metrics: dict[str, float], scores: dict, sampling: dict) -> None:
    """Add one fold's cell (:func:`fold_cell`) to the scores and sampling statistics of every fold."""
    lists: dict[tuple[str, str, str], list[tuple[int, float]]] = {}
    for name, value in metrics.items():
        parts = name.split("/")
        if parts[0] != "sampling":
            scores.setdefault(int(parts[0]), {})[parts[1]] = value
            continue
        lab, kind, key = parts[1:4]
        entry = sampling.setdefault((lab, kind), {"folds": 0, "beyond": [], "rejected": 0, "shrunk": 0, "nn": [], "demo_nn": []})
        if len(parts) == 5:
            lists.setdefault((lab, kind, key), []).append((int(parts[4]), value))
        else:
            entry[key] += int(value) if key in ("folds", "rejected", "shrunk") else value
    for (lab, kind, key), items in lists.items():
        sampling[(lab, kind)][key] += [v for _, v in sorted(items)]


ROWS = (
    ("floor", "mean demonstration (floor)"),
    ("nn", "nearest demonstration (oracle: closest to the whole unseen trial)"),
    ("today-own", "today: discrete DMP, `evaluate --goal own` (goal from the unseen trial's last frame)"),
    ("today-stored", "today: discrete DMP, `--goal stored` (first state only)"),
    ("today-rhythmic", "today: `--rhythmic` (resampled demonstrations, all at phase 0), started at phase 0"),
    ("phase0", "phase-aligned rhythmic DMP, started at phase 0"),
    ("length-cadence", "phase-aligned, phase of the first pose, cadence scaled by the trial's length"),
    ("default", "**default** (`--dmp auto`): phase-aligned, phase of the first pose, the label's period"),
)


def predict_rows(K: int) -> tuple[tuple[str, str], ...]:
    return (
        (f"floor{K}", f"K = {K}: mean demonstration (floor), frames {K}..T-1"),
        (f"nn{K}", f"K = {K}: nearest demonstration on the first {K} frames"),
        (f"latent{K}", f"K = {K}: today's `reconstruct --method latent`, every channel missing from frame {K}"),
        (f"phase{K}", f"K = {K}: phase fitted to the {K} frames"),
        (f"predict{K}", f"K = {K}: **default** `evaluate --observe {K}` (phase, then the anchor's posterior)"),
        (f"frames{K}", f"K = {K}: the same with the period fitted to the {K} frames too (`--tempo-from frames`)"),
    )


def summarise(scores: dict, key: str, floor_key: str, subset) -> str:
    cells = []
    for lab in ("walk", "run"):
        trials = [n for n in scores if label_of(n) == lab and subset(n)]
        if not trials:
            cells.append("-")
            continue
        mean = float(np.mean([scores[n][key] for n in trials]))
        floor = float(np.mean([scores[n][floor_key] for n in trials]))
        cells.append(f"{mean:.2f} ({mean / floor:.2f})")
    return cells


def ratio(scores: dict, key: str, floor_key: str, lab: str) -> float:
    trials = [n for n in scores if label_of(n) == lab]
    return float(np.mean([scores[n][key] for n in trials]) / np.mean([scores[n][floor_key] for n in trials]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="folds 0-2 and 500 steps: a check that it runs")
    parser.add_argument("--folds", default=None, help="comma-separated folds (default: all 9; --quick: 0,1,2)")
    parser.add_argument("--steps", type=int, default=None, help="training steps (default: train's; --quick: 500)")
    parser.add_argument("--workers", type=int, default=1, help="folds at a time (the sweep service's local engine; "
                        "0: in this process)")
    parser.add_argument("--engine", default="local", help="local or ray (the sweep service's engines)")
    parser.add_argument("--sweep", type=Path, default=None, metavar="FILE.h5",
                        help="keep each fold in this sweep file as it finishes; a rerun reuses them")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    folds = [int(f) for f in args.folds.split(",")] if args.folds else (list(range(3)) if args.quick else list(range(N_FOLDS)))
    steps = args.steps or (500 if args.quick else TrainConfig().steps)
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    sk = read_asf(CMU35 / "35.asf")
    motions = {n: read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label=label_of(n)) for n in WALKS + RUNS}
    scores: dict[int, dict[str, float]] = {}
    sampling: dict = {}

    def report(event: SweepEvent) -> None:
        if event.row is not None:
            print(f"fold {event.row.fold}: {event.row.seconds:.0f} s{' ' + event.row.error if event.row.error else ''}",
                  flush=True)  # fmt: skip

    cells = [Cell(params={}, fold=k, seed=0) for k in folds]
    protocol = {"kind": "benchmarks/generalise.py", "steps": steps, "trials": WALKS + RUNS, "folds": N_FOLDS}
    result = run_cells(cells, fold_cell, (motions, steps), engine=args.engine, workers=args.workers, out=args.sweep,
                       protocol=protocol, same=("kind", "steps", "trials", "folds"), progress=report)  # fmt: skip
    failed = [r for r in result.rows if not r.ok]
    if failed:
        raise SystemExit(f"fold {failed[0].fold} failed: {failed[0].error}")
    for r in sorted(result.rows, key=lambda r: r.fold):
        merge_fold(r.metrics, scores, sampling)
    fold_seconds = [r.seconds for r in result.rows]
    load1 = os.getloadavg()[0]
    seconds = time.perf_counter() - t0

    header = ["", "walk, all unseen", "run, all unseen", "walk, report half", "run, report half"]
    rows = []
    for key, text in ROWS:
        rows.append([text, *summarise(scores, key, "floor", lambda n: True), *summarise(scores, key, "floor", REPORT.__contains__)])
    for K in KS:
        for key, text in predict_rows(K):
            rows.append([text, *summarise(scores, key, f"floor{K}", lambda n: True),
                         *summarise(scores, key, f"floor{K}", REPORT.__contains__)])  # fmt: skip
    per_trial_free = {lab: sum(scores[n]["default"] <= 0.8 * scores[n]["floor"] for n in scores if label_of(n) == lab)
                      for lab in ("walk", "run")}  # fmt: skip
    per_trial_k10 = sum(scores[n]["predict10"] < scores[n]["floor10"] for n in scores)
    n_walk = sum(label_of(n) == "walk" for n in scores)
    n_run = len(scores) - n_walk
    s_rows = []
    for (lab, kind), e in sorted(sampling.items(), key=lambda kv: (kv[0][0] != "walk", kv[0][1] != "plain")):
        beyond = np.array(e["beyond"])
        s_rows.append([
            lab, "plain Gaussian" if kind == "plain" else "**default**: within the limits", f"{int((beyond > 1e-9).sum())}/{e['folds']}",
            f"{beyond.max():.2f}", "-" if kind == "plain" else f"{e['rejected']} of {e['rejected'] + N_SAMPLES * e['folds']}",
            "-" if kind == "plain" else str(e["shrunk"]), f"{np.mean(e['nn']):.2f}", f"{np.mean(e['demo_nn']):.2f}",
            f"{np.min(e['nn']):.2f}",
        ])  # fmt: skip
    walk_ok = ratio(scores, "default", "floor", "walk") <= 0.8
    run_ok = ratio(scores, "default", "floor", "run") <= 0.8
    k10_ok = all(ratio(scores, "predict10", "floor10", lab) < 1.0 for lab in ("walk", "run"))
    within = [e for (lab, kind), e in sampling.items() if kind == "within"]
    samples_ok = all(max(e["beyond"]) <= 1e-9 for e in within)
    verdict = (
        f"Issue 12's targets on these folds: free rollout walk {ratio(scores, 'default', 'floor', 'walk'):.2f} and run "
        f"{ratio(scores, 'default', 'floor', 'run'):.2f} of the floor ({'met' if walk_ok and run_ok else 'NOT met'}: <= 0.8); "
        f"K = 10 prediction walk {ratio(scores, 'predict10', 'floor10', 'walk'):.2f}, run "
        f"{ratio(scores, 'predict10', 'floor10', 'run'):.2f} ({'beats' if k10_ok else 'does NOT beat'} the floor); "
        f"samples {'never' if samples_ok else 'DO'} leave the joint limits by more than the training data. "
        f"Per trial: {per_trial_free['walk']}/{n_walk} walks and {per_trial_free['run']}/{n_run} runs at or below 0.8 of "
        f"their floor; K = 10 beats the floor on {per_trial_k10}/{len(scores)} trials."
    )
    full = folds == list(range(N_FOLDS)) and steps == TrainConfig().steps
    mode = "quick check, not the reference numbers" if args.quick else ("full run" if full else "partial run")
    body = f"""## Generalisation: unseen trials (issue 12)

`benchmarks/generalise.py` ({mode}): folds {",".join(map(str, folds))} of 9 over the 31 shared trials of CMU
subject 35 at 30 fps (22 walks, 9 runs; in fold k the walks and runs whose index is k mod 9 are unseen,
every trial is unseen exactly once over the 9 folds), one model per fold trained with default settings
(`train`, {steps} steps) on the other trials. Each cell: mean over the unseen trials of the mean per-channel
RMSE (degrees) and, in brackets, its ratio to the floor's. The defaults were chosen by the research on the
other half of the trials (its tuning half); the report half was never used for a choice.

{table(header, rows)}

{verdict}

Sampling ({N_SAMPLES} variants per fold and label, `Model.sample`; a channel is "beyond" where a sample leaves the
ASF `limits` by more than the fold's training trials of the label do; distances over {WINDOW} frames, best
alignment):

{table(["label", "sampling", "folds with a channel beyond", "worst beyond (deg)", "draws rejected", "pulled to the mean",
        "sample to nearest demonstration (deg)", "demonstration to nearest other", "closest sample"], s_rows)}

Machine: {machine()}; {today()}; {seconds / 60:.1f} min in all ({min(fold_seconds):.0f}-{max(fold_seconds):.0f} s
per fold: training and evaluation; the folds ran as cells of the sweep service, {result.engine}); load average
{load0:.1f} at the start, {load1:.1f} at the end (a shared machine).
"""
    print(body)
    if not args.no_write:
        print(f"wrote {update_section('generalise', body)}")


if __name__ == "__main__":
    main()
