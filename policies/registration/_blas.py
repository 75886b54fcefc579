"""Run registration with numpy's OpenBLAS on one thread.

Measured on this 2-core machine under load: TPS-RPM on 1000-point clouds took 21 s with
OpenBLAS's default 2 threads and 2.5 s with 1 (its threads busy-wait on each other for these
mid-sized factorisations); the library lookup parallelises over demonstrations with Python
threads instead. The setting is process-wide while the context is active, and restored after.
If numpy's bundled OpenBLAS cannot be found (another BLAS build), this does nothing.
"""

from __future__ import annotations

import ctypes
import glob
import os
import threading
from contextlib import contextmanager
from typing import Iterator

import numpy as np

_lock = threading.Lock()
_depth = 0
_saved = 0


def _find() -> tuple[object, object] | None:
    libdir = os.path.join(os.path.dirname(os.path.dirname(np.__file__)), "numpy.libs")
    for path in glob.glob(os.path.join(libdir, "*openblas*")):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("64_", "_64_", ""):
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get is not None and put is not None:
                get.restype = ctypes.c_int
                put.argtypes = [ctypes.c_int]
                return get, put
    return None


_API = _find()


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Context manager: numpy's OpenBLAS uses one thread inside (re-entrant, thread-safe)."""
    global _depth, _saved
    if _API is None:
        yield
        return
    get, put = _API
    with _lock:
        if _depth == 0:
            _saved = int(get())  # type: ignore[operator]
            put(1)  # type: ignore[operator]
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0 and _saved > 0:
                put(_saved)  # type: ignore[operator]
