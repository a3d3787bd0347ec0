"""The vectorised AMC reader and the strict line reader agree on every input (values or the same error)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from mocapdmp.core import MocapDmpError
from mocapdmp.io import parse_amc, read_asf

from ..helpers import DATA
from .amc_strategies import amc_near_miss, amc_text

SKELETON = read_asf(DATA / "tiny.asf")


def outcome(data: bytes, strict: bool) -> tuple:
    try:
        m = parse_amc(data, SKELETON, fps=30, strict_lines=strict)
    except MocapDmpError as exc:
        return ("error", type(exc).__name__, str(exc))
    return ("values", m.values)


def assert_agree(data: bytes) -> tuple:
    fast, strict = outcome(data, False), outcome(data, True)
    assert fast[0] == strict[0], (data, fast, strict)
    if fast[0] == "values":
        np.testing.assert_array_equal(fast[1], strict[1])
    else:
        assert fast == strict
    return fast


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amc_text())
def test_valid_files_read_the_same(data):
    result = assert_agree(data)
    assert result[0] == "values", result


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amc_near_miss())
def test_near_misses_agree(data):
    assert_agree(data)


@pytest.mark.parametrize(
    "piece",
    [b"\x0b", b"\x0c", b"\x1c", b"\x1d", b"\x1e", b"\r"],
)
def test_control_characters_refused_by_both(tiny_amc, piece):
    """The inputs that once split the readers: each is refused by both, with its line."""
    data = tiny_amc.read_bytes().replace(b"ltibia 26.5", b"ltibia" + piece + b"26.5")
    result = assert_agree(data)
    assert result[0] == "error" and "line 11" in result[2], result


@pytest.mark.parametrize(
    ("tail", "refused"),
    [(b"\r", False), (b"\r\r", True), (b" \r\n\r", False), (b"\n\r\r\n", True), (b"\n\n", False),
     (b"\r\n \t\r\n", False), (b"\n\r", False), (b"\r \n", True)],
)  # fmt: skip
def test_carriage_returns_after_the_last_frame(tiny_amc, tail, refused):
    """A case hypothesis found: the fast reader once accepted a stray \\r after the last frame."""
    data = tiny_amc.read_bytes().rstrip(b"\n") + tail
    result = assert_agree(data)
    assert (result[0] == "error") == refused, (tail, result)
