"""Markdown tables: the one printer of the tables in the README, docs/ and on the terminal."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["markdown_table", "markdown_row"]


def markdown_row(cells: Sequence[object]) -> str:
    """``| a | b | c |`` from the cells' str()."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub Markdown table: the header row, the separator, one line per row (cells formatted by the
    caller). Raises ValueError when a row has another number of cells than the header."""
    lines = [markdown_row(header), markdown_row(["---"] * len(header))]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"table row {list(row)!r} has {len(row)} cells, the header {len(header)}")
        lines.append(markdown_row(row))
    return "\n".join(lines)
