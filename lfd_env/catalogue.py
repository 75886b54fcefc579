"""The task catalogue: one :class:`TaskSpec` declared beside each task's class.

A task class declares its spec with :func:`task`; ``import lfd_env`` imports the task modules
and registers every declared spec with Gymnasium. Command-line tools and benchmarks list tasks
from here (by tag) instead of keeping their own tables, as dm_control's suite and ManiSkill's
``register_env`` do. Policies (the scripted demonstrators) register themselves from
``policies/``: the world imports no policy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable


@dataclass(frozen=True)
class TaskSpec:
    """What the suite knows about a task besides its class.

    Attributes:
        id: the Gymnasium id, e.g. ``"OverhandKnot-v0"``.
        max_episode_steps: the time limit at the default 10 Hz control.
        demos: the shipped demonstration file under ``assets/demos`` (None: none shipped).
        tags: e.g. ``knot``, ``rope``, ``table1`` (the paper's Table 1 has it), ``cloth``, ``rigid``.
        paper_table1: the paper's Table 1 successes of 5 trials, by perturbation distance (m).
        entry_point: ``"module:Class"``, filled in by :func:`task`.
    """

    id: str
    max_episode_steps: int
    demos: str | None = None
    tags: tuple[str, ...] = ()
    paper_table1: dict[float, int] = field(default_factory=dict)
    entry_point: str = ""


_CATALOGUE: dict[str, TaskSpec] = {}


def task(spec: TaskSpec) -> Callable[[type], type]:
    """Class decorator: declare ``spec`` for the decorated env class (its ``TASK`` attribute) and
    add it to the catalogue (in declaration order).

    Raises:
        ValueError: an id declared twice by different classes.
    """

    def declare(cls: type) -> type:
        full = TaskSpec(**{**spec.__dict__, "entry_point": f"{cls.__module__}:{cls.__name__}"})
        old = _CATALOGUE.get(full.id)
        if old is not None and old.entry_point != full.entry_point:
            raise ValueError(f"task id {full.id} is declared by {old.entry_point} and {full.entry_point}")
        _CATALOGUE[full.id] = full
        cls.TASK = full
        return cls

    return declare


def specs(tag: str | None = None) -> list[TaskSpec]:
    """Every declared task (with ``tag``, only those tagged so), in declaration order."""
    _load()
    return [s for s in _CATALOGUE.values() if tag is None or tag in s.tags]


def spec(task_id: str) -> TaskSpec:
    """The spec of ``task_id``.

    Raises:
        ValueError: an unknown id, naming the known ones.
    """
    _load()
    if task_id not in _CATALOGUE:
        raise ValueError(f"unknown task {task_id!r}; known: {', '.join(_CATALOGUE)}")
    return _CATALOGUE[task_id]


def ids(tag: str | None = None) -> list[str]:
    """The ids of :func:`specs`."""
    return [s.id for s in specs(tag)]


def _load() -> None:
    """Import the task modules, which declare their specs."""
    import lfd_env.tasks  # noqa: F401


def register_all(register: Callable[..., Any], registry: Any) -> None:
    """Register every declared task with Gymnasium (``register``: ``gym.register``)."""
    for s in specs():
        if s.id not in registry:
            register(id=s.id, entry_point=s.entry_point, max_episode_steps=s.max_episode_steps)
