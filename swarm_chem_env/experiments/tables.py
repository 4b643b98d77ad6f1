"""Table writers: one list of row dicts, written as CSV (every value, full precision) and as a
Markdown table (the chosen columns, each formatted by one rule).

The rule for a Markdown cell: a column's ``fmt`` (a format spec such as ``".3f"`` or a
callable) when given, else floats with three decimals, integers with thousands separators and
everything else as ``str``. :func:`fmt_ci` and :func:`fmt_range` are the two interval cells the
results use (``0.812 ± 0.031`` and ``0.812 [0.790, 0.850]``).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Column", "write_csv", "markdown_table", "write_markdown", "write_table", "fmt_cell",
           "fmt_ci", "fmt_range"]


@dataclass(frozen=True)
class Column:
    """A Markdown column: the row key, its header (default: the key) and its cell format."""

    key: str
    title: str | None = None
    fmt: str | Callable[[Any], str] | None = None


def fmt_cell(value: Any, fmt: str | Callable[[Any], str] | None = None) -> str:
    """One Markdown cell by the module's rule (see the module docstring)."""
    if callable(fmt):
        return fmt(value)
    if fmt is not None:
        return format(value, fmt)
    if isinstance(value, bool) or value is None:
        return "-" if value is None else str(value)
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.3f}"
    return str(value).replace("|", "\\|")


def fmt_ci(mean: float, half: float, digits: int = 3) -> str:
    """``mean ± half`` (a t-interval's half-width)."""
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def fmt_range(center: float, low: float, high: float, digits: int = 3) -> str:
    """``center [low, high]`` (a range or an asymmetric interval)."""
    return f"{center:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def write_csv(path, rows: Sequence[dict], fieldnames: Sequence[str] | None = None) -> None:
    """``rows`` (dicts with the same keys) as a CSV table with a header (the first row's keys
    unless ``fieldnames`` is given)."""
    if not rows and fieldnames is None:
        raise ValueError(f"write_csv {path}: expected at least one row or the fieldnames, "
                         "found none")
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0] if fieldnames is None else fieldnames))
        w.writeheader()
        w.writerows(rows)


def _columns(rows, columns) -> list[Column]:
    if columns is None:
        return [Column(k) for k in (rows[0] if rows else [])]
    return [c if isinstance(c, Column) else Column(c) for c in columns]


def markdown_table(rows: Sequence[dict], columns: Sequence[Column | str] | None = None) -> str:
    """The Markdown table of ``rows`` (header, rule, one line per row; no trailing newline)."""
    cols = _columns(rows, columns)
    if not cols:
        raise ValueError("markdown_table: expected columns or at least one row, found none")
    lines = ["| " + " | ".join(c.title or c.key for c in cols) + " |",
             "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(fmt_cell(r[c.key], c.fmt) for c in cols) + " |")
    return "\n".join(lines)


def write_markdown(path, rows: Sequence[dict], columns: Sequence[Column | str] | None = None,
                   caption: str | None = None, notes: Sequence[str] = ()) -> None:
    """A Markdown file: ``caption`` (a paragraph), the table, then ``notes`` as a list."""
    parts = ([caption, ""] if caption else []) + [markdown_table(rows, columns)]
    if notes:
        parts += [""] + [f"- {n}" for n in notes]
    Path(path).write_text("\n".join(parts) + "\n")


def write_table(stem, rows: Sequence[dict], columns: Sequence[Column | str] | None = None,
                caption: str | None = None, notes: Sequence[str] = ()) -> tuple[Path, Path]:
    """``stem.csv`` (every key of every row) and ``stem.md`` (``columns``) from the same rows;
    returns the two paths."""
    stem = Path(stem)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    write_csv(csv_path, rows)
    write_markdown(md_path, rows, columns, caption, notes)
    return csv_path, md_path
