"""The demonstration file format (HDF5) and its validating loader.

Layout (``h5py`` groups and datasets)::

    /                       attrs: format="lfd-env demonstrations", format_version=1, task_id,
                                   created, command, versions (JSON)
    /demo_000               attrs: seed, demonstrator, success, final_info (JSON: the task's own
                                   metrics at the end, e.g. knot_type; files before it hold
                                   final_knot_type), and what the demonstrator chose, if it
                                   reports it (record_attrs)
        final_points  (N, 3)  float32  the cloud after the last segment (the "done" look)
        final_state   (S,)    float64  the environment state then
    /demo_000/seg_00        attrs: name, index
        look_points   (N, 3)  float32  the head camera's cloud at the segment's start (base frame, m)
        state         (S,)    float64  the environment state then (LfdEnv.get_state)
        actions       (T, 16) float32  the actions sent, exactly (bit-exact replay)
        joints        (T, 16) float64  the joint targets they mean [left arm 7, gap, right arm 7, gap]
        tool_poses    (T, 2, 4, 4) float64  tool frames of the targets [left, right], base frame
        gripper       (T, 2)  float64  gripper gap commands [left, right] (m)

Every problem found on load raises :class:`DemoFileError` naming the file, the group and what
is wrong. Loaded for a task or an environment (``load_demos(path, task_id, env=env)``,
:func:`check_library`), a file must also hold that task's data: its recorded task id, state
vectors of the environment's :meth:`~lfd_env.env.LfdEnv.state_size`, and finite actions in the
action space's bounds ([-1, 1]).
"""

from __future__ import annotations

import datetime as _dt
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_NAME = "lfd-env demonstrations"
FORMAT_VERSION = 1
N_JOINTS = 16


class DemoFileError(ValueError):
    """A demonstration file is missing, corrupt, truncated or does not match the schema."""


@dataclass
class Segment:
    """One segment of a demonstration: look, grasp, move, release."""

    name: str
    look_points: np.ndarray
    state: np.ndarray
    actions: np.ndarray
    joints: np.ndarray
    tool_poses: np.ndarray
    gripper: np.ndarray

    def __post_init__(self) -> None:
        self.look_points = np.asarray(self.look_points, dtype=np.float32)
        self.state = np.asarray(self.state, dtype=np.float64)
        self.actions = np.asarray(self.actions, dtype=np.float32)
        self.joints = np.asarray(self.joints, dtype=np.float64)
        self.tool_poses = np.asarray(self.tool_poses, dtype=np.float64)
        self.gripper = np.asarray(self.gripper, dtype=np.float64)
        problems = _segment_problems(self)
        if problems:
            raise ValueError(f"segment {self.name!r}: " + "; ".join(problems))

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return len(self.actions)


@dataclass
class Demonstration:
    """An ordered list of segments and what produced them."""

    segments: list[Segment]
    attrs: dict[str, Any] = field(default_factory=dict)
    final_points: np.ndarray | None = None
    final_state: np.ndarray | None = None

    @property
    def final_info(self) -> dict[str, Any]:
        """The task's own metrics at the demonstration's end (``lfd_env.env.task_metrics``),
        from ``final_info``, or from ``final_knot_type`` in files recorded before it."""
        raw = self.attrs.get("final_info")
        if raw is not None:
            return dict(json.loads(raw)) if isinstance(raw, str) else dict(raw)
        kt = self.attrs.get("final_knot_type")
        return {"knot_type": str(kt)} if kt else {}


@dataclass
class DemoLibrary:
    """The demonstrations of one task (one file)."""

    task_id: str
    demos: list[Demonstration]
    attrs: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    def segments(self) -> list[tuple[int, int, Segment]]:
        """Every segment as (demo index, segment index, segment)."""
        return [(i, k, s) for i, d in enumerate(self.demos) for k, s in enumerate(d.segments)]


def _segment_problems(s: Segment) -> list[str]:
    out = []
    T = len(s.actions)
    checks = [
        ("look_points", s.look_points, (None, 3)),
        ("state", s.state, (None,)),
        ("actions", s.actions, (T, N_JOINTS)),
        ("joints", s.joints, (T, N_JOINTS)),
        ("tool_poses", s.tool_poses, (T, 2, 4, 4)),
        ("gripper", s.gripper, (T, 2)),
    ]
    for name, arr, shape in checks:
        if arr.ndim != len(shape) or any(e is not None and a != e for a, e in zip(arr.shape, shape)):
            want = "(" + ", ".join("n" if e is None else str(e) for e in shape) + ")"
            out.append(f"{name} has shape {arr.shape}, expected {want}")
        elif not np.all(np.isfinite(arr)):
            out.append(f"{name} contains NaN or infinite values")
    if T == 0:
        out.append("no steps")
    if len(s.look_points) == 0:
        out.append("look_points is empty")
    return out


def save_demos(path: str | Path, task_id: str, demos: list[Demonstration],
               attrs: dict[str, Any] | None = None) -> Path:
    """Write demonstrations of ``task_id`` to ``path`` (overwritten) and return the path."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["task_id"] = task_id
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        for k, v in (attrs or {}).items():
            f.attrs[k] = v if isinstance(v, (str, int, float, bool, np.number)) else json.dumps(v)
        for i, demo in enumerate(demos):
            g = f.create_group(f"demo_{i:03d}")
            for k, v in demo.attrs.items():
                g.attrs[k] = v if isinstance(v, (str, int, float, bool, np.number)) else json.dumps(v)
            if demo.final_points is not None:
                g.create_dataset("final_points", data=np.asarray(demo.final_points, np.float32))
            if demo.final_state is not None:
                g.create_dataset("final_state", data=np.asarray(demo.final_state, np.float64))
            for k, seg in enumerate(demo.segments):
                sg = g.create_group(f"seg_{k:02d}")
                sg.attrs["name"] = seg.name
                sg.attrs["index"] = k
                for name in ("look_points", "state", "actions", "joints", "tool_poses", "gripper"):
                    sg.create_dataset(name, data=getattr(seg, name), compression="gzip", compression_opts=4)
    tmp.replace(path)  # never leave a half-written file under the real name
    return path


#: The rope of files written before the rope's parameters were stored with them (session 19):
#: MuJoCo 4's free-rolling rod (no rolling friction).
LEGACY_ROPE = {"rolling_friction": 0.0}


def recorded_rope(library: DemoLibrary) -> dict[str, Any]:
    """The rope parameters ``library`` was recorded with (the file's ``rope`` attribute; for older
    files :data:`LEGACY_ROPE`): pass them as the env's ``rope`` option to replay it."""
    rope = library.attrs.get("rope")
    return dict(rope) if isinstance(rope, dict) else dict(LEGACY_ROPE)


def rope_mismatch(library: DemoLibrary, env: Any) -> str | None:
    """Which recorded rope parameters differ from ``env``'s rope (None if none, or no rope)."""
    rope = getattr(getattr(env, "spec_scene", None), "rope", None)
    if rope is None:
        return None
    diff = [f"{k} {v:g} (the env's: {getattr(rope, k):g})" for k, v in recorded_rope(library).items()
            if hasattr(rope, k) and not np.isclose(float(v), float(getattr(rope, k)), rtol=0, atol=1e-12)]
    return ", ".join(diff) or None


def check_library(library: DemoLibrary, env: Any = None, task_id: str | None = None) -> DemoLibrary:
    """Check that ``library`` holds data for ``task_id`` and ``env`` (either may be omitted; the
    task defaults to ``env``'s registered id): the file's recorded task id, the rope it was
    recorded with against ``env``'s (:func:`rope_mismatch`), every stored state vector's length
    against ``env.state_size()``, and every recorded action finite and within the action space
    (``env.action_space``'s bounds, else [-1, 1]). Returns ``library``.

    Raises:
        DemoFileError: naming the file, the demonstration, the segment and the problem.
    """
    where = library.path if library.path is not None else "demonstrations"
    env = getattr(env, "unwrapped", env)
    if task_id is None and env is not None and getattr(env, "spec", None) is not None:
        task_id = env.spec.id
    if task_id is not None and library.task_id != task_id:
        raise DemoFileError(f"{where}: demonstrations of {library.task_id!r}, not of {task_id!r}")
    if env is not None and (why := rope_mismatch(library, env)):
        raise DemoFileError(f"{where}: recorded with another rope: {why}; make the env with "
                            f"rope={recorded_rope(library)} (benchmarks: --rope) or record the demonstrations again")
    size = env.state_size() if env is not None and hasattr(env, "state_size") else None
    space = getattr(env, "action_space", None)
    lo = np.broadcast_to(np.asarray(getattr(space, "low", -1.0), dtype=np.float64), (N_JOINTS,))
    hi = np.broadcast_to(np.asarray(getattr(space, "high", 1.0), dtype=np.float64), (N_JOINTS,))
    for i, d in enumerate(library.demos):
        for k, seg in enumerate(d.segments):
            at = f"{where}: demo {i}, segment {k} ({seg.name!r})"
            if size is not None and seg.state.shape != (size,):
                raise DemoFileError(f"{at}: state vector of length {seg.state.size}, but {task_id or 'the env'} "
                                    f"has states of length {size} (data of another task or rope?)")
            a = np.asarray(seg.actions, dtype=np.float64)
            if not np.all(np.isfinite(a)):
                raise DemoFileError(f"{at}: actions contain NaN or infinite values")
            bad = np.argwhere((a < lo) | (a > hi))
            if len(bad):
                t, j = bad[0]
                raise DemoFileError(f"{at}: {len(bad)} recorded action values outside the action space "
                                    f"[{lo[j]:g}, {hi[j]:g}], the first at step {t}, joint {j}: {a[t, j]:g}")
        if size is not None and d.final_state is not None and d.final_state.shape != (size,):
            raise DemoFileError(f"{where}: demo {i}: final_state of length {d.final_state.size}, but "
                                f"{task_id or 'the env'} has states of length {size}")
    return library


def load_demos(path: str | Path, task_id: str | None = None, env: Any = None) -> DemoLibrary:
    """Load and validate a demonstration file.

    Args:
        path: the ``.h5`` file.
        task_id: if given, the file must hold demonstrations of this task, with finite actions
            in [-1, 1].
        env: if given, the file must also fit this environment (see :func:`check_library`):
            its task (when ``task_id`` is not given) and its state vectors' length.

    Raises:
        DemoFileError: missing, unreadable, corrupt or truncated file; wrong format or
            version; another task; a missing group, dataset or attribute; a wrong shape or
            dtype; NaN values; no demonstrations; actions out of range or states of another
            length than the environment's.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DemoFileError(f"{path}: no such demonstration file")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise DemoFileError(f"{path}: not a readable HDF5 file (corrupt or truncated?): {e}") from None
    with f:
        fmt = f.attrs.get("format")
        if fmt != FORMAT_NAME:
            raise DemoFileError(f"{path}: not an lfd-env demonstration file (format attribute {fmt!r})")
        ver = int(f.attrs.get("format_version", -1))
        if ver != FORMAT_VERSION:
            raise DemoFileError(f"{path}: format version {ver}, this lfd-env reads version {FORMAT_VERSION}")
        file_task = str(f.attrs.get("task_id", ""))
        if task_id is not None and file_task != task_id:
            raise DemoFileError(f"{path}: demonstrations of {file_task!r}, not of {task_id!r}")
        names = sorted(k for k in f.keys() if k.startswith("demo_"))
        if not names:
            raise DemoFileError(f"{path}: no demonstrations (no demo_* groups)")
        demos = [_load_demo(path, f[n]) for n in names]
        attrs = {k: _attr(v) for k, v in f.attrs.items()}
    lib = DemoLibrary(file_task, demos, attrs, path)
    if task_id is not None or env is not None:
        check_library(lib, env, task_id)
    return lib


def _load_demo(path: Path, g: Any) -> Demonstration:
    seg_names = sorted(k for k in g.keys() if k.startswith("seg_"))
    if not seg_names:
        raise DemoFileError(f"{path}: group /{g.name.strip('/')} has no segments (seg_* groups)")
    segments = []
    for sn in seg_names:
        sg = g[sn]
        where = f"{path}: group {sg.name}"
        if "name" not in sg.attrs:
            raise DemoFileError(f"{where}: missing attribute 'name'")
        data = {}
        for name in ("look_points", "state", "actions", "joints", "tool_poses", "gripper"):
            if name not in sg:
                raise DemoFileError(f"{where}: missing dataset {name!r}")
            try:
                data[name] = sg[name][()]
            except (OSError, ValueError) as e:
                raise DemoFileError(f"{where}: dataset {name!r} unreadable (truncated?): {e}") from None
        try:
            segments.append(Segment(name=str(sg.attrs["name"]), **data))
        except ValueError as e:
            raise DemoFileError(f"{where}: {e}") from None
    final = {}
    for name, cols in (("final_points", 3), ("final_state", None)):
        if name in g:
            a = g[name][()]
            ok = a.ndim == (2 if cols else 1) and (cols is None or a.shape[1] == cols) and np.all(np.isfinite(a))
            if not ok:
                raise DemoFileError(f"{path}: group {g.name}: {name} has shape {a.shape} or non-finite values")
            final[name] = a
    return Demonstration(segments, {k: _attr(v) for k, v in g.attrs.items()}, **final)


def _attr(v: Any) -> Any:
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, str) and v[:1] in "[{":
        try:
            return json.loads(v)
        except json.JSONDecodeError:
            return v
    return v
