"""Output paths the user names (`--out DIR`), and the series CSV every simulation writes.

An output directory that cannot be made (/proc/x, a path under a file, no
permission) is bad input, exit code 3, with a message naming the option and
the path; never a traceback.  harness/__main__.py also turns any other OSError
out of a verb into such an error, so this module only words the common cases.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import UserError


def prepare_dir(path, option: str = "--out") -> Path:
    """Create the output directory `path` (and its parents) and check that it is writable."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UserError(f"{option} {out}: exists and is not a directory")
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise UserError(f"{option} {out}: {parent} is a file, not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"{option} {out}: cannot create the output directory ({e.strerror or e})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"{option} {out}: the directory is not writable")
    return out


def write_series(path: Path, series: dict) -> None:
    """Time first, then every output, one row per communication point."""
    names = ["time"] + [k for k in series if k != "time"]
    data = np.column_stack([np.asarray(series[k], dtype=float) for k in names])
    ints = {i for i, k in enumerate(names) if np.issubdtype(np.asarray(series[k]).dtype, np.integer)}
    fmt = ["%d" if i in ints else "%.10g" for i in range(len(names))]
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt=fmt)
