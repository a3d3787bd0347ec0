"""The stream command: frames from standard input filled one at a time, each written to standard output as it is computed."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.options import split_pairs
from ._common import command, fps_number, printable, say
from ._grammar import one_of
from .commands import app

INPUT = "Input"
METHOD = "Method"


@app.command("stream")
@command
def stream_cmd(
    model_path: Annotated[Path, typer.Argument(help="A checkpoint file.")],
    fps: Annotated[
        Optional[float], typer.Option("--fps", parser=fps_number, help="Frame rate of the stream (default: the "
                                      "model's).", metavar="FPS", rich_help_panel=INPUT)
    ] = None,
    missing: Annotated[
        Optional[list[str]],
        typer.Option("--missing", help="Bone, channel or group missing in every frame (repeat): its values are "
                     "ignored and filled.", metavar="NAME", rich_help_panel=INPUT),
    ] = None,
    bad_line: Annotated[
        str, typer.Option("--bad-line", help="A malformed line: skip (one message on stderr; its frame counts as "
                          "missing, so output line k is still frame k) or stop (exit 1).", metavar="skip|stop",
                          callback=one_of("skip", "stop"), rich_help_panel=INPUT)
    ] = "skip",
    label: Annotated[
        Optional[str], typer.Option("--label", help="The movement the frames show (needed by latent when the model "
                                    "knows several).", metavar="LABEL", rich_help_panel=METHOD)
    ] = None,
    method: Annotated[
        Optional[str], typer.Option("--method", help="One of: {methods} (default: latent), in its online form.",
                                    metavar="NAME", rich_help_panel=METHOD)
    ] = None,
    option: Annotated[
        Optional[list[str]], typer.Option("--option", help="A setting of the method's online form: KEY=VALUE (repeat).",
                                          metavar="KEY=VALUE", rich_help_panel=METHOD)
    ] = None,
    show_channels: Annotated[
        bool, typer.Option("--show-channels", help="Print the channels of a frame, in order, one a line, and exit.")
    ] = False,
) -> None:
    """Fill frames read from standard input, one a line, each from the frames before it, and write each as soon as it is computed.

    A line is the model's channels (--show-channels) as numbers separated by spaces (nan where missing), a JSON list of them (null where missing) or a JSON object by channel name (channels left out are missing); the filled frame comes back in the same form. Blank lines and lines starting with # are passed over. End of input or Ctrl-C (exit 130) ends the stream.
    """
    from ..services import load_model
    from ..services.online import Skipped, stream_channels, stream_frames, stream_tracker
    from .models_cmds import split_names

    model = load_model(model_path)
    if show_channels:
        for c in stream_channels(model):
            say(c)
        return
    tracker = stream_tracker(model, label=label, method=method, options=split_pairs(option or [], option="--option"),
                             fps=fps)  # fmt: skip
    out, err = sys.stdout, sys.stderr
    lines = iter(sys.stdin.readline, "")  # a line as soon as it arrives (no read-ahead)
    try:
        for event in stream_frames(tracker, lines, missing=split_names(missing), on_bad=bad_line):
            if isinstance(event, Skipped):
                err.write(printable(f"warning: {event.message}") + "\n")
                err.flush()
            else:
                out.write(event.line + "\n")
                out.flush()
    except BrokenPipeError:  # the reader has gone: nothing more to write to
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise typer.Exit(0) from None
