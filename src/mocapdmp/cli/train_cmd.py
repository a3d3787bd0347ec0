"""``mocapdmp train``: its settings options generated from :class:`mocapdmp.models.TrainConfig`.

Every field of the configuration becomes one option (name, type, default and
help from the field), so the command, configuration files (``--config``),
dotted overrides (``--set dmp.basis=20``) and ``info --config`` cannot drift
apart. Precedence: the defaults, then the file, then the options given, then
``--set``.
"""

from __future__ import annotations

import functools
import inspect
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..core.errors import ConfigError
from ..core.options import coerce, optional_inner, split_pairs
from ..models.config import ALIASES, Alias, Setting, TrainConfig
from ._common import command, err, out
from .commands import ForceOption, app
from .models_cmds import AsfOption, FpsInOption, InputsArg, show_notes, split_names

PREFIX = "set_"
ALIAS_PREFIX = "alias_"


def escape(text: str) -> str:
    """Square brackets as text, not rich markup (``rich.markup.escape``, without importing rich)."""
    return text.replace("[", "\\[")


def _help(s: Setting) -> str:
    text = "Model kind: {model_kinds}." if s.name == "model" else s.help
    default = s.default
    if default is None or default == ():
        return text + escape(f" [in a --config file: {s.dotted}]")
    if isinstance(default, bool):
        default = "on" if default else "off"
    return text + escape(f" [default: {default}; in a --config file: {s.dotted}]")


def _parameter(s: Setting) -> inspect.Parameter:
    """A keyword parameter with a typer option for one setting (default None: not given)."""
    inner = optional_inner(s.annotation)
    names = [s.cli]
    extra: dict[str, Any] = {}
    if inner is bool:
        names = [f"{s.cli}/--no-{s.cli[2:]}"]
        kind: Any = Optional[bool]
    elif getattr(inner, "__origin__", None) is tuple:
        # a list of names (--channels a,b --channels c) or of sizes (--layers 60,42,25,5)
        kind = Optional[list[str]] if s.name == "channels" else Optional[str]
        extra["metavar"] = s.metavar or "LIST"
    else:
        kind = Optional[inner]
        extra["metavar"] = s.metavar or ("|".join(s.choices) if s.choices else "VALUE")
        if s.min is not None:
            extra["min"] = s.min
    option = typer.Option(*names, help=_help(s), show_default=False, **extra)
    return inspect.Parameter(PREFIX + s.name, inspect.Parameter.KEYWORD_ONLY, annotation=Annotated[kind, option], default=None)


def _alias_parameter(a: Alias) -> inspect.Parameter:
    """A ``--name/--no-name`` flag for an older name of a setting (:data:`mocapdmp.models.config.ALIASES`)."""
    option = typer.Option(f"{a.cli}/--no-{a.cli[2:]}", help=escape(a.help + f" [in a --config file: {a.dotted}]"),
                          show_default=False)  # fmt: skip
    name = ALIAS_PREFIX + a.dotted.replace(".", "_")
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, annotation=Annotated[Optional[bool], option], default=None)


def config_from_options(
    values: dict[str, Any], *, config_file: Path | None = None, overrides: list[str] | None = None, base: TrainConfig | None = None
) -> TrainConfig:
    """The configuration the options describe (see the module docstring for the precedence)."""
    config = base or TrainConfig()
    if config_file is not None:
        config = config.with_file(read_toml(config_file), path=str(config_file))
    given: dict[str, Any] = {}
    try:
        for s in TrainConfig.settings():
            value = values.get(PREFIX + s.name)
            if value is None:
                continue
            if s.name == "channels":
                value = split_names(value)
            given[s.dotted] = coerce(value, s.annotation, what=s.cli)
        for a in ALIASES:
            flag = values.get(ALIAS_PREFIX + a.dotted.replace(".", "_"))
            if flag is None:
                continue
            value = dict(a.values)[flag]
            if given.get(a.target, value) != value:
                raise ConfigError(f"{a.cli if flag else '--no-' + a.cli[2:]} contradicts the {a.target} option given")
            given[a.target] = value
        config = config.with_values(given, what="option")
        if overrides:
            config = config.with_values(split_pairs(overrides, option="--set"), what="--set")
    except ConfigError as exc:  # a value of the wrong type on the command line is a usage error
        raise typer.BadParameter(exc.message) from None
    return config


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML configuration file; a clear error for a missing or malformed one."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        return tomllib.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: not a valid TOML file ({exc})") from None


def train_cmd(
    inputs: InputsArg,
    out_path: Annotated[Path, typer.Option("--out", help="Checkpoint file (HDF5) to write.", metavar="MODEL.h5")],
    config_file: Annotated[
        Optional[Path], typer.Option("--config", help="Settings from a TOML file (sections as in info --config).", metavar="FILE.toml")
    ] = None,
    overrides: Annotated[
        Optional[list[str]], typer.Option("--set", help="Change one setting: SECTION.KEY=VALUE (repeat), e.g. dmp.basis=20.", metavar="KEY=VALUE")
    ] = None,
    motions: Annotated[Optional[list[str]], typer.Option("--motions", help="Train on these motions (comma-separated).", metavar="NAMES")] = None,
    label: Annotated[
        Optional[str], typer.Option("--label", help="Train on the motions with this label (AMC inputs: their label).", metavar="LABEL")
    ] = None,
    resume: Annotated[
        Optional[Path], typer.Option("--resume", help="Continue training this checkpoint (--steps more).", metavar="MODEL.h5")
    ] = None,
    asf: AsfOption = None,
    fps: FpsInOption = None,
    force: ForceOption = False,
    **settings: Any,
) -> None:
    """Train a model on motions and write its checkpoint.

    Ctrl-C stops training and still writes a valid checkpoint; continue it with --resume.
    """
    from ..services import load_model, load_motions, resume_config, train_to_file

    previous = None
    if resume is not None:
        if config_file is not None or overrides:
            raise ConfigError("--resume continues a checkpoint with its own settings: --config and --set do not apply")
        previous = load_model(resume)
        config = resume_config(previous, steps=settings.get(PREFIX + "steps"), device=settings.get(PREFIX + "device"))
        config = config.replace(threads=settings.get(PREFIX + "threads"))
    else:
        config = config_from_options(settings, config_file=config_file, overrides=overrides)
    data = load_motions(inputs, asf=asf, fps=fps, label=label, motions=split_names(motions), select_label=label)
    from .models_cmds import TrainingBar

    with TrainingBar() as bar:
        result = train_to_file(data, config, out_path, force=force, progress=bar, resume=previous)
    m = result.model
    show_notes(m.notes)
    labels = ", ".join(f"{mv.label} ({len(mv.names)} demos, {mv.dmp.n_frames_} frames)" for mv in m.movements.values())
    if result.interrupted:
        err.print(
            f"interrupted after {getattr(m, 'steps_done', 0)} steps; the checkpoint holds the model so far "
            f"(continue with --resume {out_path})",
            style="yellow",
            markup=False,
        )
    out.print(f"trained {m.kind} on {len(m.channels)} channels in {result.seconds:.1f} s: {labels}")
    if m.history.get("total") is not None and len(m.history["total"]):
        last = {k: float(v[-1]) for k, v in m.history.items()}
        out.print("final loss: " + ", ".join(f"{k} {v:.4g}" for k, v in last.items()))
    out.print(f"wrote {result.path}")
    if result.interrupted:
        raise typer.Exit(130)


def _register() -> None:
    """Give ``train_cmd`` one generated option per setting and register it as ``train``."""
    signature = inspect.signature(train_cmd, eval_str=True)
    fixed = [p for p in signature.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
    params = fixed + [_parameter(s) for s in TrainConfig.settings()] + [_alias_parameter(a) for a in ALIASES]

    @functools.wraps(train_cmd)
    def wrapper(**kwargs: Any) -> None:
        named = {p.name: kwargs.pop(p.name) for p in fixed}
        return train_cmd(**named, **kwargs)

    wrapper.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    del wrapper.__wrapped__  # typer must see the generated signature, not the original one
    app.command("train")(command(wrapper))


_register()
