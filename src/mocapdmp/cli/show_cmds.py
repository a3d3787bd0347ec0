"""Commands that show results: plot, render."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ._common import command, out
from ._grammar import at_least, ending_in, one_of
from .commands import ForceOption, app
from .models_cmds import AsfOption, FpsInOption, show_notes, split_names


@app.command("plot")
@command
def plot_cmd(
    out_path: Annotated[Path, typer.Option("--out", help="FIG.png, FIG.pdf or FIG.svg.", metavar="FILE",
                                           callback=ending_in(".png", ".pdf", ".svg"))],
    kind: Annotated[str, typer.Argument(help="loss, rmse, joints, forcing, latent, interpolation, reconstruction, dynamics; sweep.")],
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file (plot sweep: a sweep file).")],
    data: Annotated[Optional[list[str]], typer.Argument(help="Motions: DATA.h5, DATA.h5:MOTION, AMC or BVH files.")] = None,
    motion: Annotated[
        Optional[str], typer.Option("--motion", help="The motion to show (default: the first).", metavar="MOTION")
    ] = None,
    channel: Annotated[
        Optional[str], typer.Option("--channel", help="The channel to show (joints, reconstruction).", metavar="CHANNEL")
    ] = None,
    from_label: Annotated[Optional[str], typer.Option("--from", help="interpolation: from this movement.", metavar="LABEL")] = None,
    to_label: Annotated[Optional[str], typer.Option("--to", help="interpolation: to this movement.", metavar="LABEL")] = None,
    center: Annotated[
        Optional[float], typer.Option("--center", help="interpolation: the blend's centre frame.", metavar="FRAME",
                                      callback=at_least(0))
    ] = None,
    frames: Annotated[
        Optional[int], typer.Option("--frames", min=2, help="interpolation: the blend's length in frames.", metavar="N")
    ] = None,
    missing: Annotated[
        Optional[list[str]], typer.Option("--missing", help="reconstruction: what is missing.", metavar="NAME")
    ] = None,
    label: Annotated[Optional[str], typer.Option("--label", help="Label of AMC inputs.", metavar="LABEL")] = None,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    force: ForceOption = False,
) -> None:
    """Draw a figure of a model (and motions): loss, per-channel RMSE, joints, forcing term, latent space, interpolation, reconstruction, dynamics.

    plot sweep SWEEP.h5: each metric of a sweep against each swept setting, with the spread over folds.
    """
    if kind == "sweep":
        from ..services.sweep import plot_sweep_to_file

        out.print(f"wrote {plot_sweep_to_file(model_path, out_path, force=force)}")
        return
    from ..services import load_model, load_motions
    from ..services.figures import PlotRequest, plot_to_file

    model = load_model(model_path)
    read: list[str] = []
    motions = load_motions(data, asf=asf, fps=fps, label=label, notes=read) if data else ()
    show_notes(read)
    request = PlotRequest(
        model=model, model_name=model_path.name, motions=motions, motion=motion, channel=channel,
        from_label=from_label, to_label=to_label, center=center, frames=frames, missing=split_names(missing),
    )  # fmt: skip
    path = plot_to_file(kind, request, out_path, force=force)
    out.print(f"wrote {path}")


@app.command("render")
@command
def render_cmd(
    input_path: Annotated[str, typer.Argument(help="An AMC file (with --asf, --fps), a BVH file or FILE.h5:MOTION.")],
    out_path: Annotated[
        Path, typer.Option("--out", help="walk.gif, walk.mp4 (needs ffmpeg) or walk.png (filmstrip).", metavar="FILE",
                           callback=ending_in(".gif", ".mp4", ".png"))
    ],
    compare: Annotated[
        Optional[str], typer.Option("--compare", help="A second motion drawn beside the first.", metavar="MOTION")
    ] = None,
    highlight: Annotated[
        Optional[list[str]], typer.Option("--highlight", help="Bones, joints or groups drawn in red.", metavar="NAME")
    ] = None,
    view: Annotated[
        str, typer.Option("--view", help="side, front or 3d.", metavar="side|front|3d", callback=one_of("side", "front", "3d"))
    ] = "side",
    label: Annotated[Optional[str], typer.Option("--label", help="Label of an AMC input.", metavar="LABEL")] = None,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    force: ForceOption = False,
) -> None:
    """A stick-figure animation of a motion, feet on the floor."""
    from ..services import load_motion
    from ..services.figures import render_to_file

    read: list[str] = []
    m = load_motion(input_path, asf=asf, fps=fps, label=label, notes=read)
    other = load_motion(compare, asf=asf, fps=fps, notes=read) if compare else None
    show_notes(read)
    path = render_to_file(m, out_path, compare=other, highlight=split_names(highlight), view=view, force=force)
    out.print(f"wrote {path} ({m.n_frames} frames at {m.fps:g} fps)")
