"""Demonstration files: one HDF5 file per task, ordered segments per demonstration.

:func:`save_demos` / :func:`load_demos` read and write the format of :mod:`.format`;
:mod:`.recorder` runs a policy that marks its segments and records what it did;
``lfd-demos`` (:mod:`.cli`) records, replays and shows files.
"""

from lfd_env.demos.format import (
    FORMAT_NAME,
    FORMAT_VERSION,
    DemoFileError,
    DemoLibrary,
    Demonstration,
    Segment,
    load_demos,
    save_demos,
)

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "DemoFileError", "DemoLibrary", "Demonstration", "Segment",
           "load_demos", "save_demos"]
