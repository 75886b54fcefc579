"""Argparse types shared by ``lfd-demos`` and ``lfd-bench`` (benchmarks import policies, not the
other way round, so they live here)."""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from typing import Any


def named(name: str, f: Callable) -> Callable:
    """``f`` renamed ``name``: argparse uses a type's name in its error messages."""
    f.__name__ = name  # argparse names the type in its message: "invalid <name> value"
    return f


def integer(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"an integer >= {minimum} expected, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {v}")
        return v

    return named(f"integer >= {minimum}", parse)


def finite_float(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a number expected, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"a finite number expected, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"a number > 0 expected, got {text!r}")
    return v


def json_object(text: str) -> dict[str, Any]:
    """An argparse type: a JSON object, e.g. ``'{"rolling_friction": 0}'``."""
    try:
        v = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not JSON: {e}") from None
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError(f"a JSON object expected, got {text!r}")
    return v
