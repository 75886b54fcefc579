"""Scripted demonstrators: privileged policies that read the object state.

Each demonstrator declares the task it demonstrates with :func:`demonstrates` beside its class;
:func:`demonstrators` imports the modules listed in :data:`MODULES` and returns task id ->
``"package.module:Class"`` (what ``lfd-demos record`` and the leaderboard's oracle use).
"""

from __future__ import annotations

import importlib
from typing import Callable

#: The modules holding a task's demonstrator (importing one declares it).
MODULES = ("overhand", "figure_eight", "double_overhand", "square_knot", "clove_hitch", "shirt_fold", "plate_pick")

_DEMONSTRATORS: dict[str, str] = {}


def demonstrates(task_id: str) -> Callable[[type], type]:
    """Class decorator: the decorated class is ``task_id``'s scripted demonstrator."""

    def declare(cls: type) -> type:
        spec = f"{cls.__module__}:{cls.__name__}"
        old = _DEMONSTRATORS.get(task_id)
        if old is not None and old != spec:
            raise ValueError(f"{task_id} has two demonstrators: {old} and {spec}")
        _DEMONSTRATORS[task_id] = spec
        return cls

    return declare


def demonstrators() -> dict[str, str]:
    """Task id -> the spec of its scripted demonstrator, in the catalogue's task order."""
    for m in MODULES:
        importlib.import_module(f"policies.scripted.{m}")
    from lfd_env import catalogue

    order = {t: i for i, t in enumerate(catalogue.ids())}
    return dict(sorted(_DEMONSTRATORS.items(), key=lambda kv: order.get(kv[0], len(order))))
