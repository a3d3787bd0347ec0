"""Implementations chosen by name: a table of ``name -> "module:Class"``, loaded on first use.

Model kinds and reconstruction methods are registered this way: adding one
is a module and one line in its table (or one :meth:`Registry.register`
call from elsewhere), and listing the names (for ``--help``) imports none
of them.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import UnknownNameError


class Registry(dict[str, str]):
    """A table of implementations: ``name -> "module:Class"``.

    Parameters
    ----------
    what
        What the names name (``model``, ``method``), for error messages.
    key
        The class attribute that holds an implementation's name (``kind``, ``name``).
    table
        The registered implementations.
    """

    def __init__(self, what: str, key: str, table: dict[str, str]) -> None:
        super().__init__(table)
        self.what, self.key = what, key

    def register(self, cls: type) -> type:
        """Register ``cls`` under its name (usable as a class decorator)."""
        self[getattr(cls, self.key)] = f"{cls.__module__}:{cls.__qualname__}"
        return cls

    def load(self, name: str) -> Any:
        """The class registered as ``name``; an unknown name lists the valid ones."""
        try:
            module, _, attr = self[name].partition(":")
        except KeyError:
            raise UnknownNameError(self.what, name, self) from None
        cls = getattr(importlib.import_module(module), attr)
        assert getattr(cls, self.key) == name, f"{self[name]} registers {self.what} {getattr(cls, self.key)!r}, not {name!r}"
        return cls
