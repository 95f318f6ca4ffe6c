"""Static positions in logs: each contiguous run of rows of one orientation is one placement of the
board, reduced to its mean counts, with the direction of the specific force it measured (calibrate)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from fmu_src.common.variables import AXES
from fmu_src.gravity.model import specific_force

from . import logfile, orientations
from .errors import UserError

# the six positions a calibration needs: name -> (axis index, sign of the specific force on it)
REQUIRED = {f"{a}-{w}": (AXES.index(a), 1.0 if w == "up" else -1.0) for a in AXES for w in ("up", "down")}
ALIGNED_COS = math.cos(math.radians(10.0))  # a position counts as +-axis within 10 degrees


@dataclass
class Position:
    """One static placement: a contiguous run of rows of one orientation in one log."""

    log: str
    orientation: str
    source: str  # "orientation column", "log metadata" or "option"
    first_line: int
    last_line: int
    rows: int
    duration_s: float
    direction: list  # unit vector of the specific force in the sensor frame
    mean_counts: list  # x, y, z
    std_counts: list
    residual_counts: list = field(default_factory=list)  # per present axis (filled by the fit)
    magnitude_g: Optional[float] = None  # with the fitted zero-g levels and the nominal sensitivity


def direction(name: str) -> tuple[float, float, float]:
    """The unit specific-force vector of a named orientation, from the GravitySource's own equations."""
    a = dict(orientations.angles(name))
    return specific_force(1.0, float(a.get("roll", 0.0)), float(a.get("pitch", 0.0)))


def _runs(rows: list, skip_s: float) -> list[list]:
    """Contiguous runs of one orientation (a second placement in the same orientation is its own run),
    each without its first `skip_s` seconds."""
    runs: list[list] = []
    for r in rows:
        if runs and runs[-1][-1].orientation == r.orientation:
            runs[-1].append(r)
        else:
            runs.append([r])
    if skip_s > 0:
        runs = [[r for r in run if r.t_s - run[0].t_s >= skip_s] for run in runs]
    return [run for run in runs if run]


def positions_from_logs(logs: list, orientation: Optional[str] = None, skip_s: float = 0.0) -> list[Position]:
    """Every static position in the logs: the orientation column's runs, else the metadata's
    orientation for the whole log, else `orientation` (the option, which overrides both)."""
    out: list[Position] = []
    for log in logs:
        if not log.rows:
            listed = "; ".join(str(p) for p in log.problems[:5]) or "no data lines after the header"
            raise UserError(f"{log.path}: no valid rows ({len(log.problems)} bad lines: {listed})")
        if orientation is not None:
            rows = [logfile.Row(r.line, r.t_s, r.x, r.y, r.z, orientation) for r in log.rows]
            source = "option"
        elif any(r.orientation is not None for r in log.rows):
            rows, source = log.rows, "orientation column"
        elif log.metadata.get("orientation"):
            o = log.metadata["orientation"].strip()
            rows = [logfile.Row(r.line, r.t_s, r.x, r.y, r.z, o) for r in log.rows]
            source = "log metadata"
        else:
            raise UserError(f"{log.path}: no orientation: add an 'orientation' column or a '# orientation: NAME' "
                            "metadata line (or pass --orientation for a one-position log)")
        for run in _runs(rows, skip_s):
            try:
                d = direction(run[0].orientation)
            except UserError as e:
                raise UserError(f"{log.path}, line {run[0].line}: {e}") from None
            c = np.array([[r.x, r.y, r.z] for r in run], dtype=float)
            std = c.std(axis=0, ddof=1) if len(run) > 1 else np.zeros(3)
            out.append(Position(str(log.path), run[0].orientation, source, run[0].line, run[-1].line, len(run),
                                float(run[-1].t_s - run[0].t_s), [float(v) for v in d],
                                [float(v) for v in c.mean(axis=0)], [float(v) for v in std]))
    return out


def missing_orientations(positions: Sequence[Position]) -> list[str]:
    """Which of x-up, x-down, .., z-down (+-g along each axis) no position points along (within 10 degrees)."""
    missing = []
    for name, (i, sign) in REQUIRED.items():
        if not any(sign * p.direction[i] >= ALIGNED_COS for p in positions):
            missing.append(name)
    return missing
