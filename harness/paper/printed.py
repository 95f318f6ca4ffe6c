"""What the paper (Gurynenko 2023; /work/shared/PAPER.md) prints: every number of it the study uses.

The raw counts are in harness/data/paper_reported.csv (the paper's reading shipped as a log);
everything else the study reports is computed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

PAPER_LOG = Path(__file__).resolve().parent.parent / "data" / "paper_reported.csv"

PAPER_GRAVITY_KYIV = 9.8106  # m/s^2, its result with phi = 50.27, g0 = 9.78, H = 0
PAPER_MODEL = {"x": 0.22, "y": 0.22, "z": 1.415}  # g, the "model" column of Tables 1 and 2
PAPER_FIG4 = {"x": (0.21, 0.26), "y": (0.215, 0.26), "z": (1.38, 1.45)}  # g, read off Fig. 4's axes
UNO_3V3 = 3.3  # V, the Arduino UNO's 3.3 V pin: the hypothesis the supply estimate points at


@dataclass(frozen=True)
class PaperTable:
    number: int
    sensitivity: float  # V/g used in eq. 4
    experiment: dict  # axis -> g, as printed
    error_pct: dict  # axis -> %, as printed
    decimals: int  # digits the paper prints for the experiment


TABLES = (
    PaperTable(1, 0.30, {"x": 0.34, "y": 0.33, "z": 1.61}, {"x": 50, "y": 50, "z": 13}, 2),
    PaperTable(2, 0.33, {"x": 0.313, "y": 0.297, "z": 1.467}, {"x": 32, "y": 32, "z": 3}, 3),
)

# error definitions: (exp, model) -> fraction
ERROR_DEFINITIONS: dict[str, tuple[str, Callable[[float, float], float]]] = {
    "model": ("(experiment - model) / model", lambda e, m: (e - m) / m),
    "measurement": ("(experiment - model) / experiment", lambda e, m: (e - m) / e),
}

# ADXL335 datasheet (PAPER.md "Other ADXL335 datasheet facts"): the bandwidth without an
# external capacitor, for the note on the paper's Fig. 4
NO_CAP_BANDWIDTH = {"x": 1600.0, "y": 1600.0, "z": 550.0}  # Hz
