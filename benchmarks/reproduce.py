"""Reproduce the research's experiments on CMU subject 35 and write docs/reproduction.md.

Every experiment of the thesis this project starts from, rerun with
mocapdmp on ../shared/data/cmu35 (35_01 at 120 fps unless said; latent 5;
40 bases), with a plain verdict per claim. Every number in the report comes
from the run that writes it.

    python benchmarks/reproduce.py [--quick] [--out DIR]

``--quick`` (what the tests run) uses few training steps: its verdicts are
about the code path, not the science.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import CMU35, ROOT, machine, table, today  # noqa: E402
from mocapdmp.core import resample_values, resolve_channels  # noqa: E402
from mocapdmp.dmp import DiscreteDMP  # noqa: E402
from mocapdmp.io import read_amc, read_asf  # noqa: E402
from mocapdmp.models import TrainConfig  # noqa: E402
from mocapdmp.models.data import model_values  # noqa: E402
from mocapdmp.models.generation import blend, solve_goal  # noqa: E402
from mocapdmp.services import evaluate, train  # noqa: E402
from mocapdmp.services.figures import PlotRequest, plot_to_file, render_to_file  # noqa: E402
from mocapdmp.services.reconstruct import reconstruct  # noqa: E402

SEED = 0
DEPTHS = [(50, 5), (36, 5), (36, 20, 5), (60, 42, 25, 5), (60, 42, 36, 20, 12, 5)]
WALKS_8 = [2, 3, 4, 5, 6, 7, 8, 9]
RUNS_8 = [17, 19, 20, 21, 22, 23, 24, 25]


class Report:
    def __init__(self, out: Path, quick: bool) -> None:
        self.out, self.quick = out, quick
        self.parts: list[str] = []
        self.verdicts: list[tuple[str, str, str]] = []
        (out / "reproduction").mkdir(parents=True, exist_ok=True)

    def section(self, title: str, *blocks: str) -> None:
        self.parts.append("\n\n".join([f"## {title}", *blocks]))

    def verdict(self, claim: str, verdict: str, evidence: str) -> str:
        self.verdicts.append((claim, verdict, evidence))
        return f"**Verdict: {verdict}.** {evidence}"

    def figure(self, kind: str, model, motions, name: str, **kw) -> str:  # type: ignore[no-untyped-def]
        path = self.out / "reproduction" / f"{name}.png"
        plot_to_file(kind, PlotRequest(model=model, model_name=name, motions=tuple(motions), **kw), path, force=True)
        return f"![{name}](reproduction/{path.name})"


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def per_channel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean((a - b) ** 2, axis=0))


def timed(motions, **kw):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    model = train(motions, TrainConfig(seed=SEED, **kw))
    return model, time.perf_counter() - t


def recon_rmse(model, motion) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    m = motion.resample(fps=model.movement(model.label_for(motion)).fps) if motion.fps != model.fps else motion
    v = model_values(m, model.channels)
    e = per_channel(model.autoencode(v), v)
    return float(e.mean()), float(e.max())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="few training steps (minutes, for the tests)")
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="folder for reproduction.md and its figures")
    args = p.parse_args()
    steps = 60 if args.quick else 3000
    t_start = time.perf_counter()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    R = Report(out, args.quick)
    sk = read_asf(CMU35 / "35.asf")
    walk = read_amc(CMU35 / "35_01.amc", sk, fps=120, label="walk")

    def trial(n: int, label: str):  # type: ignore[no-untyped-def]
        return read_amc(CMU35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30, label=label)

    # 1. depth --------------------------------------------------------------------
    rows, depth = [], {}
    for layers in DEPTHS:
        model, secs = timed([walk], model="ae", layers=layers, steps=steps)
        mean, worst = recon_rmse(model, walk)
        depth[layers] = (mean, secs)
        rows.append([",".join(map(str, layers)), f"{mean:.3f}", f"{worst:.2f}", f"{secs:.1f}"])
    best = min(depth, key=lambda k: depth[k][0])
    deepest = DEPTHS[-1]
    claim_ok = best == (60, 42, 25, 5)
    deep_worse = depth[deepest][0] > depth[(60, 42, 25, 5)][0] and depth[deepest][1] > depth[(60, 42, 25, 5)][1]
    R.section(
        "1. Autoencoder depth",
        f"The autoencoder alone (`ae`), trained {steps} Adam steps on 35_01 (358 frames, 50 channels); "
        "reconstruction RMSE per channel, mean and max over channels, in degrees.",
        table(["layers", "mean RMSE", "max RMSE", "train (s)"], rows),
        R.verdict(
            "[60,42,25,5] is the best depth; the deepest is slower and worse",
            ("confirmed" if claim_ok and deep_worse else "changed"),
            f"best here: [{','.join(map(str, best))}] at {depth[best][0]:.3f} degrees; [60,42,25,5] "
            f"{depth[(60, 42, 25, 5)][0]:.3f} in {depth[(60, 42, 25, 5)][1]:.1f} s; the deepest "
            f"{depth[deepest][0]:.3f} in {depth[deepest][1]:.1f} s.",
        ),
    )

    # 2. full vs resampled -------------------------------------------------------
    rows = []
    res = {}
    for layers in [(36, 20, 5), (60, 42, 25, 5)]:
        for frames in (None, 100):
            model, secs = timed([walk], model="ae", layers=layers, steps=steps, resample=frames)
            mean, _ = recon_rmse(model, walk)
            roll, _ = timed([walk], model="aedmp", layers=layers, steps=steps, resample=frames)
            r = evaluate(roll, [walk]).mean_rmse_deg
            res[(layers, frames)] = (mean, r)
            rows.append([",".join(map(str, layers)), frames or 358, f"{mean:.3f}", f"{r:.3f}", f"{secs:.1f}"])
    better_100 = all(res[(lay, 100)][1] < res[(lay, None)][1] for lay in [(36, 20, 5), (60, 42, 25, 5)])
    R.section(
        "2. Full 358 frames against resampled to 100",
        "Reconstruction of the `ae` and the free-rollout RMSE of an `aedmp` with the same layers (degrees); "
        "100 frames cover the same 3 s at 33 fps.",
        table(["layers", "frames", "ae reconstruction", "aedmp rollout", "ae train (s)"], rows),
        R.verdict(
            "resampling to 100 frames makes the DMP's job easier",
            "confirmed" if better_100 else "changed",
            "rollout RMSE at 100 frames against 358: "
            + "; ".join(f"[{','.join(map(str, lay))}] {res[(lay, 100)][1]:.3f} vs {res[(lay, None)][1]:.3f}"
                        for lay in [(36, 20, 5), (60, 42, 25, 5)]),  # fmt: skip
        ),
    )

    # 3. denoising cost ------------------------------------------------------------
    clean, _ = timed([walk], model="ae", steps=steps)
    noisy, _ = timed([walk], model="ae", steps=steps, noise="masking", noise_level=0.05, noise_input="research")
    c, n = recon_rmse(clean, walk)[0], recon_rmse(noisy, walk)[0]
    R.section(
        "3. The reconstruction cost of denoising",
        f"[60,42,25,5] `ae` on 35_01, {steps} steps, without and with masking noise 0.05 (the research's form: "
        "inputs zeroed, first-layer weights scaled by 0.95 at test time).",
        table(["training", "clean reconstruction RMSE"], [["no noise", f"{c:.3f}"], ["masking 0.05", f"{n:.3f}"]]),
        R.verdict(
            "denoising costs some clean reconstruction accuracy",
            "confirmed" if n > c else "contradicted",
            f"{n:.3f} degrees with noise against {c:.3f} without ({(n / c - 1) * 100:+.0f}%).",
        ),
    )

    # 4. basic DMP -------------------------------------------------------------------
    y = model_values(walk, clean.channels)
    rows, dmp40 = [], {}
    for n_b in [4, 10, 20, 40, 100, 200]:
        row = [n_b]
        for fit in ("ridge", "lwr", "rollout"):
            d = DiscreteDMP(n_bases=n_b, fit=fit).fit_demos(y, 1 / 120)
            e = float(per_channel(d.rollout(), y).mean())
            row.append(f"{e:.3f}")
            if n_b == 40:
                dmp40[fit] = e
        rows.append(row)
    R.section(
        "4. The per-joint Basic DMP",
        "One DMP per channel on 35_01 (358 frames), free rollout from the first position and velocity; "
        "mean per-channel RMSE in degrees. The research used fewer samples than bases and LWR.",
        table(["bases", "ridge", "LWR", "rollout (default)"], rows),
        R.verdict(
            "the Basic DMP is not working and needs more bases than samples",
            "contradicted" if dmp40["rollout"] < 1.0 else "confirmed",
            f"with 40 bases (far fewer than the 358 samples) it reproduces the walk to {dmp40['rollout']:.2f} degrees "
            f"(ridge {dmp40['ridge']:.2f}, LWR {dmp40['lwr']:.2f})"
            + ("; the conclusion came from the implementation." if dmp40["rollout"] < 1.0 else "."),
        ),
    )

    # 5. observer vs integrated ----------------------------------------------------------
    rows, integ = [], {}
    for layers in [(36, 20, 5), (60, 42, 25, 5)]:
        for noise in (None, "masking"):
            for kind in ("aedmp-observer", "aedmp"):
                model, secs = timed([walk], model=kind, layers=layers, steps=steps, noise=noise,
                                    noise_input="research" if noise else "indicator")  # fmt: skip
                e = evaluate(model, [walk]).mean_rmse_deg
                integ[(layers, noise, kind)] = e
                rows.append([kind, ",".join(map(str, layers)), noise or "-", f"{e:.3f}", f"{secs:.1f}"])
                if layers == (60, 42, 25, 5) and noise == "masking" and kind == "aedmp":
                    dae_model = model
    wins = sum(integ[(lay, nz, "aedmp")] < integ[(lay, nz, "aedmp-observer")]
               for lay in [(36, 20, 5), (60, 42, 25, 5)] for nz in (None, "masking"))  # fmt: skip
    worst_obs = max((v, k) for k, v in integ.items() if k[2] == "aedmp-observer")
    R.section(
        "5. Non-integrated (observer) against integrated AE-DMP",
        f"Free-rollout RMSE on 35_01 (degrees), {steps} steps, with and without masking noise 0.05.",
        table(["model", "layers", "noise", "rollout RMSE", "train (s)"], rows),
        R.figure("loss", dae_model, [walk], "exp5-loss"),
        R.verdict(
            "the integrated AE-DMP is better; the denoising non-integrated one is poor",
            "confirmed" if wins == 4 else "changed",
            f"the integrated model wins {wins} of 4 pairings; the worst observer: {worst_obs[0]:.3f} degrees "
            f"({','.join(map(str, worst_obs[1][0]))}, noise {worst_obs[1][1] or 'none'}).",
        ),
    )

    # 6. missing joints ----------------------------------------------------------------------
    dae, _ = timed([walk], model="aedmp", steps=steps, noise="limbs", noise_level=0.5)
    held = [trial(n, "walk") for n in (2, 3, 4)]
    parts = ["rradius", "right-forearm", "rtibia", "right-foreleg"]
    rows = []
    beats_mean = True
    for part in parts:
        chans = resolve_channels(part, sk)
        row = [part, len(chans)]
        for m in [walk, *held]:
            errs = {meth: reconstruct(dae, m, missing=chans, method=meth).mean_rmse_deg for meth in ("dae", "latent", "mean")}
            beats_mean &= errs["dae"] < errs["mean"]
            row += [f"{errs['dae']:.2f}", f"{errs['latent']:.2f}", f"{errs['mean']:.2f}"]
        rows.append(row)
    header = ["missing", "channels"] + [f"{m.name} {meth}" for m in [walk, *held] for meth in ("dae", "latent", "mean")]
    R.section(
        "6. Missing-joint reconstruction with the denoising AE-DMP",
        "An `aedmp` trained on 35_01 (120 fps) with limb-dropping noise; the joint is missing in every frame of "
        "the training walk and of three held-out walks (30 fps, resampled to the model's 120 fps and back). "
        "RMS error over the missing values, degrees.",
        table(header, rows),
        R.figure("reconstruction", dae, [held[0]], "exp6-reconstruction", channel="rtibia.rx", missing=("rtibia",)),
        R.verdict(
            "a denoising AE-DMP reconstructs a missing joint",
            "confirmed" if beats_mean else "contradicted",
            f"on the training walk the knee (rtibia) comes back to {rows[2][2]} degrees (dae; the training mean "
            f"{rows[2][4]}); on held-out walks {', '.join(rows[2][5::3])}; the whole right foreleg {rows[3][2]} on the "
            "training walk; `dae` " + ("beats" if beats_mean else "does not always beat") + " the mean everywhere.",
        ),
    )

    # 7. goal change ---------------------------------------------------------------------------
    model7 = dae_model
    base = model7.generate_values("walk")
    g_stored = model7.movement("walk").dmp.goal_
    pose = model_values(walk, model7.channels)[-1].copy()
    j = model7.channels.index("rtibia.rx")
    pose[j] += 20.0
    joint_goal = model7.encode(pose[None])[0]  # the research's way: move the goal pose, encode it
    via_joint = model7.generate_values("walk", goal=joint_goal)
    shift = model7.generate_values("walk", goal=g_stored + 0.5 * np.std(model7.encode(model_values(walk, model7.channels)), axis=0))
    sol = solve_goal(model7, "walk", {"rtibia.rx": float(pose[j])})
    via_solver = model7.generate_values("walk", goal=sol.goal)
    n_end = max(1, base.shape[0] // 10)
    joint_effect = float(via_joint[-n_end:, j].mean() - base[-n_end:, j].mean())
    solver_effect = float(via_solver[-n_end:, j].mean() - base[-n_end:, j].mean())
    small = abs(joint_effect) < 5.0
    works = sol.residual_deg < 1.0 and abs(solver_effect) > 2 * abs(joint_effect)
    rows = [
        ["joint-space goal (+20 degrees knee), encoded", f"{via_joint[-n_end:, j].mean() - base[-n_end:, j].mean():+.2f}",
         f"{rms(via_joint, base):.2f}"],
        ["latent goal moved by half a std", f"{shift[-n_end:, j].mean() - base[-n_end:, j].mean():+.2f}", f"{rms(shift, base):.2f}"],
        ["latent goal solved for the +20 knee (mocapdmp)", f"{via_solver[-n_end:, j].mean() - base[-n_end:, j].mean():+.2f}",
         f"{rms(via_solver, base):.2f}"],
    ]  # fmt: skip
    R.section(
        "7. Goal change in joint space and in latent space",
        "The denoising integrated model of experiment 5. The walk's goal pose with the knee (rtibia.rx) bent "
        "20 degrees more: encoded directly (the research), a latent goal moved by half a standard deviation, and the "
        "latent goal solved so that its decoding matches the request. Change of the knee over the last 10% of frames, "
        "and RMS change of the whole motion (degrees).",
        table(["goal", "knee change at the end", "whole-motion change"], rows),
        R.verdict(
            "moving the goal in joint space has no effect through the denoising autoencoder; moving it in latent "
            "space works but with unclear meaning",
            ("changed" if small and works else "confirmed" if small else "contradicted"),
            f"encoding the moved pose shifts the end knee by {rows[0][1]} degrees (of the 20 asked); solving for "
            f"the latent goal makes the decoded goal match the request to {sol.residual_deg:.3f} degrees "
            f"(the stored goal was {sol.unmodified_residual_deg:.2f} away) and moves the end knee by {rows[2][1]}"
            + (": a goal in joint space has a clear meaning once it is solved for in the latent space." if works else "."),
        ),
    )

    # 8. generalisation -------------------------------------------------------------------------
    rows, gen = [], {}
    for label, nums in (("walk", WALKS_8), ("run", RUNS_8)):
        demos = [trial(n, label) for n in nums]
        model, secs = timed(demos, steps=steps, resample=150)
        g = model.generate_values(label)
        vals = [resample_values(model_values(m, model.channels), 150) for m in demos]
        mean_demo = np.mean(vals, axis=0)
        each = [rms(g, v) for v in vals]
        gen[label] = (float(np.mean(each)), rms(g, mean_demo))
        rows.append([label, len(demos), f"{secs:.0f}", f"{min(each):.2f} to {max(each):.2f}", f"{np.mean(each):.2f}", f"{rms(g, mean_demo):.2f}"])
        if label == "walk":
            walk_model, walk_demos = model, demos
    R.section(
        "8. Generalisation: eight demonstrations at 150 frames in one model",
        f"An `aedmp` per movement on 8 trials resampled to 150 frames ({steps} steps); the generated movement "
        "(stored start and goal) against each demonstration and against their mean (RMS over channels and frames, degrees).",
        table(["movement", "demos", "train (s)", "vs each demo", "vs each, mean", "vs their mean"], rows),
        R.figure("joints", walk_model, walk_demos[:1], "exp8-joints", channel="rtibia.rx"),
        R.verdict(
            "one model learns the movement from several demonstrations",
            "confirmed" if all(gen[k][1] < gen[k][0] for k in gen) else "changed",
            "the generated walk is closer to the demonstrations' mean "
            f"({gen['walk'][1]:.2f} degrees) than to any one of them on average ({gen['walk'][0]:.2f}); run: "
            f"{gen['run'][1]:.2f} against {gen['run'][0]:.2f}.",
        ),
    )

    # 9. walk and run in one model -----------------------------------------------------------------
    wr = [trial(n, "walk") for n in WALKS_8] + [trial(n, "run") for n in RUNS_8]
    both, secs = timed(wr, steps=steps, resample=150)
    alone = {lab: np.mean([s.mean_rmse_deg for s in evaluate(both, [m for m in wr if m.label == lab]).motions])
             for lab in ("walk", "run")}  # fmt: skip
    walk_g = both.generate_values("walk")
    run_mv = both.movement("run").dmp
    from_run = both.generate_values("walk", start=(run_mv.y0_, run_mv.yd0_))
    tail = slice(int(0.7 * walk_g.shape[0]), None)
    head = slice(0, max(2, walk_g.shape[0] // 10))
    trans = {}
    for c in (25, 75):
        b = blend(both, "walk", "run", center=c, frames=150)
        x = both.decode(b.z)
        run_g = both.generate_values("run", frames=150)
        trans[c] = (rms(x[:10], walk_g[:10]) if c > 10 else float("nan"), rms(x[-10:], run_g[-10:]), float(np.abs(np.diff(x, axis=0)).max()))
        if c == 75:
            render_to_file(both.complete(x, "walk", name="walk-to-run", fps=b.fps, fill=b.fill),
                           out / "reproduction" / "exp9-walk-to-run.png", force=True)  # fmt: skip
    rows = [
        ["each movement alone, free rollout (walk / run)", f"{alone['walk']:.2f} / {alone['run']:.2f}"],
        ["walk started from the run's state: first 10% vs the walk", f"{rms(from_run[head], walk_g[head]):.2f}"],
        ["walk started from the run's state: last 30% vs the walk", f"{rms(from_run[tail], walk_g[tail]):.2f}"],
        ["walk -> run centred at 25: last 10 frames vs the run", f"{trans[25][1]:.2f}"],
        ["walk -> run centred at 75: first 10 frames vs the walk, last 10 vs the run", f"{trans[75][0]:.2f}, {trans[75][1]:.2f}"],
    ]  # fmt: skip
    attracted = rms(from_run[tail], walk_g[tail]) < rms(from_run[head], walk_g[head])
    R.section(
        "9. Walk and run in one model, one shared normaliser",
        f"An `aedmp` on 8 walks and 8 runs at 150 frames ({secs:.0f} s, {steps} steps), one normaliser for both "
        "(the research normalised each movement by its own statistics and could not decode their blend). RMS, degrees.",
        table(["experiment", "RMS (degrees)"], rows),
        "![walk to run](reproduction/exp9-walk-to-run.png)",
        R.figure("latent", both, wr, "exp9-latent"),
        R.verdict(
            "a walk started from the run's initial state is pulled back to walking; walk and run blend",
            "confirmed" if attracted else "contradicted",
            f"the walk from the run's start is {rms(from_run[head], walk_g[head]):.2f} degrees from the walk at first and "
            f"{rms(from_run[tail], walk_g[tail]):.2f} over its last 30%; with the shared normaliser the blends decode "
            f"(largest frame jump {trans[75][2]:.1f} degrees at centre 75).",
        ),
    )

    # 10. sparsity ---------------------------------------------------------------------------------------
    rows, active = [], {}
    for mu in (0.0, 0.01, 0.1, 1.0):
        model, secs = timed(wr, steps=steps, resample=150, sparsity=mu)
        counts = []
        for lab in ("walk", "run"):
            z = np.concatenate([model.encode(model_values(m, model.channels)) for m in wr if m.label == lab])
            spread = z.std(axis=0)
            counts.append(int((spread > 0.1 * spread.max()).sum()))
        err = evaluate(model, wr).mean_rmse_deg
        active[mu] = counts
        rows.append([f"{mu:g}", counts[0], counts[1], f"{err:.2f}", f"{secs:.0f}"])
    R.section(
        "10. Sparsity",
        "The walk-and-run model with mu times the mean absolute latent value added to its loss. A latent unit "
        "counts as active for a movement when its standard deviation over that movement's frames is above 10% of "
        "the most active unit's.",
        table(["mu", "active units, walk", "active units, run", "mean rollout RMSE", "train (s)"], rows),
        R.verdict(
            "with sparsity a single latent unit suffices per movement",
            "confirmed" if min(active[1.0]) <= 1 else ("changed" if min(active[1.0]) < min(active[0.0]) else "contradicted"),
            "active units (walk, run): " + ", ".join(f"mu {mu:g}: {active[mu]}" for mu in active) + ". An L1 penalty "
            "on the latent alone can be met by shrinking the code and growing the decoder's first weights, so it "
            "need not switch units off.",
        ),
    )

    head_text = [
        "# Reproducing the research on real data",
        "",
        f"Written by `benchmarks/reproduce.py{' --quick' if args.quick else ''}` on {today()}, {machine()}; "
        f"whole run {time.perf_counter() - t_start:.0f} s; seed {SEED}; {steps} training steps per model; "
        "CMU subject 35 from `../shared/data/cmu35` (35_01 at 120 fps, the other trials at 30 fps); latent 5, "
        "40 bases, the research's 60,42,25,5 network unless a row says otherwise.",
        "",
    ]
    if args.quick:
        head_text += ["**Quick mode: too few training steps for the verdicts to mean anything.**", ""]
    head_text += ["## Verdicts", "", table(["claim", "verdict", "evidence"], [list(v) for v in R.verdicts]), ""]
    text = "\n".join(head_text) + "\n" + "\n\n".join(R.parts) + "\n"
    (out / "reproduction.md").write_text(text)
    print(f"wrote {out / 'reproduction.md'} in {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
