"""The pieces of the HTML report that every section builder uses: sections, the shared
context, and the HTML helpers (escaping, tables, numbers)."""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from .._files import write_json

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class Section:
    """One section of the page: an anchor, a heading and its HTML body."""

    anchor: str
    title: str
    body: str


@dataclass
class ReportContext:
    """What the builders share: the output directory, progress, and results so far."""

    out_dir: Path
    progress: Progress | None = None
    total_steps: int = 0
    done_steps: int = 0
    results: dict = field(default_factory=dict)  # e.g. "claims", "methods", "lut_size"
    data_files: list[str] = field(default_factory=list)  # names, relative to out_dir

    def advance(self, step_name: str) -> None:
        """Count one step done and tell ``progress``."""
        self.done_steps += 1
        if self.progress is not None:
            self.progress(step_name, self.done_steps, self.total_steps)

    def write_json(self, name: str, data) -> Path:
        """Write a data file beside the page (atomically) and list it in the data section."""
        path = write_json(self.out_dir / name, data)
        if name not in self.data_files:
            self.data_files.append(name)
        return path


@dataclass(frozen=True)
class SectionBuilder:
    """Builds one section; ``steps`` is how many times it calls ``context.advance``."""

    name: str
    steps: int
    build: Callable[[ReportContext], Section]


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _table(header: Iterable[str], rows: Iterable[Iterable], classes: str = "") -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "\n".join(
        "<tr>" + "".join(f"<td>{cell}</td>" for cell in row) + "</tr>" for row in rows
    )
    return (
        f'<table class="{classes}"><thead><tr>{head}</tr></thead><tbody>\n{body}\n</tbody></table>'
    )


def _number(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if value == 0.0:
        return "0"
    return f"{value:.{digits}g}"


def _percent(value: float) -> str:
    return "0" if value == 0.0 else f"{100.0 * value:.3g} %"
