"""Help pages that show metavars, not Python type names.

Typer labels every parameter with its Python type (``<bool>`` on a flag,
``<list[Path]>`` on an argument) and writes required arguments as
``{files}...``. :class:`Command` makes every command of the app show the
metavar a user types instead: nothing for flags, ``FILE...`` for arguments,
the declared metavar (or one derived from the type) for options. Help
texts may name the registered model kinds and reconstruction methods as
``{model_kinds}`` and ``{methods}``: they are filled in when the command is
built, so a kind registered at run time is listed too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, get_args, get_origin

import typer
from typer.core import TyperArgument, TyperCommand, TyperOption

from ..models.reconstruction.registry import METHODS
from ..models.registry import model_kinds

_BY_TYPE = {int: "N", float: "NUMBER", str: "TEXT", Path: "PATH"}


def _no_type(ctx: Any) -> None:
    return None


class Command(TyperCommand):
    """A Typer command whose help shows metavars (see the module docstring)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        names = {"{model_kinds}": ", ".join(model_kinds()), "{methods}": ", ".join(METHODS)}
        for p in self.params:
            for token, text in names.items():
                if p.help and token in p.help:
                    p.help = p.help.replace(token, text)
            if isinstance(p, TyperArgument):
                label = p.metavar or p.name.upper()
                if p.nargs != 1 and not label.endswith("..."):
                    label += "..."
                p.metavar = label
                p.display_type_rich = _no_type  # type: ignore[method-assign]
                p._usage_display_name = lambda label=label: label  # type: ignore[method-assign]
            elif isinstance(p, TyperOption):
                if p.is_flag:
                    p.display_type_rich = _no_type  # type: ignore[method-assign]
                    p.show_default = False
                elif p.metavar is None:
                    annotation = getattr(p.type_descriptor, "annotation", None)
                    args = get_args(annotation) if get_origin(annotation) is list else ()
                    p.metavar = _BY_TYPE.get(args[0] if args else annotation, "VALUE")

    def get_help_option(self, ctx: Any) -> Any:
        option = super().get_help_option(ctx)
        if option is not None:
            option.display_type_rich = _no_type
        return option


def use_metavar_help(app: typer.Typer) -> None:
    """Make every registered command of ``app`` a :class:`Command`."""
    for info in app.registered_commands:
        if info.cls in (None, TyperCommand):
            info.cls = Command
