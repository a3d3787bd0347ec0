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

from ..core.errors import ConfigError, UnknownNameError
from ..core.options import coerce, optional_inner, split_pairs
from ..models.config import ALIASES, Alias, Setting, TrainConfig, unset_word
from . import _common
from ._common import command, err, out
from .commands import app
from .models_cmds import FPS_HELP, InputsArg, show_notes, split_names

PREFIX = "set_"
ALIAS_PREFIX = "alias_"


def escape(text: str) -> str:
    """Square brackets as text, not rich markup (``rich.markup.escape``, without importing rich)."""
    return text.replace("[", "\\[")


IO_PANEL, SETTINGS_PANEL = "Inputs and output", "Settings: files and single keys"
BRIEF: dict[str, tuple[str, str]] = {
    "model": ("Model", "Model kind: {model_kinds}."),
    "dmp_type": ("Model", "DMPs: auto (rhythmic where every demonstration repeats), rhythmic or discrete."),
    "n_bases": ("Model", "Basis functions per DMP (auto: 40 discrete, 20 per cycle rhythmic)."),
    "latent": ("Model", "Latent size."),
    "layers": ("Model", "Encoder sizes ending in the latent size, e.g. 60,42,25,5."),
    "root": ("Model", "learned (the root travels, a DMP of its own) or in-place."),
    "channels": ("Model", "Bones, channels or groups to model (default: the joints)."),
    "steps": ("Training", "Most training steps (it stops earlier on a plateau)."),
    "noise": ("Training", "Denoising: masking, gaussian, salt-pepper or limbs."),
    "noise_level": ("Training", "Its probability (std for gaussian)."),
    "dmp_share": ("Training", "Closed-form DMP weights per movement or per demo."),
    "sparsity": ("Training", "L1 weight of the latent (sparse AE-DMP)."),
    "force_weight": ("Training", "aedmp-observer: weight of the forcing error."),
    "seed": ("Training", "Random seed."),
    "device": ("Training", "cpu, cuda or auto."),
    "threads": ("Training", "CPU threads (auto: from the size and free cores)."),
}
"""The settings ``train --help`` shows, by panel, with a short help; ``--help-all`` shows every one in full."""
SECTION_PANELS = {"model": "Model", "data": "Data", "dmp": "DMP", "network": "Network", "training": "Training",
                  "noise": "Denoising", "runtime": "Runtime"}  # fmt: skip
FULL_HELP: dict[str, tuple[str, str]] = {}
"""Parameter name: (panel, help) as ``--help-all`` shows it (filled by :func:`_parameter`)."""


def _bracket(s: Setting) -> str:
    """``[dmp.basis; default: auto]``: the setting's key in a --config file and --set, and its default."""
    default = s.default
    if default is None:
        default = unset_word(s)
    elif default == ():
        default = "[]"
    elif isinstance(default, bool):
        default = "on" if default else "off"
    return escape(f" [{s.dotted}; default: {default}]")


def _help(s: Setting, *, full: bool) -> str:
    if not full and s.name in BRIEF:
        text = BRIEF[s.name][1]
    else:
        text = "Model kind: {model_kinds}." if s.name == "model" else s.help
        if s.choices and not _choice_metavar(s).count("|"):
            text += f" One of: {', '.join(s.choices)}."
    return text + _bracket(s)


def _choice_metavar(s: Setting) -> str:
    shown = "|".join(s.choices)
    return shown if len(shown) <= 12 else ("KIND" if s.dotted.endswith(".kind") else "NAME")


def _parameter(s: Setting) -> inspect.Parameter:
    """A keyword parameter with a typer option for one setting (default None: not given).

    ``train --help`` shows the settings of :data:`BRIEF`; the others are
    hidden until ``--help-all`` (:func:`show_all`).
    """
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
        extra["metavar"] = s.metavar or (_choice_metavar(s) if s.choices else "VALUE")
        if s.min is not None:
            extra["min"] = s.min
    panel = BRIEF[s.name][0] if s.name in BRIEF else SECTION_PANELS[s.dotted.split(".")[0]]
    FULL_HELP[PREFIX + s.name] = (SECTION_PANELS[s.dotted.split(".")[0]], _help(s, full=True))
    option = typer.Option(*names, help=_help(s, full=False), show_default=False, rich_help_panel=panel,
                          hidden=s.name not in BRIEF, **extra)  # fmt: skip
    return inspect.Parameter(PREFIX + s.name, inspect.Parameter.KEYWORD_ONLY, annotation=Annotated[kind, option], default=None)


def _alias_parameter(a: Alias) -> inspect.Parameter:
    """A ``--name/--no-name`` flag for an older name of a setting (:data:`mocapdmp.models.config.ALIASES`)."""
    on, off = (dict(a.values)[flag] for flag in (True, False))
    text = escape(f"{a.help} [{a.target} = \"{on}\" or \"{off}\"]")
    name = ALIAS_PREFIX + a.dotted.replace(".", "_")
    FULL_HELP[name] = (SECTION_PANELS[a.target.split(".")[0]], text)
    option = typer.Option(f"{a.cli}/--no-{a.cli[2:]}", help=text, show_default=False, rich_help_panel="Model")
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, annotation=Annotated[Optional[bool], option], default=None)


def show_all(ctx: typer.Context, value: bool) -> None:
    """``--help-all``: the help with every setting, in full, by section of the configuration file."""
    if not value or ctx.resilient_parsing:
        return
    for p in ctx.command.params:
        if p.name in FULL_HELP:
            panel, text = FULL_HELP[p.name]
            p.help, p.hidden = text, False
            p.rich_help_panel = panel  # type: ignore[attr-defined]
    typer.echo(ctx.get_help())
    raise typer.Exit()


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
        pairs = split_pairs(overrides or [], option="--set")
        if pairs:
            config = config.with_values(pairs, what="--set")
        _check_names(config, [*given, *pairs])
    except (ConfigError, UnknownNameError) as exc:  # a value or a key the command line got wrong: a usage error
        raise typer.BadParameter(exc.message) from None
    return config


def _check_names(config: TrainConfig, keys: list[str]) -> None:
    """Refuse a name outside a setting's choices (or an unknown model kind) among the settings ``keys`` set."""
    from ..models.registry import model_kinds

    table = TrainConfig.by_dotted()
    aliases = {a.dotted: a.target for a in ALIASES}
    for key in keys:
        dotted = aliases.get(TrainConfig.canonical_key(key), TrainConfig.canonical_key(key))
        s = table.get(dotted)
        if s is None:
            continue
        value = getattr(config, s.name)
        valid = model_kinds() if s.name == "model" else s.choices
        if valid and value is not None and value not in valid:
            raise UnknownNameError(f"{s.cli} ({s.dotted})", value, valid)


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
    out_path: Annotated[Path, typer.Option("--out", help="Checkpoint file (HDF5) to write.", metavar="FILE",
                                           rich_help_panel=IO_PANEL)],
    config_file: Annotated[
        Optional[Path], typer.Option("--config", help="Settings from a TOML file (info --config writes one).",
                                     metavar="FILE.toml", rich_help_panel=SETTINGS_PANEL)
    ] = None,
    overrides: Annotated[
        Optional[list[str]], typer.Option("--set", help="Change one setting by its key (repeat), e.g. dmp.basis=20.",
                                          metavar="KEY=VALUE", rich_help_panel=SETTINGS_PANEL)
    ] = None,
    motions: Annotated[Optional[list[str]], typer.Option("--motions", help="Train on these motions (comma-separated).",
                                                          metavar="NAMES", rich_help_panel=IO_PANEL)] = None,
    label: Annotated[
        Optional[str], typer.Option("--label", help="Train on the motions with this label (AMC or BVH inputs: their "
                                    "label).", metavar="LABEL", rich_help_panel=IO_PANEL)
    ] = None,
    resume: Annotated[
        Optional[Path], typer.Option("--resume", help="Continue training this checkpoint (--steps more).", metavar="FILE",
                                     rich_help_panel=IO_PANEL)
    ] = None,
    asf: Annotated[Optional[Path], typer.Option("--asf", help="Skeleton of AMC inputs.", metavar="FILE.asf",
                                                rich_help_panel=IO_PANEL)] = None,
    fps: Annotated[Optional[float], typer.Option("--fps", min=0.001, help=FPS_HELP, metavar="FPS",
                                                 rich_help_panel=IO_PANEL)] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing checkpoint.", rich_help_panel=IO_PANEL)] = False,
    help_all: Annotated[
        bool, typer.Option("--help-all", help="Show every setting, in full, and exit.", callback=show_all, is_eager=True,
                           expose_value=False, rich_help_panel=SETTINGS_PANEL)
    ] = False,
    **settings: Any,
) -> None:
    """Train a model on motions and write its checkpoint.

    Every setting is an option and a key of a --config file, shown in brackets with its default (--set KEY=VALUE changes one key): --help shows the common ones, --help-all every one.

    Ctrl-C stops training and still writes a valid checkpoint; continue it with --resume.
    """
    from ..services import load_model, load_motions, resume_config, train_to_file
    from ..services.inputs import unlabelled_note

    previous = None
    if resume is not None:
        if config_file is not None or overrides:
            raise typer.BadParameter("--resume continues a checkpoint with its own settings: --config and --set do not apply")
        previous = load_model(resume)
        config = resume_config(previous, steps=settings.get(PREFIX + "steps"), device=settings.get(PREFIX + "device"))
        config = config.replace(threads=settings.get(PREFIX + "threads"))
    else:
        config = config_from_options(settings, config_file=config_file, overrides=overrides)
    read: list[str] = []
    data = load_motions(inputs, asf=asf, fps=fps, label=label, motions=split_names(motions), select_label=label,
                        notes=read)  # fmt: skip
    show_notes([*read, *unlabelled_note(data)])
    from .models_cmds import TrainingBar

    with TrainingBar() as bar:
        result = train_to_file(data, config, out_path, force=force, progress=bar, resume=previous)
    m = result.model
    show_notes(m.notes)
    labels = ", ".join(f"{mv.label} ({plural(len(mv.names), 'demo')}, {mv.dmp.n_frames_} frames)"
                       for mv in m.movements.values())  # fmt: skip
    trained = m.history.get("total") is not None  # a network: its steps count (a DMP-only kind has none)
    done = m.training.steps_done if trained else None
    planned = (previous.training.steps_done if previous is not None else 0) + m.config.steps
    if done is not None and not result.interrupted and done < planned:
        show_notes([f"training stopped early, after {done} of {planned} steps: the loss had stopped improving "
                    "(--plateau and --patience set when; L-BFGS also stops once it converges)"])  # fmt: skip
    out.print(f"trained {m.kind} on {len(m.channels)} channels in {result.seconds:.1f} s: {labels}")
    if m.history.get("total") is not None and len(m.history["total"]):
        last = {k: float(v[-1]) for k, v in m.history.items()}
        out.print("final loss: " + ", ".join(f"{k} {v:.4g}" for k, v in last.items()))
    out.print(f"wrote {result.path}")
    if result.interrupted:
        given = [(o, v) for o, v in (("--asf", asf), ("--fps", fps), ("--label", label)) if v is not None]
        given += [("--motions", ",".join(split_names(motions)))] if motions else []
        again = " ".join([*inputs, *(f"{o} {v:g}" if isinstance(v, float) else f"{o} {v}" for o, v in given),
                          "--resume", str(out_path), "--steps", str(max(planned - (done or 0), 1)), "--out", "MORE.h5"])  # fmt: skip
        err.print(f"stopped by Ctrl-C after {done} of {planned} steps: {out_path} is a valid checkpoint of the model "
                  f"trained so far; continue it with: mocapdmp train {again}", style="yellow", markup=False)  # fmt: skip
        _common.reported = True  # this is the command's last word: no "error: interrupted" after it
        raise typer.Exit(130)


def plural(n: int, word: str) -> str:
    """``1 demo``, ``2 demos``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def _register() -> None:
    """Give ``train_cmd`` one generated option per setting and register it as ``train``."""
    signature = inspect.signature(train_cmd, eval_str=True)
    fixed = [p for p in signature.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
    params = fixed + [_parameter(s) for s in TrainConfig.settings()] + [_alias_parameter(a) for a in ALIASES]

    @functools.wraps(train_cmd)
    def wrapper(**kwargs: Any) -> None:
        named = {p.name: kwargs.pop(p.name) for p in fixed if p.name in kwargs}
        return train_cmd(**named, **kwargs)

    wrapper.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    del wrapper.__wrapped__  # typer must see the generated signature, not the original one
    app.command("train")(command(wrapper))


_register()
