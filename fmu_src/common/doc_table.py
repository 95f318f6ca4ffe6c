"""Markdown tables of a model's variables, for the docs (generated, never hand-written)."""
from __future__ import annotations

from .variables import ModelDef


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def markdown(defn: ModelDef) -> str:
    """A section for one model: description, then one table row per variable."""
    lines = [
        f"## {defn.name}",
        "",
        defn.description,
        "",
        "| vr | name | causality | variability | type | unit | start | min | max | description |",
        "|---:|---|---|---|---|---|---:|---:|---:|---|",
    ]
    for vr, v in enumerate(defn.variables):
        lo = ("> " if v.min_exclusive else "") + _fmt(v.min) if v.min is not None else ""
        start = "" if v.causality == "output" else _fmt(v.start)
        lines.append(
            f"| {vr} | `{v.name}` | {v.causality} | {v.variability} | {v.type} | {v.unit or ''} | {start} | {lo} | {_fmt(v.max)} | {v.description} |"
        )
    return "\n".join(lines) + "\n"
