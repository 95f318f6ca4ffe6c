"""The one seed check of every verb: a seed is what the FMUs take (their `seed` parameter's range,
from the Accelerometer's definition), and seeds the harness derives from it stay in that range."""
from __future__ import annotations

import numbers

from fmu_src.accelerometer.definition import ACCELEROMETER

from .errors import UserError

MIN_SEED = int(ACCELEROMETER.var("seed").min)
MAX_SEED = int(ACCELEROMETER.var("seed").max)  # 2^31 - 1: the FMUs' Integer


def check(seed: object, option: str = "--seed") -> int:
    """`seed` as an int in MIN_SEED..MAX_SEED, else a UserError naming the option and the range."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not MIN_SEED <= seed <= MAX_SEED:
        raise UserError(f"{option} {seed!r}: expected an integer {MIN_SEED}..{MAX_SEED} (the FMUs' seed range)")
    return int(seed)


def derived(seed: int, offset: int) -> int:
    """A further seed the harness gives another generator (the ADC's seed + 1, one per position):
    seed + offset, wrapped into the range, so that every valid seed gives valid derived ones."""
    span = MAX_SEED - MIN_SEED + 1
    return MIN_SEED + (int(seed) - MIN_SEED + int(offset)) % span
