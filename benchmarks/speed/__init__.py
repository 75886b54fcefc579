"""Speed measurements (``lfd-bench speed``).

Each submodule named in :data:`SECTIONS` measures one part of the suite and exposes
``run(quick: bool) -> Section``. A section reports ratios against a baseline measured in the
same run, because the machine is shared and noisy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: Submodules of benchmarks.speed, in the order they run and appear in the report.
SECTIONS = ("env", "shirt", "plate", "topology", "registration", "trajopt", "agent")


@dataclass
class Section:
    """One part of the speed report.

    Attributes:
        title: heading in the Markdown report.
        rows: table rows (dicts with the same keys, in column order).
        notes: sentences printed under the table (baseline, what a ratio means).
    """

    title: str
    rows: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)

    def markdown(self) -> str:
        """The section as a Markdown heading, table and notes."""
        lines = [f"## {self.title}", ""]
        if self.rows:
            keys = list(self.rows[0])
            lines.append("| " + " | ".join(keys) + " |")
            lines.append("|" + "---|" * len(keys))
            for r in self.rows:
                lines.append("| " + " | ".join(_fmt(r.get(k)) for k in keys) + " |")
            lines.append("")
        lines.extend(f"{n}  " for n in self.notes)
        return "\n".join(lines) + "\n"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)
