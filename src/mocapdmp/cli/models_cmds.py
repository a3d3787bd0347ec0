"""Commands that train and use models: train, evaluate, generate."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.options import split_pairs
from ..models.reconstruction import DEFAULT_METHOD
from ._common import command, err, fps_number, out, print_json
from ._grammar import above, at_least, ending_in, length_factor, one_of
from .commands import ForceOption, app, show_notes

MOTION_OUT = ending_in(".amc", ".bvh", ".h5")
"""What a motion can be written as (an AMC file needs an ASF skeleton: the service says so)."""
InputsArg = Annotated[
    list[str], typer.Argument(help="Dataset files (DATA.h5, DATA.h5:MOTION), AMC files or BVH files.", show_default=False)
]
AsfOption = Annotated[Optional[Path], typer.Option("--asf", help="Skeleton of AMC inputs.", metavar="FILE.asf")]
FPS_HELP = "Frame rate of AMC inputs (they do not record it); overrides a BVH input's."
FpsInOption = Annotated[Optional[float], typer.Option("--fps", parser=fps_number, help=FPS_HELP, metavar="FPS")]


ContactsOption = Annotated[
    str,
    typer.Option("--contacts", help="on: solve the motion in the model's latent space with the floor, the feet and the "
                 "joint limits as constraints; off: the model's output as it is.", metavar="on|off"),
]  # fmt: skip


def contacts_on(value: str) -> bool:
    """``--contacts on|off`` to a bool (a usage error for anything else)."""
    if value not in ("on", "off"):
        raise typer.BadParameter(f"--contacts {value!r}: expected on or off")
    return value == "on"


def show_physics(report) -> None:  # type: ignore[no-untyped-def]
    """One line per measured motion: the output, the raw decoding and the training data, measured from outside.

    Against the training data's floor, contacts found on each motion itself
    (mocapdmp.core.measures), not the floor or contacts the constraints used.
    """
    if report is None:
        return
    measured = getattr(report, "measured", None)
    if not measured:
        return

    def num(x, unit: str, digits: int = 2) -> str:  # type: ignore[no-untyped-def]
        return "-" if x is None else f"{x:.{digits}f}{unit}"

    rows = [("written", measured["output"])]
    if measured["raw"] != measured["output"]:
        rows.append(("before the constraints", measured["raw"]))
    for what, m in rows:
        out.print(
            f"{what}: lowest foot {num(m['lowest_foot_mm'], ' mm', 1)} ({m['frames_below_5mm']} frames > 5 mm below "
            f"the training floor), foot skating {num(m['skating_m_s'], ' m/s')}, contacts "
            f"{num(m['contact_fraction'], '')}, root speed {num(m['root_speed_m_s'], ' m/s')}, "
            f"COM residual {num(m['com_residual_bw'], ' BW', 3)}",
            markup=False,
        )
    for label, t in measured["training"].items():
        def mean(k: str):  # type: ignore[no-untyped-def]
            return t[k]["mean"] if isinstance(t.get(k), dict) else None

        out.print(f"training {label} (mean of {t['trials']}): foot skating {num(mean('skating'), ' m/s')}, contacts "
                  f"{num(mean('contact_fraction'), '')}, root speed {num(mean('root_speed'), ' m/s')}, "
                  f"COM residual {num(mean('com_residual'), ' BW', 3)}", markup=False)  # fmt: skip


def split_names(values: list[str] | None) -> tuple[str, ...]:
    """``--motions a,b --motions c`` to ``(a, b, c)``."""
    out_names: list[str] = []
    for v in values or []:
        out_names.extend(x.strip() for x in v.split(",") if x.strip())
    return tuple(out_names)


class TrainingBar:
    """A rich progress bar with the loss components and an ETA, fed by training events."""

    def __init__(self) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self.progress = Progress(
            TextColumn("training"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
            TextColumn("{task.fields[losses]}"), console=err, transient=True,
        )  # fmt: skip
        self.task = None
        self.last = 0.0

    def __enter__(self) -> TrainingBar:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.task is not None:  # drawn only once training reported a step
            self.progress.__exit__(*exc)  # type: ignore[arg-type]

    def __call__(self, event) -> None:  # type: ignore[no-untyped-def]
        import time

        if self.task is None:
            self.progress.__enter__()
            self.task = self.progress.add_task("train", total=event.total, completed=event.step - 1, losses="")
        now = time.perf_counter()
        if now - self.last < 0.1 and event.step < event.total:
            return
        self.last = now
        losses = "  ".join(f"{k} {v:.3g}" for k, v in event.losses.items())
        self.progress.update(self.task, completed=event.step, losses=losses)


@app.command("evaluate")
@command
def evaluate_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    inputs: InputsArg,
    motion: Annotated[
        Optional[list[str]], typer.Option("--motion", help="Evaluate only these motions (repeat).", metavar="MOTION")
    ] = None,
    label: Annotated[Optional[str], typer.Option("--label", help="Label of AMC or BVH inputs.", metavar="LABEL")] = None,
    goal: Annotated[
        str, typer.Option("--goal", help="Goal of each rollout: stored (the model's) or own (from the motion's last frame; "
                          "a rhythmic movement's mean over the motion).", metavar="stored|own",
                          callback=one_of("stored", "own"))
    ] = "stored",
    observe: Annotated[
        int, typer.Option("--observe", min=0, metavar="N", help="Give the model the first N frames (motion prediction); "
                          "score frames N to the end.")
    ] = 0,
    tempo_from: Annotated[
        str, typer.Option("--tempo-from", help="Where a rhythmic rollout's tempo comes from: the movement's own, the "
                          "observed frames (with --observe), or each motion's length (as if the trial's duration were "
                          "known).", metavar="movement|frames|length", callback=one_of("movement", "frames", "length"))
    ] = "movement",
    per_channel: Annotated[bool, typer.Option("--per-channel", help="Show every channel's RMSE.")] = False,
    physics: Annotated[
        bool, typer.Option("--physics", help="Also measure feet and floor: penetration, float, foot skating and root "
                           "speed of each motion and of the model's rollout of it (raw and corrected).")
    ] = False,
    dynamics: Annotated[
        bool, typer.Option("--dynamics", help="Also the inverse dynamics (MuJoCo) of each motion and of the model's "
                           "rollout of it: root residual force and torque, joint torques, ground reaction.",
                           rich_help_panel="Dynamics")
    ] = False,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Rollout RMSE (degrees) per channel of a model on motions, from each one's first state or first K frames."""
    from ..services import evaluate, load_model, load_motions

    model = load_model(model_path)
    read: list[str] = []
    motions = load_motions(inputs, asf=asf, fps=fps, label=label, motions=split_names(motion), notes=read)
    result = evaluate(model, motions, goal=goal, observe=observe, physics=physics, dynamics=dynamics, tempo_from=tempo_from)
    if json_out:
        print_json(result.to_json())
        return
    show_notes([*read, *result.notes])
    from rich.table import Table

    table = Table("motion", "label", "frames", "mean RMSE (deg)", "max RMSE (deg)", "worst channel", title=f"{model_path} ({model.kind})")
    for s in result.motions:
        worst = max(s.rmse_deg, key=s.rmse_deg.__getitem__)
        table.add_row(s.name, s.label, str(s.frames), f"{s.mean_rmse_deg:.3f}", f"{s.max_rmse_deg:.3f}", worst)
    out.print(table)
    if per_channel:
        for s in result.motions:
            t = Table("channel", "RMSE (deg)", title=s.name)
            for c, v in s.rmse_deg.items():
                t.add_row(c, f"{v:.3f}")
            out.print(t)
    scored = f" (frames {observe} on, given the first {observe})" if observe else ""
    out.print(f"mean RMSE over motions{scored}: {result.mean_rmse_deg:.3f} degrees")
    if result.physics:
        t = Table("motion", "what", "lowest foot (mm)", "frames > 5 mm below", "float (mm)", "foot skating (m/s)",
                  "root speed (m/s)", title="feet and floor: each motion, the model's rollout raw and corrected")  # fmt: skip
        for p in result.physics:
            for what, x in (("source", p.source), ("rollout, raw", p.raw), ("rollout, corrected", p.corrected)):
                skate = "-" if x.skating != x.skating else f"{x.skating:.3f}"
                t.add_row(p.name if what == "source" else "", what, f"{x.lowest_mm:.1f}", str(x.frames_below),
                          f"{x.float_mm:.1f}", skate, f"{x.root_speed:.2f}")  # fmt: skip
        out.print(t)
    if result.dynamics:

        out.print(dynamics_table(result.dynamics))


def parse_goal(items: list[str] | None) -> dict[str, float]:
    """``--goal rtibia.rx=40 --goal lfemur.rx=-20`` to a channel -> degrees map."""
    out_goal: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            out_goal[name.strip()] = float(value)
        except ValueError:
            raise typer.BadParameter(f"--goal {item!r}: expected CHANNEL=DEGREES, e.g. rtibia.rx=40") from None
    return out_goal


@app.command("generate")
@command
def generate_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    out_path: Annotated[Path, typer.Option("--out", help="OUT.bvh, OUT.amc (ASF skeletons) or OUT.h5.", metavar="FILE",
                                           callback=MOTION_OUT)],
    movement: Annotated[
        Optional[str], typer.Option("--movement", help="The movement (label) to generate.", metavar="LABEL")
    ] = None,
    frames: Annotated[Optional[int], typer.Option("--frames", min=2, help="Number of frames.", metavar="N")] = None,
    tau: Annotated[
        Optional[float], typer.Option("--tau", help="Temporal scaling (> 0): 2 is twice as slow.", metavar="FACTOR",
                                      callback=above(0))
    ] = None,
    cycles: Annotated[
        Optional[float], typer.Option("--cycles", help="Number of cycles (> 0; rhythmic models).", metavar="N",
                                      callback=above(0))
    ] = None,
    tempo: Annotated[
        Optional[float], typer.Option("--tempo", help="Cadence relative to the movement's (> 0; rhythmic models): 0.8 is "
                                      "a slower walk, with the shape of one.", metavar="FACTOR", callback=above(0))
    ] = None,
    start_from: Annotated[
        Optional[str], typer.Option("--start-from", help="Start from another movement's state (LABEL) or a motion's "
                                    "first frames (MOTION: a file or DATA.h5:MOTION).", metavar="LABEL|MOTION")
    ] = None,
    goal_from: Annotated[
        Optional[str], typer.Option("--goal-from", help="Goal pose: the last frame of this motion.", metavar="MOTION")
    ] = None,
    goal: Annotated[
        Optional[list[str]], typer.Option("--goal", help="Goal pose channel (repeat), e.g. rtibia.rx=40, LowerLeg_R.rz=40.",
                                          metavar="CHANNEL=DEGREES")
    ] = None,
    name: Annotated[Optional[str], typer.Option("--name", help="Name of the generated motion.", metavar="NAME")] = None,
    sample: Annotated[
        Optional[int], typer.Option("--sample", min=1, metavar="N", help="N new variants of a rhythmic movement, drawn from "
                                    "its demonstrations' distribution within the joint limits: OUT_000.amc ... (or N "
                                    "motions in OUT.h5).")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of --sample (same seed, same variants).", metavar="N")] = 0,
    asf: Annotated[
        Optional[Path], typer.Option("--asf", help="Skeleton of an AMC file given to --start-from or --goal-from.", metavar="FILE.asf")
    ] = None,
    fps: Annotated[
        Optional[float], typer.Option("--fps", parser=fps_number, help="Frame rate of an AMC file given to --start-from or --goal-from.", metavar="FPS")
    ] = None,
    contacts: ContactsOption = "on",
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object (with the output's physics and dynamics).")] = False,
    force: ForceOption = False,
) -> None:
    """Generate a complete motion from a model: retimed, from another start, towards a goal pose; or new variants."""
    from ..services import generate_to_file, load_model

    if sample is not None:
        given = [o for o, v in (("--tau", tau), ("--tempo", tempo), ("--start-from", start_from), ("--goal-from", goal_from),
                                ("--goal", goal)) if v]  # fmt: skip
        if given:
            raise typer.BadParameter(f"--sample draws whole variants: it takes no {given[0]}")
        from ..services.sampling import sample_to_files

        model = load_model(model_path)
        drawn = sample_to_files(model, out_path, sample, seed=seed, label=movement, frames=frames, cycles=cycles, name=name,
                                force=force)  # fmt: skip
        first = drawn.motions[0]
        out.print(f"sampled {len(drawn.motions)} variants of {first.label} (seed {seed}): periods "
                  f"{drawn.periods.min():.3f}-{drawn.periods.max():.3f} s; {drawn.rejected} draws rejected outside the "
                  f"joint limits, {drawn.shrunk} pulled towards the mean")  # fmt: skip
        for p in drawn.paths:
            out.print(f"wrote {p}")
        return
    on = contacts_on(contacts)
    model = load_model(model_path)
    result = generate_to_file(
        model, out_path, label=movement, frames=frames, tau=tau, cycles=cycles, tempo=tempo, start_from=start_from,
        goal_from=goal_from, goal=parse_goal(goal), name=name, asf=asf, fps=fps, contacts=on, dynamics=json_out,
        force=force,
    )  # fmt: skip
    if json_out:
        print_json(result.to_json())
        return
    show_notes(result.notes)
    m = result.motion
    out.print(f"generated {m.name}: {m.n_frames} frames at {m.fps:g} fps ({m.label})")
    if result.start:
        out.print(f"started from {result.start}")
    if result.goal is not None:
        g = result.goal
        out.print(
            f"goal pose on {len(g.channels)} channels: the decoded goal is {g.residual_deg:.3f} degrees (RMS) from it; "
            f"the movement's own goal was {g.unmodified_residual_deg:.3f}"
        )
    show_physics(result.physics)
    out.print(f"wrote {result.path}")


@app.command("interpolate")
@command
def interpolate_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint with two movements or more.")],
    out_path: Annotated[Path, typer.Option("--out", help="OUT.bvh, OUT.amc (ASF skeletons) or OUT.h5.", metavar="FILE",
                                           callback=MOTION_OUT)],
    from_label: Annotated[str, typer.Option("--from", help="The movement it starts as (e.g. walk).", metavar="LABEL")],
    to_label: Annotated[str, typer.Option("--to", help="The movement it turns into (e.g. run).", metavar="LABEL")],
    center: Annotated[
        Optional[float], typer.Option("--center", help="Frame where the blend is half way, within --frames (default: "
                                      "the middle).", metavar="FRAME", callback=at_least(0))
    ] = None,
    steepness: Annotated[
        float, typer.Option("--steepness", help="M (> 0) of eta(t) = 1 / (1 + exp(-M (t - center))).", metavar="M",
                            callback=above(0))
    ] = 0.2,
    frames: Annotated[Optional[int], typer.Option("--frames", min=2, help="Number of frames.", metavar="N")] = None,
    eta: Annotated[
        Optional[float], typer.Option("--eta", help="A fixed blend instead, 0 to 1 (0.5: half walk, half run).",
                                      metavar="ETA", callback=at_least(0, 1))
    ] = None,
    reverse: Annotated[bool, typer.Option("--reverse", help="Swap --from and --to.")] = False,
    name: Annotated[Optional[str], typer.Option("--name", help="Name of the motion.", metavar="NAME")] = None,
    contacts: ContactsOption = "on",
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object (with the output's physics and dynamics).")] = False,
    force: ForceOption = False,
) -> None:
    """A transition from one movement to another, or a fixed blend.

    Forcing weights, goal, start and speed are blended by eta(t), eqs. 3.37-3.42 of the master's thesis that re-implemented AE-DMP (Chen, Bayer, Urban, van der Smagt, Humanoids 2015; see docs/reproduction.md).
    """
    from ..services import interpolate_to_file, load_model

    on = contacts_on(contacts)
    if center is not None and eta is None and frames is not None and center >= frames:
        raise typer.BadParameter(f"{center:g} is outside the {frames} frames asked (0 to {frames - 1})",
                                 param_hint="'--center'")  # fmt: skip
    model = load_model(model_path)
    r = interpolate_to_file(
        model, out_path, from_label=from_label, to_label=to_label, center=center, steepness=steepness,
        frames=frames, eta=eta, reverse=reverse, name=name, contacts=on, dynamics=json_out, force=force,
    )  # fmt: skip
    if json_out:
        print_json(r.to_json())
        return
    notes = list(r.notes)
    if center is not None and eta is None and frames is None and r.motion.n_frames == int(2 * center) + 1:
        notes.append(f"--center {center:g} without --frames: the transition is {r.motion.n_frames} frames long, twice "
                     "the centre, so that it is centred (--frames N sets the length)")  # fmt: skip
    show_notes(notes)
    half = int(np_argmax_half(r.eta))
    what = f"fixed blend eta {r.eta[0]:g}" if eta is not None else f"eta crosses 0.5 at frame {half}"
    out.print(f"{r.from_label} to {r.to_label}: {r.motion.n_frames} frames at {r.motion.fps:g} fps, {what}")
    show_physics(r.physics)
    out.print(f"wrote {r.path}")


def np_argmax_half(eta) -> int:  # type: ignore[no-untyped-def]
    import numpy as np

    above = np.flatnonzero(np.asarray(eta) >= 0.5)
    return int(above[0]) if above.size else len(eta)


@app.command("export-bvh")
@command
def export_bvh_cmd(
    out_path: Annotated[Path, typer.Option("--out", help="BVH file to write.", metavar="FILE")],
    file: Annotated[Optional[Path], typer.Argument(help="A mocapdmp HDF5 file that holds motions.")] = None,
    motion: Annotated[
        Optional[str], typer.Option("--motion", help="Motion name (may be left out if the file holds one).", metavar="MOTION")
    ] = None,
    from_amc: Annotated[
        Optional[Path], typer.Option("--from-amc", help="Convert this AMC file (with --asf, --fps) or BVH file instead.",
                                     metavar="FILE")
    ] = None,
    scale: Annotated[
        str, typer.Option("--scale", help="Length factor, or metres (CMU: inches / 0.45; BVH: its length unit).",
                          metavar="FACTOR|metres", callback=length_factor)
    ] = "1",
    asf: AsfOption = None,
    fps: FpsInOption = None,
    force: ForceOption = False,
) -> None:
    """Write a motion as BVH, which Blender imports out of the box: on its own BVH skeleton, or converted from ASF."""
    from ..services import export_bvh, load_motion
    from ..services.dataset import dataset_motion

    if (file is None) == (from_amc is None):
        raise typer.BadParameter("give a FILE.h5 or --from-amc FILE.amc (with --asf and --fps)")
    if from_amc is not None:
        read: list[str] = []
        m = load_motion(str(from_amc), asf=asf, fps=fps, notes=read)
        show_notes(read)
    else:
        m = dataset_motion(file, motion)  # type: ignore[arg-type]
    r = export_bvh(m, out_path, scale=scale, force=force)
    out.print(f"wrote {r.path} ({r.frames} frames, {r.fps:g} fps, lengths x {r.scale:.6g})")


@app.command("reconstruct")
@command
def reconstruct_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    input_path: Annotated[str, typer.Argument(help="An AMC file (with --asf, --fps), a BVH file or DATA.h5:MOTION.")],
    out_path: Annotated[
        Path, typer.Option("--out", help="OUT.bvh, OUT.amc (ASF skeletons) or OUT.h5: the complete motion.", metavar="FILE",
                           callback=MOTION_OUT)
    ],
    missing: Annotated[
        Optional[list[str]],
        typer.Option("--missing", help="Missing bone or joint, channel or group (repeat): rtibia, rtibia.rx, UpperLeg_R, "
                     "right-leg.", metavar="NAME"),
    ] = None,
    span: Annotated[
        Optional[str], typer.Option("--span", help="The frames where they are missing: A:B, 0-based, half-open (A: or :B "
                                    "to the end or from the start; default: every frame).", metavar="A:B")
    ] = None,
    frames: Annotated[Optional[str], typer.Option("--frames", hidden=True, help="Older name of --span.")] = None,
    method: Annotated[
        Optional[str],
        typer.Option("--method", help="One of: {methods} (default: " + DEFAULT_METHOD + ", or predict when every "
                     "modelled channel is missing from a frame K on: the model continues the first K frames).",
                     metavar="NAME"),
    ] = None,
    option: Annotated[
        Optional[list[str]],
        typer.Option("--option", help="A setting of the method: KEY=VALUE (repeat), e.g. prior=5 for latent.", metavar="KEY=VALUE"),
    ] = None,
    label: Annotated[Optional[str], typer.Option("--label", help="Label of an AMC or BVH input.", metavar="LABEL")] = None,
    name: Annotated[Optional[str], typer.Option("--name", help="Name of the output motion.", metavar="NAME")] = None,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    contacts: Annotated[
        Optional[str],
        typer.Option("--contacts", help="on (default): solve the filled values in the model's latent space with the floor "
                     "and the joint limits as constraints; off: the model's output as it is (always, with --online).",
                     metavar="on|off"),
    ] = None,
    online: Annotated[
        bool, typer.Option("--online", help="Fill frame by frame, each output frame from the input frames up to it (the "
                           "method's online form, at the input's frame rate; docs/guide.md, Online).")
    ] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object (with the output's dynamics).")] = False,
    force: ForceOption = False,
) -> None:
    """Fill missing joints and gaps (NaN values) of a motion; report the error where the truth is known.

    With --contacts on the filled values are solved again with the floor and the joint limits as constraints (observed values are never changed).
    """
    from ..services import load_model, load_motion
    from ..services.reconstruct import reconstruct_to_file

    on = contacts_on(contacts or "on") and not online
    if online and contacts == "on":
        raise typer.BadParameter("--contacts on solves the whole trial at once: it cannot run --online", param_hint="'--contacts'")
    if frames is not None:  # the older spelling of --span (a range of frames, where --frames is a count elsewhere)
        if span is not None and span != frames:
            raise typer.BadParameter(f"--frames {frames} (the older name of --span) contradicts --span {span}")
        span = frames
    model = load_model(model_path)
    read: list[str] = []
    motion = load_motion(input_path, asf=asf, fps=fps, label=label, notes=read)
    result = reconstruct_to_file(
        model, motion, out_path, force=force, name=name, missing=split_names(missing), frames=span, method=method,
        options=split_pairs(option or [], option="--option"), contacts=on, dynamics=json_out, online=online,
        **({"measure": json_out} if online else {}),  # what only --json shows: measured once, here, if asked for
    )  # fmt: skip
    if json_out:
        print_json(result.to_json())
        return
    show_notes([*read, *result.notes])
    a, b = result.frames
    out.print(
        f"{result.method}: filled {result.n_filled} values of {motion.name} "
        f"({len(result.missing)} channels missing in frames {a}:{b})"
    )
    if result.rmse is not None:
        from rich.table import Table

        table = Table("channel", "RMSE", "unit", title=f"{motion.name}: error over the missing part")
        for c, v in result.rmse.items():
            length = motion.skeleton.units.length_name or "skeleton length units"
            table.add_row(c, f"{v:.3f}", "degrees" if result.units[c] == "deg" else length)
        out.print(table)
        if result.mean_rmse_deg is not None:
            out.print(f"RMS error over all missing angles: {result.mean_rmse_deg:.3f} degrees")
    out.print(f"wrote {result.path}")


def dynamics_table(measured):  # type: ignore[no-untyped-def]
    """``evaluate --dynamics``: each motion, the model's rollout raw and corrected: residuals, ground reaction, torques."""
    from rich.table import Table

    t = Table("motion", "what", "root residual (BW, mean / 95%)", "residual torque (BW h, mean)", "COM residual (BW, mean)",
              "floor force (BW, mean / peak)", "joint torque (N m/kg, 95%)",
              title="inverse dynamics (MuJoCo, 70 kg de Leva body): each motion, the model's rollout raw and corrected")  # fmt: skip

    def f(x: float, digits: int = 3) -> str:
        return "-" if x != x else f"{x:.{digits}f}"

    for d in measured:
        for what, s in (("source", d.source), ("rollout, raw", d.raw), ("rollout, corrected", d.corrected)):
            t.add_row(d.name if what == "source" else "", what, f"{f(s.residual_mean_bw)} / {f(s.residual_p95_bw)}",
                      f(s.residual_torque_mean_bwh), f(s.com_residual_mean_bw), f"{f(s.grf_mean_bw, 2)} / {f(s.grf_peak_bw, 2)}",
                      f(s.joint_torque_p95_nm_kg, 2))  # fmt: skip
    return t
