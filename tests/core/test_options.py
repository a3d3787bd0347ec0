"""Typed options from text: ranges in field metadata (``bounded``), checked where options are built."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from mocapdmp.core import ConfigError
from mocapdmp.core.options import bounded, build, check_bounds, check_value


@dataclass(frozen=True)
class Settings:
    rate: float = bounded(0.5, above=0, max=1)
    count: int = bounded(3, min=1)
    sizes: tuple[int, ...] = bounded((4, 2), min=1)
    scale: float | None = bounded(None, min=0)
    name: str = "x"
    free: float = -7.0


WHAT = "option of method m"


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"rate": "0"}, "rate: expected a finite number > 0 and <= 1, got 0.0"),
        ({"rate": "1.01"}, "rate: expected a finite number > 0 and <= 1, got 1.01"),
        ({"rate": "nan"}, "rate: expected a finite number > 0 and <= 1, got nan"),
        ({"count": "0"}, "count: expected a whole number >= 1, got 0"),
        ({"sizes": "4,0"}, "sizes: expected a whole number >= 1, got 0"),
        ({"scale": "-inf"}, "scale: expected a finite number >= 0, got -inf"),
        ({"scale": "inf"}, "scale: expected a finite number >= 0, got inf"),
    ],
)
def test_values_outside_their_range_are_refused(values, message):
    with pytest.raises(ConfigError) as info:
        build(Settings, values, what=WHAT)
    assert str(info.value) == f"{WHAT} {message}"


def test_values_inside_their_range_and_unbounded_fields_pass():
    got = build(Settings, {"rate": "1", "count": "1", "sizes": "1,9", "scale": "0", "free": "-1e9", "name": "y"}, what=WHAT)
    assert got == Settings(rate=1.0, count=1, sizes=(1, 9), scale=0.0, name="y", free=-1e9)
    assert build(Settings, {"scale": "none"}, what=WHAT).scale is None
    check_bounds(Settings(), what=WHAT)  # the defaults are in range


def test_an_instance_is_checked_field_by_field():
    with pytest.raises(ConfigError, match=f"^{WHAT} count: expected a whole number >= 1, got -3$"):
        check_bounds(Settings(count=-3), what=WHAT)


def test_metadata_without_bounds_or_with_none_bounds_checks_nothing():
    # TrainConfig's fields carry "min": None where they have no minimum
    check_value(-5, {"min": None, "help": "x"}, what="--set a")
    check_value(float("nan"), {}, what="--set a")
    check_value(True, {"min": 5}, what="--set a")  # a flag is no number
    with pytest.raises(ConfigError, match="--set a: expected a whole number >= 1, got 0"):
        check_value(0, {"min": 1, "help": "x"}, what="--set a")
