"""Typed options from text: ``key=value`` pairs into frozen dataclasses.

One piece serves every place a user sets named values as text: the
reconstruction methods' ``--option prior=5``, the training configuration's
``--set dmp.basis=20`` and its TOML file. The target types come from the
dataclass's annotations (``int``, ``float``, ``bool``, ``str``, optional
versions of those and tuples of them), so a typo or a wrong type is one
clear error that lists the valid names. A field may carry bounds in its
metadata (:func:`bounded`: ``min``, ``above``, ``max``); :func:`build` and
:func:`check_bounds` refuse a value outside them, naming the setting.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any, TypeVar

from .errors import ConfigError, UnknownNameError

T = TypeVar("T")

_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


BOUNDS = ("min", "above", "max")
"""Field-metadata keys of a range: ``min`` <= value, ``above`` < value, value <= ``max``."""


def bounded(default: Any, *, min: float | None = None, above: float | None = None, max: float | None = None) -> Any:
    """A dataclass field with a default and a range (see :data:`BOUNDS`); a bounded float must also be finite."""
    limits = {k: v for k, v in (("min", min), ("above", above), ("max", max)) if v is not None}
    return dataclasses.field(default=default, metadata=limits)


def _limits(meta: Mapping[str, Any]) -> dict[str, float]:
    return {k: meta[k] for k in BOUNDS if meta.get(k) is not None}


def _range_text(limits: Mapping[str, float]) -> str:
    signs = {"min": ">=", "above": ">", "max": "<="}
    return " and ".join(f"{signs[k]} {v:g}" for k, v in limits.items())


def check_value(value: Any, meta: Mapping[str, Any], *, what: str) -> None:
    """Refuse ``value`` (a number or a tuple of them) outside the range in field metadata ``meta``.

    None passes, and so does any value of a field without a range (a bound
    that is None counts as absent, as in :class:`mocapdmp.models.TrainConfig`'s
    fields).
    """
    limits = _limits(meta)
    if value is None or not limits:
        return
    for v in value if isinstance(value, tuple) else (value,):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        ok = isinstance(v, int) or math.isfinite(v)
        ok = ok and v >= limits.get("min", -math.inf) and v > limits.get("above", -math.inf)
        if not (ok and v <= limits.get("max", math.inf)):
            kind = "a whole number" if isinstance(v, int) else "a finite number"
            raise ConfigError(f"{what}: expected {kind} {_range_text(limits)}, got {v!r}")


def check_bounds(obj: Any, *, what: str) -> None:
    """Refuse a dataclass instance any of whose fields lies outside its range (``what``: e.g. ``option of method latent``)."""
    for f in dataclasses.fields(obj):
        check_value(getattr(obj, f.name), f.metadata, what=f"{what} {f.name}")


def split_pairs(items: Iterable[str], *, option: str) -> dict[str, str]:
    """``["a=1", "b=x"]`` to ``{"a": "1", "b": "x"}``; a malformed item is a :class:`ConfigError`."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option} {item!r}: expected KEY=VALUE, e.g. {option} prior=5")
        out[key.strip()] = value.strip()
    return out


def field_types(cls: type) -> dict[str, Any]:
    """The resolved annotation of every field of dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _optional(annotation: Any) -> tuple[Any, bool]:
    """``X | None`` to ``(X, True)``; anything else to ``(annotation, False)``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(annotation)) == 2:
            return args[0], True
    return annotation, False


def optional_inner(annotation: Any) -> Any:
    """The type inside ``X | None`` (``X`` itself otherwise)."""
    return _optional(annotation)[0]


def coerce(value: Any, annotation: Any, *, what: str) -> Any:
    """``value`` (text, or a number/bool/list from a TOML file) as the type ``annotation``.

    Raises
    ------
    ConfigError
        Naming ``what`` (e.g. ``--set dmp.basis``), the value and the expected type.
    """
    inner, optional = _optional(annotation)
    if optional and (value is None or (isinstance(value, str) and value.strip().lower() in ("none", "null", ""))):
        return None
    origin = typing.get_origin(inner)
    if origin is tuple:
        args = typing.get_args(inner)
        item = args[0] if args else str
        parts = value if isinstance(value, (list, tuple)) else [p for p in str(value).split(",") if p.strip()]
        return tuple(coerce(p, item, what=what) for p in parts)
    try:
        if inner is bool:
            if isinstance(value, bool):
                return value
            text = str(value).strip().lower()
            if text in _TRUE:
                return True
            if text in _FALSE:
                return False
            raise ValueError
        if inner is int:
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(str(value).strip()) if isinstance(value, str) else int(value)
        if inner is float:
            if isinstance(value, bool):
                raise ValueError
            return float(value)
        if inner is str:
            if not isinstance(value, str):
                raise ValueError
            return value
    except (TypeError, ValueError):
        name = getattr(inner, "__name__", str(inner))
        raise ConfigError(f"{what}: expected {'a whole number' if inner is int else 'a ' + name}, got {value!r}") from None
    raise ConfigError(f"{what}: values of type {inner} cannot be set from text")


def build(cls: type[T], values: Mapping[str, Any], *, what: str, base: T | None = None) -> T:
    """An instance of dataclass ``cls`` with ``values`` (text or plain values) over ``base`` or the defaults.

    Unknown names are an :class:`UnknownNameError` listing the valid ones; a
    value outside its field's range (:func:`bounded`) a :class:`ConfigError`.
    """
    types_ = field_types(cls)
    meta = {f.name: f.metadata for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, raw in values.items():
        if key not in types_:
            raise UnknownNameError(what, key, types_)
        kwargs[key] = coerce(raw, types_[key], what=f"{what} {key}")
        check_value(kwargs[key], meta[key], what=f"{what} {key}")
    if base is not None:
        return dataclasses.replace(base, **kwargs)  # type: ignore[type-var]
    return cls(**kwargs)
