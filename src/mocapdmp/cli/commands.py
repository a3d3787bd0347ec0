"""The Typer application and its commands."""

from __future__ import annotations

import copy
import importlib
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import __version__
from . import _common
from ..core.errors import ConfigError
from ._common import command, error_line, fps_number, interrupted_message, print_json, say, unexpected_message

app = typer.Typer(
    name="mocapdmp",
    help="Learn compact generative models of human movement (DMPs, AE-DMPs) from ASF/AMC and BVH motion capture.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"mocapdmp {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version and exit.")
    ] = False,
) -> None:
    """mocapdmp: movement primitives from motion capture."""


FpsOption = Annotated[
    float,
    typer.Option(
        "--fps",
        parser=fps_number,
        help="Frame rate of the AMC files (they do not record it; CMU files are 120 fps).",
        metavar="FPS",
    ),
]
ForceOption = Annotated[bool, typer.Option("--force", help="Overwrite existing outputs.")]
LABEL_HELP = "Movement shown, e.g. walk or run (default: movement)."


def show_notes(notes: Iterable[str]) -> None:
    """Each note as ``note: ...`` on stderr, in yellow on a terminal (rich is imported only for one)."""
    notes = list(notes)
    if not notes:
        return
    if not sys.stderr.isatty():  # a pipe or a file: plain lines, and no rich to import
        sys.stderr.write("".join(f"note: {note}\n" for note in notes))
        sys.stderr.flush()
        return
    from ._common import err

    for note in notes:
        err.print(f"note: {note}", style="yellow", markup=False)


@app.command("import-amc")
@command
def import_amc_cmd(
    files: Annotated[list[Path], typer.Argument(help="AMC files.", show_default=False)],
    asf: Annotated[Path, typer.Option("--asf", help="The skeleton (ASF) the AMC files use.", metavar="FILE.asf")],
    fps: FpsOption,
    out_path: Annotated[Path, typer.Option("--out", help="Dataset file (HDF5) to create or add to.", metavar="FILE")],
    label: Annotated[Optional[str], typer.Option("--label", help=LABEL_HELP, metavar="LABEL")] = None,
    name: Annotated[
        Optional[list[str]], typer.Option("--name", help="Motion name per file (default: the file stem).", metavar="NAME")
    ] = None,
    force: ForceOption = False,
) -> None:
    """Import AMC motion files into a dataset file."""
    from ..services import import_amc
    from ..services.inputs import check_amc_files

    check_amc_files(files)
    result = import_amc(files, asf=asf, fps=fps, out=out_path, label=label, names=name or None, force=force)
    for n, frames in zip(result.names, result.frames):
        say(f"imported {n}: {frames} frames at {result.fps:g} fps")
    show_notes(result.notes)
    say(f"wrote {result.path}")


@app.command("import-bvh")
@command
def import_bvh_cmd(
    files: Annotated[list[Path], typer.Argument(help="BVH files, all on one skeleton.", show_default=False)],
    out_path: Annotated[Path, typer.Option("--out", help="Dataset file (HDF5) to create or add to.", metavar="FILE")],
    label: Annotated[Optional[str], typer.Option("--label", help=LABEL_HELP, metavar="LABEL")] = None,
    name: Annotated[
        Optional[list[str]], typer.Option("--name", help="Motion name per file (default: the file stem).", metavar="NAME")
    ] = None,
    fps: Annotated[
        Optional[float],
        typer.Option("--fps", parser=fps_number, help="Frame rate (default: 1 / Frame Time of each file).", metavar="FPS"),
    ] = None,
    length_unit: Annotated[
        str, typer.Option("--length-unit", help="Unit of the files' lengths: mm, cm, m, in, ft or metres per unit "
                          "(BVH does not say).", metavar="UNIT")
    ] = "cm",
    up_axis: Annotated[str, typer.Option("--up-axis", help="The axis that points up: X, Y or Z.", metavar="X|Y|Z")] = "Y",
    keep_root_chain: Annotated[
        bool,
        typer.Option(
            "--keep-root-chain",
            help="Keep the travel of joints above the hips where the file has it (default: moved into the hips, "
            "so every motion travels through the same channels).",
        ),
    ] = False,
    force: ForceOption = False,
) -> None:
    """Import BVH motion files into a dataset file (the travel of joints above the hips moved into the hips)."""
    from ..services import import_bvh

    unit: str | float = length_unit
    try:
        unit = float(length_unit)
    except ValueError:
        pass
    result = import_bvh(
        files, out=out_path, label=label, names=name or None, fps=fps, length_unit=unit, up_axis=up_axis,
        merge=not keep_root_chain, force=force,
    )  # fmt: skip
    rates = result.fps if isinstance(result.fps, tuple) else (result.fps,) * len(result.names)
    for n, frames, rate in zip(result.names, result.frames, rates):
        say(f"imported {n}: {frames} frames at {rate:g} fps")

    show_notes(result.notes)
    say(f"wrote {result.path}")


@app.command("info")
@command
def info_cmd(
    file: Annotated[Path, typer.Argument(help="A mocapdmp HDF5 file.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    config: Annotated[
        bool, typer.Option("--config", help="Print a checkpoint's training configuration as TOML (a train --config file).")
    ] = False,
) -> None:
    """Show the motions, frames, fps, labels and channels of a file, its skeleton and how the groups resolve on it.

    For a sweep file (mocapdmp sweep): its cells, and the best setting of each metric.
    """
    from rich.table import Table

    from ..services import dataset_info
    from ..services.dataset import is_sweep_file
    from ._common import out

    if is_sweep_file(file):
        if config:
            raise ConfigError(f"{file}: a sweep file holds no training configuration (--config is for checkpoints)")
        from .sweep_view import show_sweep_file

        show_sweep_file(file, json_out=json_out)
        return
    if config:
        from ..services.models import training_config

        typer.echo(training_config(file).to_toml(), nl=False)
        return
    info = dataset_info(file)
    if json_out:
        print_json(info)
        return
    skel = info["skeleton"]
    assert isinstance(skel, dict)
    parts = "joints" if skel["kind"] == "bvh" else "bones"
    out.print(
        f"{file}: {info['format']} (schema {info['schema_version']}, {info['created_by']}), "
        f"{str(skel['kind']).upper()} skeleton {skel['name']!r} with {skel[parts]} {parts}, {skel['channels']} channels",
        markup=False,
    )
    unit = f"{skel['length_name']}, " if skel["length_name"] else ""
    out.print(
        f"units: angles in {skel['angle_unit']}, lengths {unit}{skel['metres_per_unit']:.6g} m per unit; "
        f"{skel['up_axis']} up; body root {skel['body_root']}",
        markup=False,
    )
    naming = skel["naming"]
    assert isinstance(naming, dict)
    for line in naming["text"]:
        out.print(line, markup=False)
    model = info.get("model")
    if isinstance(model, dict):
        moves = ", ".join(
            f"{m['label']} ({m['dmp']}, {m['frames']} frames at {m['fps']:g} fps)" for m in model["movements"]
        )
        out.print(f"model {model['kind']} on {len(model['channels'])} channels, {model['steps']} training steps: {moves}")
        coding = model.get("rotation_coding")
        if isinstance(coding, dict):
            out.print(
                f"rotations of {len(coding['joints'])} joints modelled as rotation vectors (degrees): "
                + " ".join(coding["joints"]),
                markup=False,
            )
        if not info["motions"]:
            return
    from rich.table import Column

    motions = info["motions"]
    assert isinstance(motions, list)
    longest = max((len(m["name"]) for m in motions), default=6)
    # names whole, however narrow the terminal: the source path folds onto more lines instead
    table = Table(Column("motion", no_wrap=True, min_width=longest), "frames", "fps", "seconds", "label",
                  "channels", Column("source", overflow="fold"))  # fmt: skip
    for m in motions:
        table.add_row(
            m["name"], str(m["frames"]), f"{m['fps']:g}", f"{m['seconds']:.2f}", m["label"] or "",
            str(m["channels"]), m["source"] or "",
        )
    out.print(table)


@app.command("export-amc")
@command
def export_amc_cmd(
    file: Annotated[Path, typer.Argument(help="A mocapdmp HDF5 file that holds motions.")],
    out_path: Annotated[Path, typer.Option("--out", help="AMC file to write.", metavar="FILE")],
    motion: Annotated[
        Optional[str], typer.Option("--motion", help="Motion name (may be left out if the file holds one).", metavar="MOTION")
    ] = None,
    asf_out: Annotated[
        Optional[Path], typer.Option("--asf-out", help="Also write the skeleton's ASF here.", metavar="FILE.asf")
    ] = None,
    force: ForceOption = False,
) -> None:
    """Write a motion as a viewer-ready AMC file (and its ASF)."""
    from ..services import export_amc

    result = export_amc(file, motion=motion, out=out_path, asf_out=asf_out, force=force)
    say(f"wrote {result.amc} ({result.frames} frames, {result.fps:g} fps)")
    if result.asf is not None:
        say(f"wrote {result.asf}")


# Every command, in the order ``mocapdmp --help`` lists them, and the module
# of this package that defines it: a command line that names one command
# imports only that module, and typer builds only that command.
COMMANDS = {
    "import-amc": "commands",
    "import-bvh": "commands",
    "info": "commands",
    "export-amc": "commands",
    "evaluate": "models_cmds",
    "generate": "models_cmds",
    "interpolate": "models_cmds",
    "export-bvh": "models_cmds",
    "export-mjcf": "dynamics_cmds",
    "reconstruct": "models_cmds",
    "stream": "stream_cmd",
    "demo": "demo_cmds",
    "fetch-cmu": "demo_cmds",
    "plot": "show_cmds",
    "render": "show_cmds",
    "train": "train_cmd",
    "sweep": "sweep_cmd",
}


def load_commands(names: Iterable[str]) -> None:
    """Import the modules that define the commands ``names`` (registering them on :data:`app`)."""
    from .help import use_metavar_help

    for module in dict.fromkeys(COMMANDS[name] for name in names):
        importlib.import_module(f".{module}", __package__)
    use_metavar_help(app)


def full_app() -> typer.Typer:
    """:data:`app` with every command, in the order of :data:`COMMANDS`."""
    load_commands(COMMANDS)
    order = list(COMMANDS)
    app.registered_commands.sort(key=lambda info: order.index(info.name or ""))
    return app


def only_the_command(argv: list[str]) -> typer.Typer:
    """The app with just the command ``argv`` names (all of them for ``--help``, a typo, or none).

    Typer builds every registered command's parameters before it runs one;
    importing and building only the one asked for keeps a command that
    reads and writes a file quick to start.
    """
    wanted = next((a for a in argv if not a.startswith("-")), None)
    if wanted not in COMMANDS:
        return full_app()
    load_commands([wanted])
    single = copy.copy(app)
    single.registered_commands = [info for info in app.registered_commands if info.name == wanted]
    return single


def run() -> None:
    """Run the app on ``sys.argv``: every failure outside a command body is one line too."""
    try:
        only_the_command(sys.argv[1:])()
    except SystemExit as exc:
        if exc.code == 130 and not _common.reported:  # Ctrl-C while typer parsed the command line
            error_line(interrupted_message())
        raise
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - typer building the commands, or a bug outside a command body
        error_line(unexpected_message(exc))
        sys.exit(1)
