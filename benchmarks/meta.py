"""What every benchmark result states: versions, machine, command, time."""

from __future__ import annotations

import datetime as _dt
import importlib.metadata as _md
import os
import platform
import sys
from pathlib import Path
from typing import Any

_PACKAGES = ("lfd-env", "mujoco", "gymnasium", "numpy", "scipy", "cvxpy", "clarabel",
             "stable-baselines3", "torch", "pycpd")


def versions() -> dict[str, str]:
    """Installed versions of the packages a result depends on (missing ones omitted)."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = _md.version(name)
        except _md.PackageNotFoundError:
            pass
    return out


def machine() -> dict[str, Any]:
    """The machine a result was measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.platform()}


def _program() -> str:
    """How the running program was invoked: a console script's name, or ``python -m pkg.mod`` for a
    module of a package run with ``-m`` (``pkg/__main__.py`` is ``python -m pkg``)."""
    p = Path(sys.argv[0]).resolve()
    if p.suffix != ".py" or not (p.parent / "__init__.py").exists():
        return p.name
    parts, d = ([] if p.name == "__main__.py" else [p.stem]), p.parent
    while (d / "__init__.py").exists():
        parts.insert(0, d.name)
        d = d.parent
    return "python -m " + ".".join(parts)


def header() -> dict[str, Any]:
    """Metadata block written at the top of every result file."""
    return {
        "command": " ".join([_program(), *sys.argv[1:]]),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "versions": versions(),
        "machine": machine(),
    }


def results_dir() -> Path:
    """Where results go: ``$LFD_BENCH_RESULTS``, else ``benchmarks/results`` when run from a source
    checkout (the current directory has ``benchmarks/``), else ``./lfd_bench_results``."""
    env = os.environ.get("LFD_BENCH_RESULTS")
    if env:
        out = Path(env)
    elif (Path.cwd() / "benchmarks" / "__init__.py").exists():
        out = Path.cwd() / "benchmarks" / "results"
    else:
        out = Path.cwd() / "lfd_bench_results"
    out.mkdir(parents=True, exist_ok=True)
    return out


def header_markdown(meta: dict[str, Any]) -> str:
    """The metadata as a few Markdown lines."""
    v = ", ".join(f"{k} {val}" for k, val in meta["versions"].items())
    m = meta["machine"]
    return (f"Command: `{meta['command']}`  \nDate: {meta['date']}  \n"
            f"Machine: {m['cpu']}, {m['cores']} cores, {m['system']}  \nVersions: {v}\n")


def write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON, atomically (:func:`benchmarks.results_io.write_json`)."""
    from benchmarks.results_io import write_json as _write

    _write(path, obj)
