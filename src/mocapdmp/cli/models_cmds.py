"""Commands that train and use models: train, evaluate, generate."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from ._common import command, err, out, print_json
from .app import ForceOption, app

InputsArg = Annotated[list[str], typer.Argument(help="Dataset files (DATA.h5, DATA.h5:MOTION) or AMC files.", show_default=False)]
AsfOption = Annotated[Optional[Path], typer.Option("--asf", help="Skeleton of AMC inputs.")]
FpsInOption = Annotated[
    Optional[float], typer.Option("--fps", min=0.001, help="Frame rate of AMC inputs (they do not record it).")
]


def split_names(values: list[str] | None) -> tuple[str, ...]:
    """``--motions a,b --motions c`` to ``(a, b, c)``."""
    out_names: list[str] = []
    for v in values or []:
        out_names.extend(x.strip() for x in v.split(",") if x.strip())
    return tuple(out_names)


def show_notes(notes: tuple[str, ...] | list[str]) -> None:
    for note in notes:
        err.print(f"note: {note}", style="yellow", markup=False)


@app.command("train")
@command
def train_cmd(
    inputs: InputsArg,
    out_path: Annotated[Path, typer.Option("--out", help="Checkpoint file (HDF5) to write.")],
    model: Annotated[str, typer.Option("--model", help="Model kind: dmp.")] = "dmp",
    motions: Annotated[Optional[list[str]], typer.Option("--motions", help="Train on these motions (comma-separated).")] = None,
    label: Annotated[
        Optional[str], typer.Option("--label", help="Train on the motions with this label (AMC inputs: their label).")
    ] = None,
    basis: Annotated[int, typer.Option("--basis", min=1, help="Basis functions per DMP.")] = 40,
    fit: Annotated[str, typer.Option("--fit", help="DMP fit: rollout, ridge or lwr.")] = "rollout",
    width: Annotated[str, typer.Option("--width", help="Basis width rule: spacing or research.")] = "spacing",
    rhythmic: Annotated[bool, typer.Option("--rhythmic", help="Periodic DMPs (walk on for any number of cycles).")] = False,
    period: Annotated[Optional[float], typer.Option("--period", help="Period in seconds (rhythmic; default: estimated).")] = None,
    resample: Annotated[Optional[int], typer.Option("--resample", help="Frames per demonstration (default: median length).")] = None,
    channels: Annotated[
        Optional[list[str]], typer.Option("--channels", help="Bones, channels or groups to model (default: the joint channels).")
    ] = None,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    force: ForceOption = False,
) -> None:
    """Train a model on motions and write its checkpoint."""
    from ..models import TrainConfig
    from ..services import load_motions, train_to_file

    config = TrainConfig(
        model=model, n_bases=basis, fit=fit, width=width, rhythmic=rhythmic, period=period, resample=resample,
        channels=split_names(channels),
    )  # fmt: skip
    data = load_motions(inputs, asf=asf, fps=fps, label=label, motions=split_names(motions), select_label=label)
    result = train_to_file(data, config, out_path, force=force)
    show_notes(result.notes)
    m = result.model
    labels = ", ".join(f"{mv.label} ({len(mv.names)} demos, {mv.dmp.n_frames_} frames)" for mv in m.movements.values())
    out.print(f"trained {m.kind} on {len(m.channels)} channels in {result.seconds:.2f} s: {labels}")
    out.print(f"wrote {result.path}")


@app.command("evaluate")
@command
def evaluate_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    inputs: InputsArg,
    motion: Annotated[Optional[list[str]], typer.Option("--motion", help="Evaluate only these motions.")] = None,
    label: Annotated[Optional[str], typer.Option("--label", help="Label of AMC inputs.")] = None,
    goal: Annotated[str, typer.Option("--goal", help="Goal of each rollout: own (the motion's) or stored.")] = "own",
    per_channel: Annotated[bool, typer.Option("--per-channel", help="Show every channel's RMSE.")] = False,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Free-rollout RMSE (degrees) per channel of a model on motions."""
    from ..services import evaluate, load_model, load_motions

    model = load_model(model_path)
    motions = load_motions(inputs, asf=asf, fps=fps, label=label, motions=split_names(motion))
    result = evaluate(model, motions, goal=goal)
    if json_out:
        print_json(result.to_json())
        return
    show_notes(result.notes)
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
    out.print(f"mean RMSE over motions: {result.mean_rmse_deg:.3f} degrees")


@app.command("generate")
@command
def generate_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    out_path: Annotated[Path, typer.Option("--out", help="OUT.amc or OUT.h5.")],
    movement: Annotated[Optional[str], typer.Option("--movement", help="The movement (label) to generate.")] = None,
    frames: Annotated[Optional[int], typer.Option("--frames", min=2, help="Number of frames.")] = None,
    tau: Annotated[Optional[float], typer.Option("--tau", help="Temporal scaling: 2 is twice as slow.")] = None,
    cycles: Annotated[Optional[float], typer.Option("--cycles", help="Number of cycles (rhythmic models).")] = None,
    name: Annotated[Optional[str], typer.Option("--name", help="Name of the generated motion.")] = None,
    force: ForceOption = False,
) -> None:
    """Generate a complete motion from a model."""
    from ..services import generate_to_file, load_model

    if tau is not None and tau <= 0:
        raise typer.BadParameter(f"--tau must be positive, got {tau}")
    model = load_model(model_path)
    result = generate_to_file(model, out_path, label=movement, frames=frames, tau=tau, cycles=cycles, name=name, force=force)
    m = result.motion
    out.print(f"generated {m.name}: {m.n_frames} frames at {m.fps:g} fps ({m.label})")
    out.print(f"wrote {result.path}")
