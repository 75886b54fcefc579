"""Argparse types shared by ``lfd-demos`` and ``lfd-bench`` (benchmarks import policies, not the
other way round, so they live here)."""

from __future__ import annotations

import argparse
import json
from typing import Any


def json_object(text: str) -> dict[str, Any]:
    """An argparse type: a JSON object, e.g. ``'{"rolling_friction": 0}'``."""
    try:
        v = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not JSON: {e}") from None
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError(f"a JSON object expected, got {text!r}")
    return v
