"""Per-axis statistics of a simulation or a log: mean, std, min, max."""
from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

from fmu_src.common.variables import AXES



@dataclass(frozen=True)
class Stats:
    n: int
    mean: float
    std: float
    min: float
    max: float

    def as_dict(self) -> dict:
        return asdict(self)


def stats(values) -> Stats:
    """Sample statistics (std with n - 1; 0 for a single value)."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        raise ValueError("no values")
    std = float(a.std(ddof=1)) if a.size > 1 else 0.0
    return Stats(int(a.size), float(a.mean()), std, float(a.min()), float(a.max()))


def axis_stats(series: Mapping[str, np.ndarray], pattern: str, axes: Sequence[str] = AXES) -> dict[str, Stats]:
    """Stats of series[pattern.format(a=axis)] for every axis present."""
    out = {}
    for a in axes:
        key = pattern.format(a=a)
        if key in series:
            out[a] = stats(series[key])
    return out


_NEG_ZERO = re.compile(r"(?<![\w.])-(0(?:\.0+)?)(?![\d.])")


def no_negative_zero(text: str) -> str:
    """'-0.0000' -> '0.0000' wherever a number rounds to zero (a sign there only distracts)."""
    return _NEG_ZERO.sub(r"\1", text)


def format_table(header: Sequence[str], rows: Sequence[Sequence], floatfmt: str = "{:.4f}") -> str:
    """A plain-text table, right-aligned numbers, for the terminal."""
    cells = [[floatfmt.format(c) if isinstance(c, float) else str(c) for c in row] for row in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in cells)) for i, h in enumerate(header)]
    lines = ["  ".join(str(h).rjust(w) for h, w in zip(header, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in cells]
    return no_negative_zero("\n".join(lines))


def markdown_table(header: Sequence[str], rows: Sequence[Sequence], floatfmt: str = "{:.4f}") -> str:
    """A GitHub-flavoured Markdown table."""
    def esc(text) -> str:  # a '|' inside a cell would end it
        return str(text).replace("|", "\\|")

    cells = [[esc(floatfmt.format(c) if isinstance(c, float) else c) for c in row] for row in rows]
    lines = ["| " + " | ".join(map(esc, header)) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in cells]
    return no_negative_zero("\n".join(lines))
