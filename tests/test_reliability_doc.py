"""docs/reliability.md is current with benchmarks/reliability.py, and every test it names exists."""

from __future__ import annotations

import importlib.util

from .helpers import ROOT


def load():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("reliability", ROOT / "benchmarks" / "reliability.py")
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def test_every_named_test_exists():
    rel = load()
    assert len(rel.test_ids()) > 30
    assert rel.missing_tests() == []


def test_page_is_current():
    rel = load()
    assert rel.table_text() in (ROOT / "docs" / "reliability.md").read_text()
