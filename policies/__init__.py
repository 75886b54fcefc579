"""Agents that act in lfd_env through its public API.

A policy is constructed with the environment it acts in and has ``reset(seed=None)`` and
``act(observation) -> action``. :func:`make` loads any policy by ``"package.module:Class"``.
"""

from __future__ import annotations

import importlib
from typing import Any


def load_class(spec: str) -> Any:
    """The class named ``"package.module:Class"`` (not constructed).

    Raises:
        ValueError: if ``spec`` is malformed or the module has no such attribute.
        ImportError: if the module cannot be imported.
    """
    if not isinstance(spec, str) or spec.count(":") != 1:
        raise ValueError(f"policy spec must look like 'package.module:Class', got {spec!r}")
    mod_name, cls_name = spec.split(":")
    mod = importlib.import_module(mod_name)
    try:
        return getattr(mod, cls_name)
    except AttributeError:
        raise ValueError(f"module {mod_name!r} has no attribute {cls_name!r}") from None


def make(spec: str, env: Any, **kwargs: Any) -> Any:
    """Construct the policy named ``"package.module:Class"`` for ``env``.

    Raises:
        ValueError: if ``spec`` is malformed, or the class lacks ``reset``/``act``.
        ImportError: if the module cannot be imported.
    """
    cls = load_class(spec)
    policy = cls(env, **kwargs)
    for method in ("reset", "act"):
        if not callable(getattr(policy, method, None)):
            raise ValueError(f"{spec} has no {method}() method: a policy needs reset() and act()")
    return policy
