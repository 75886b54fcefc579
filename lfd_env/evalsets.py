"""Evaluation sets: fixed start states of a task, shipped with the package.

Seeds alone do not define an evaluation: the same seeded perturbation can end in another state
on another CPU. An evaluation set stores the states themselves (the vectors of
:meth:`lfd_env.env.LfdEnv.get_state`), so that every policy on every machine starts its episodes
from the same states: ``env.reset(seed=s.seeds[i], options={"state": s.states[i]})``.

One HDF5 file per task (``assets/evalsets/<task id>.h5``), one group per set. ``lfd-bench
evalset make`` writes them (its recipes are in :mod:`benchmarks.evalset`); :func:`load` reads one.
"""

from __future__ import annotations

import datetime as _dt
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_NAME = "lfd-env-evalset"
FORMAT_VERSION = 1


class EvalSetError(ValueError):
    """An evaluation set file that is missing, corrupt, or lacks the set asked for."""


@dataclass
class EvalSet:
    """The start states of one evaluation set.

    Attributes:
        task_id: the task they belong to.
        name: the set's name, e.g. ``"table1-3cm"``.
        states: (N, state_size) float64 start states.
        seeds: (N,) reset seeds, one per state (the env's random stream during the episode).
        labels: per-state values, e.g. ``{"perturb": (N,)}`` (the perturbation distance, m).
        attrs: how the set was made (the command, its recipe, versions, date).
    """

    task_id: str
    name: str
    states: np.ndarray
    seeds: np.ndarray
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.states = np.asarray(self.states, dtype=np.float64)
        self.seeds = np.asarray(self.seeds, dtype=np.int64)
        if self.states.ndim != 2 or len(self.states) == 0:
            raise EvalSetError(f"evaluation set {self.name!r}: states must be a non-empty (N, size) array, "
                               f"got shape {self.states.shape}")
        if self.seeds.shape != (len(self.states),):
            raise EvalSetError(f"evaluation set {self.name!r}: {len(self.seeds)} seeds for {len(self.states)} states")
        if not np.all(np.isfinite(self.states)):
            raise EvalSetError(f"evaluation set {self.name!r}: states contain NaN or infinite values")
        for k, v in self.labels.items():
            if len(v) != len(self.states):
                raise EvalSetError(f"evaluation set {self.name!r}: label {k!r} has {len(v)} values for "
                                   f"{len(self.states)} states")

    def __len__(self) -> int:
        return len(self.states)


def default_path(task_id: str) -> Path:
    """The shipped file of ``task_id``'s evaluation sets."""
    from lfd_env.paths import asset_path

    return asset_path("evalsets") / f"{task_id}.h5"


def names(task_id: str, path: str | Path | None = None) -> list[str]:
    """The sets in ``task_id``'s file (empty if it has none)."""
    p = Path(path) if path is not None else _maybe_default(task_id)
    if p is None or not p.exists():
        return []
    import h5py

    with h5py.File(p, "r") as f:
        return sorted(f.keys())


def _maybe_default(task_id: str) -> Path | None:
    try:
        return default_path(task_id)
    except FileNotFoundError:  # no evalsets folder shipped
        return None


def load(task_id: str, name: str, path: str | Path | None = None) -> EvalSet:
    """The evaluation set ``name`` of ``task_id`` (from the shipped file, or ``path``).

    Raises:
        EvalSetError: no such file or set (naming the sets there are), a file of another task or
            format, or a damaged set.
    """
    import h5py

    p = Path(path) if path is not None else _maybe_default(task_id)
    if p is None or not p.exists():
        raise EvalSetError(f"no evaluation sets for {task_id} ({p}); make them with "
                           f"`lfd-bench evalset make --task {task_id}`")
    try:
        with h5py.File(p, "r") as f:
            if f.attrs.get("format") != FORMAT_NAME:
                raise EvalSetError(f"{p}: not an evaluation set file (format {f.attrs.get('format')!r})")
            if f.attrs.get("task_id") != task_id:
                raise EvalSetError(f"{p}: evaluation sets of {f.attrs.get('task_id')!r}, not {task_id!r}")
            if name not in f:
                raise EvalSetError(f"{p}: no evaluation set {name!r}; it has {sorted(f.keys()) or 'none'}")
            g = f[name]
            labels = {k[len("label_"):]: np.asarray(g[k]) for k in g if k.startswith("label_")}
            attrs = {k: _attr(v) for k, v in g.attrs.items()}
            return EvalSet(task_id, name, np.asarray(g["states"]), np.asarray(g["seeds"]), labels, attrs)
    except EvalSetError:
        raise
    except (OSError, KeyError, ValueError) as e:
        raise EvalSetError(f"{p}: cannot read evaluation set {name!r} ({type(e).__name__}: {e})") from e


def save(path: str | Path, evalset: EvalSet) -> Path:
    """Add ``evalset`` to the file at ``path`` (a set of the same name is replaced; the file is
    written to a temporary name and moved into place)."""
    import shutil

    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    if path.exists():
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT_NAME or f.attrs.get("task_id") != evalset.task_id:
                raise EvalSetError(f"{path}: holds no evaluation sets of {evalset.task_id}: not overwritten")
        shutil.copyfile(path, tmp)
    with h5py.File(tmp, "a") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["task_id"] = evalset.task_id
        if evalset.name in f:
            del f[evalset.name]
        g = f.create_group(evalset.name)
        g.create_dataset("states", data=evalset.states, compression="gzip", compression_opts=9, shuffle=True)
        g.create_dataset("seeds", data=evalset.seeds)
        for k, v in evalset.labels.items():
            g.create_dataset(f"label_{k}", data=np.asarray(v))
        g.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        for k, v in evalset.attrs.items():
            g.attrs[k] = v if isinstance(v, (str, int, float, bool, np.number)) else json.dumps(v)
    tmp.replace(path)
    return path


def _attr(v: Any) -> Any:
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, str) and v[:1] in "[{":
        try:
            return json.loads(v)
        except json.JSONDecodeError:
            return v
    return v.item() if isinstance(v, np.generic) else v


__all__ = ["EvalSet", "EvalSetError", "FORMAT_NAME", "FORMAT_VERSION", "default_path", "load", "names", "save"]
