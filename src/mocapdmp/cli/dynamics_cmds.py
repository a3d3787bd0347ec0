"""The export-mjcf command: a MuJoCo body for a skeleton, and a motion as its qpos."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ._common import command, print_json, say
from .commands import ForceOption, app

BODY = "Body"
MOTION = "Motion"
OUTPUT = "Output"


@app.command("export-mjcf")
@command
def export_mjcf_cmd(
    source: Annotated[
        Path, typer.Argument(help="The skeleton: an ASF, a BVH, a dataset (.h5) or a checkpoint (.h5).", show_default=False)
    ],
    out_path: Annotated[Path, typer.Option("--out", help="The MJCF file to write (BODY.xml).", metavar="FILE",
                                           rich_help_panel=OUTPUT)],
    mass: Annotated[
        float, typer.Option("--mass", min=0.001, metavar="KG", help="The body's mass in kg: de Leva's (1996) segment "
                            "fractions of it, summing to it exactly.", rich_help_panel=BODY)
    ] = 70.0,
    sex: Annotated[
        str, typer.Option("--sex", metavar="male|female", help="Which of de Leva's tables.", rich_help_panel=BODY)
    ] = "male",
    motion: Annotated[
        Optional[str],
        typer.Option("--motion", metavar="MOTION", help="Also write this motion as a qpos trajectory: a motion of a dataset "
                     "SOURCE, DATA.h5:MOTION, a BVH file or an AMC file (with --fps).", rich_help_panel=MOTION),
    ] = None,
    qpos: Annotated[
        Optional[Path], typer.Option("--qpos", metavar="FILE.npz", help="Where the trajectory goes (default: OUT with "
                                     "the suffix .npz).", rich_help_panel=MOTION)
    ] = None,
    asf: Annotated[
        Optional[Path], typer.Option("--asf", metavar="FILE.asf", help="The skeleton of an AMC --motion, if SOURCE is not it.",
                                     rich_help_panel=MOTION)
    ] = None,
    fps: Annotated[
        Optional[float], typer.Option("--fps", min=0.001, metavar="FPS", help="Frame rate of an AMC --motion (AMC files "
                                      "do not record it); overrides a BVH's.", rich_help_panel=MOTION)
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.", rich_help_panel=OUTPUT)] = False,
    force: ForceOption = False,
) -> None:
    """Write a MuJoCo body (MJCF) of a skeleton: a body per bone, a hinge per rotational degree of freedom in the
    skeleton's own axes (ASF limits as ranges), de Leva masses, a free root and a floor; optionally a motion as qpos."""
    from ..services.dynamics import export_mjcf

    result = export_mjcf(source, out_path, mass=mass, sex=sex, motion=motion, qpos_out=qpos, asf=asf, fps=fps, force=force)
    if json_out:
        print_json(result.to_json())
        return
    from .models_cmds import show_notes

    show_notes(result.notes)
    body = result.body
    checked = "checked by MuJoCo" if result.checked else "not checked (mujoco cannot be imported)"
    say(f"wrote {result.path}: {len(body.bodies)} bodies, {len(body.hinges)} hinges, {body.mass:.6g} kg "
        f"(de Leva 1996, {sex}), floor at {body.floor:.3f} m; {checked}")  # fmt: skip
    if result.qpos_path is not None:
        say(f"wrote {result.qpos_path}: {result.motion}, {result.frames} frames, qpos of {7 + len(body.hinges)} columns")
