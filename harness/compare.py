"""A logged session against the model (MODEL.md `compare LOG`).

Per orientation in the log, per axis: the measured mean and std in counts and
in g (eq. 4 with 2^N - 1, and the ATmega convention with 2^N), the model's
prediction for the log's orientation and supply in the same units, a
tolerance band and whether the measured mean lies in it, and the supply
voltage at which the static reading's magnitude equals local gravity.

Bands are pluggable: a provider is a function `(BandContext) -> Band` that
returns per-axis (lo, hi) expected mean counts; `corners` (per axis the
extremes over every combination of the datasheet corners of each toleranced
parameter, exact from the model's static equations) is built in, and another
module adds its own with `register_band(name, provider)` or by defining
`compare_band(ctx) -> Band` in a module named in `_PLUGINS` (montecarlo).
Whatever the band, a measured mean is in it within `band_margin`: 3 standard
errors of the mean plus half a count.
"""
from __future__ import annotations

import importlib
import itertools
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from . import eq4, logfile, scenario
from .errors import UserError
from .scenario import AXES, Scenario
from .summary import stats

G_N = 9.80665
QUANTISATION_LSB = 1.0 / math.sqrt(12.0)  # rms of a uniform error over one count
# A measured mean is in a band when it lies within the band widened by the mean's own
# uncertainty: BAND_SEMS standard errors of the mean (its scatter) plus half a count (a
# truncating ADC's mean lies within 1/2 count of V 2^N/Vref - 1/2, dithered or not).
BAND_SEMS = 3.0
# Counts whose std is at least this (LSB) are dithered: the quantisation errors of the rows are
# then nearly independent, and that of a mean of n rows falls as (1/sqrt(12))/sqrt(n).
DITHER_STD_LSB = 0.5
BAND_QUANTISATION = 0.5  # counts


# -- the model's prediction -----------------------------------------------------
@dataclass
class Prediction:
    """The simulated bench for one scenario, reduced to per-axis means."""

    preset: str
    counts: dict  # axis -> mean count
    counts_std: dict
    reading_g: dict  # axis -> mean of the Accelerometer's own a_out (g)
    volts: dict  # axis -> mean output voltage
    g_local: float  # m/s^2
    specific_force: dict  # axis -> the gravity source's output (m/s^2)


def predict(s: Scenario, axes=AXES) -> Prediction:
    series = scenario.run(s)
    return Prediction(
        preset=s.accelerometer,
        counts={a: float(np.mean(series[f"{a}_counts"])) for a in axes},
        counts_std={a: float(np.std(series[f"{a}_counts"])) for a in axes},
        reading_g={a: float(np.mean(series[f"a{a}_out"])) for a in axes},
        volts={a: float(np.mean(series[f"v{a}_out"])) for a in axes},
        g_local=float(series["g_local"][0]),
        specific_force={a: float(series[f"a{a}"][0]) for a in axes},
    )


# -- bands ------------------------------------------------------------------------
@dataclass
class BandContext:
    """What a band provider gets: the model's scenario for this log and orientation."""

    scenario: Scenario
    axes: tuple
    family: str  # e.g. ADXL335: corners are {family}_min, {family}_max


@dataclass
class Band:
    name: str
    description: str
    lo: dict  # axis -> lowest mean count
    hi: dict  # axis -> highest mean count
    members: dict = field(default_factory=dict)  # label -> per-axis mean counts that made the band
    extremes: dict = field(default_factory=dict)  # axis -> what gives lo and hi (e.g. the corner combinations)


BandProvider = Callable[[BandContext], Optional[Band]]


# The datasheet corners of the toleranced parameters, per axis.  The zero-g level is
# toleranced as a voltage (DS Table 1: 0 g Voltage), independent of the sensitivity,
# while the FMU takes an input-referred bias = (V0 - Vs_ref/2) / S: so the corner
# presets' biases are turned back into V0 with their own sensitivity, and each
# combination gets bias = (V0 - Vs_ref/2) / S with its own S.
ZERO_G = "zero_g"
# The parameters besides the zero-g level that move a settled static reading of axis {a}
# (MODEL.md eqs. 2-4 and 7; the filter, the noise and the self-test do not, at rest with
# the self-test off); {b} runs over the two other axes.
STATIC_PARAMETERS = ("sensitivity_{a}", "misalignment_{a}{b}", "cross_axis_{a}{b}", "nonlinearity_{a}", "full_scale",
                     "tc_bias_{a}", "tc_sensitivity_{a}")


def _zero_g(values: dict, axis: str) -> float:
    """The 0 g output voltage at the supply reference (V) of a parameter set."""
    return values["supply_reference"] / 2.0 + values[f"sensitivity_{axis}"] * values[f"bias_{axis}"]


def corner_ranges(lo_values: dict, hi_values: dict, axis: str) -> dict:
    """The toleranced parameters that move a static reading of `axis`, each with its two
    datasheet corners (the values in the min and the max preset that differ):
    {name: (a, b)}; the bias appears as ZERO_G_{axis} in volts (see ZERO_G)."""
    names = []
    for pattern in STATIC_PARAMETERS:
        for other in (b for b in AXES if b != axis):
            name = pattern.format(a=axis, b=other)
            if name not in names:
                names.append(name)
    out = {}
    for name in names:
        a, b = lo_values.get(name), hi_values.get(name)
        if a is not None and b is not None and a != b:
            out[name] = (a, b)
    v0 = (_zero_g(lo_values, axis), _zero_g(hi_values, axis))
    if v0[0] != v0[1]:
        out[f"{ZERO_G}_{axis}"] = v0
    return out


def static_volts(values: dict, force, temperature: float, supply: float) -> tuple:
    """The settled, noise-free output voltages (vx, vy, vz) of a parameter set for a static
    specific force (m/s^2): the Accelerometer's own equations (fmu_src.accelerometer.model,
    MODEL.md eqs. 1-9) at initialisation, with the noise off and the self-test off."""
    from fmu_src.accelerometer.model import AccelerometerModel

    m = AccelerometerModel()
    m.configure({**values, "noise_enabled": False})
    return m.initialize(0.0, float(force[0]), float(force[1]), float(force[2]), float(temperature), float(supply), False)[3:]


def expected_mean_count(volts: float, vref: float, bits: int) -> float:
    """The mean count of a truncating ADC (count = floor(V 2^N / Vref + noise)) over a
    dithered reading: V 2^N / Vref - 1/2, within the rails.  Undithered, the mean is
    floor(V 2^N / Vref), within 1/2 count of this; compare's membership test allows that."""
    full = 2 ** int(bits)
    return min(max(volts * full / vref - 0.5, 0.0), full - 1.0)


def _with_corner(base: dict, combo: dict, axis: str) -> dict:
    v = {**base, **{k: x for k, x in combo.items() if not k.startswith(ZERO_G)}}
    key = f"{ZERO_G}_{axis}"
    v0 = combo.get(key, _zero_g(base, axis))
    v[f"bias_{axis}"] = (v0 - v["supply_reference"] / 2.0) / v[f"sensitivity_{axis}"]
    return v


def _static_setup(s: Scenario):
    """What a static reading of the scenario needs: the base parameters (the scenario's preset
    with its overrides), the specific force (m/s^2), the temperature, the ADC bits and vref."""
    from fmu_src.gravity.model import specific_force

    from .gravity import from_values

    s.check()
    base = {**scenario.accelerometer_values(s.accelerometer), **s.accelerometer_overrides}
    temperature = float(scenario.load(s.accelerometer, "Accelerometer").values.get("temperature", 25.0))
    temperature = float(s.accelerometer_overrides.get("temperature", temperature))
    g = from_values(scenario.load(s.gravity, "GravitySource").values)
    ang = scenario.orientation_angles(s.orientation)
    force = specific_force(g, ang["roll"], ang["pitch"])
    bits, vref = scenario.adc_settings(s)
    return base, force, temperature, bits, vref


def static_counts(values: dict, s: Scenario, axes=AXES) -> dict:
    """The expected mean counts per axis of a parameter set on the scenario's bench, static,
    settled and noise-free (see static_volts, expected_mean_count)."""
    _, force, temperature, bits, vref = _static_setup(s)
    v = static_volts(values, force, temperature, s.supply)
    return {a: expected_mean_count(v[AXES.index(a)], vref, bits) for a in axes}


def corner_band(ctx: BandContext) -> Optional[Band]:
    """The datasheet corner band: per axis, the lowest and highest expected mean count over
    every combination of the datasheet corners ({family}_min and {family}_max) of each
    toleranced parameter that moves that axis (zero-g level, sensitivity, the four coupling
    terms, nonlinearity, full scale, tempcos), computed exactly from the model's static
    equations (noise off, filter settled) at the log's orientation, supply, temperature and
    ADC.  A static reading is monotonic in each of those parameters over the datasheet
    ranges, so the extremes lie at such corner combinations.  None when the family lacks a
    min or a max preset."""
    known = scenario.names("Accelerometer")
    lo_name, hi_name, typ_name = f"{ctx.family}_min", f"{ctx.family}_max", f"{ctx.family}_typical"
    if lo_name not in known or hi_name not in known:
        return None
    s = ctx.scenario
    base, force, temperature, bits, vref = _static_setup(s)
    lo_values, hi_values = scenario.accelerometer_values(lo_name), scenario.accelerometer_values(hi_name)
    lo, hi, extremes = {}, {}, {}
    for a in ctx.axes:
        ranges = corner_ranges(lo_values, hi_values, a)
        names = list(ranges)
        best_lo = best_hi = None
        for pick in itertools.product((0, 1), repeat=len(names)):
            combo = {n: ranges[n][k] for n, k in zip(names, pick)}
            c = expected_mean_count(static_volts(_with_corner(base, combo, a), force, temperature, s.supply)[AXES.index(a)],
                                    vref, bits)
            if best_lo is None or c < best_lo[0]:
                best_lo = (c, combo)
            if best_hi is None or c > best_hi[0]:
                best_hi = (c, combo)
        lo[a], hi[a] = best_lo[0], best_hi[0]
        extremes[a] = {"lo": best_lo[1], "hi": best_hi[1], "combinations": 2 ** len(names)}
    members = {}
    for name in (lo_name, typ_name, hi_name):
        if name in known:
            members[name] = static_counts(scenario.accelerometer_values(name), s, ctx.axes)
    return Band(
        "corners",
        f"the datasheet corners ({lo_name}, {hi_name}): per axis the extremes over every combination of the "
        "min/max of each toleranced parameter that moves that axis (zero-g level, sensitivity, couplings, "
        "nonlinearity, full scale, tempcos), static and noise-free from the model's equations at the log's "
        "orientation, supply and ADC",
        lo, hi, members, extremes)


BAND_PROVIDERS: dict[str, BandProvider] = {"corners": corner_band}
# modules that may define compare_band(ctx) -> Band (later issues); looked up when asked for
_PLUGINS = {"montecarlo": "harness.montecarlo"}


def register_band(name: str, provider: BandProvider) -> None:
    BAND_PROVIDERS[name] = provider


def band_names() -> list[str]:
    return sorted(set(BAND_PROVIDERS) | set(_PLUGINS))


def band_provider(name: str) -> BandProvider:
    if name in BAND_PROVIDERS:
        return BAND_PROVIDERS[name]
    if name in _PLUGINS:
        try:
            mod = importlib.import_module(_PLUGINS[name])
        except ImportError:
            mod = None
        fn = getattr(mod, "compare_band", None)
        if fn is None:
            raise UserError(f"band {name!r} is not available in this build ({_PLUGINS[name]}.compare_band is missing)")
        return fn
    raise UserError(f"unknown band {name!r}; known: {', '.join(band_names())}")


def band_margin(sem_counts: float) -> float:
    """How far outside a band's edge a measured mean may lie and still be in it (counts)."""
    return BAND_SEMS * float(sem_counts) + BAND_QUANTISATION


# -- the supply estimate ------------------------------------------------------------
@dataclass
class SupplyEstimate:
    """The supply V_s at which |reading| = g_local / g_n under the ratiometric model."""

    value: Optional[float]  # V; None when no supply makes the magnitude right
    uncertainty: Optional[float]  # V, 1 sigma, from the counts' scatter and the quantisation
    roots: list  # every solution (V); `value` is the one whose reading points along gravity
    contributions: dict  # axis -> V contributed (1 sigma)
    systematic: dict  # label -> V with another sensitivity (the datasheet corners)
    target_g: float
    note: str = ""
    quantisation: dict = field(default_factory=dict)  # axis -> LSB (1 sigma) used for its mean


def quantisation_error(n: int, std: float) -> float:
    """The rms quantisation error (LSB) of a mean of n counts: 1/sqrt(12) for one reading or
    undithered counts (std < DITHER_STD_LSB: every row rounds the same way), and
    (1/sqrt(12))/sqrt(n) for dithered ones (each row's error nearly independent)."""
    if n > 1 and std >= DITHER_STD_LSB:
        return QUANTISATION_LSB / math.sqrt(n)
    return QUANTISATION_LSB


def _volts(counts, vref, bits):
    # a truncating ADC: count c is [c, c+1) LSB wide, its centre is the voltage estimate
    return [float(v) for v in eq4.counts_to_volts(counts, vref, bits, eq4.ATMEGA, midpoint=True)]


def _pick(roots, counts, vref, bits, s_ref, vs_ref, direction) -> Optional[float]:
    """The root whose reading points most along the expected specific force."""
    if not roots:
        return None
    volts = _volts(counts, vref, bits)

    def along(vs):
        r = eq4.reading_at_supply(volts, vs, s_ref, vs_ref)
        return sum(ri * di for ri, di in zip(r, direction))

    return max(roots, key=along)


def _solve(counts, vref, bits, target, s_ref, vs_ref, direction) -> Optional[float]:
    roots = eq4.supply_for_magnitude(_volts(counts, vref, bits), target, s_ref, vs_ref)
    return _pick(roots, counts, vref, bits, s_ref, vs_ref, direction)


def estimate_supply(
    mean_counts: list,
    sem_counts: list,
    vref: float,
    bits: int,
    g_local: float,
    s_ref,
    vs_ref: float,
    direction: list,
    systematic_sensitivities: Optional[dict] = None,
    quantisation_counts: Optional[list] = None,
) -> SupplyEstimate:
    """Solve |a(V_s)| = g_local / g_n for V_s and propagate the uncertainty numerically.

    Counts -> volts with Vref / 2^N (the ATmega328P's truncating ADC, at the
    centre of each count); zero g at V_s / 2; sensitivity S_ref V_s / V_s,ref.
    Each axis's mean count has an uncertainty sqrt(sem^2 + q^2) LSB: the scatter
    of the mean, and the quantisation q (`quantisation_counts`, per axis; default
    1/sqrt(12) LSB, see quantisation_error); dV_s/dcount by central differences.
    """
    quant = list(quantisation_counts) if quantisation_counts is not None else [QUANTISATION_LSB] * len(mean_counts)
    target = g_local / G_N
    roots = eq4.supply_for_magnitude(_volts(mean_counts, vref, bits), target, s_ref, vs_ref)
    value = _pick(roots, mean_counts, vref, bits, s_ref, vs_ref, direction)
    systematic = {}
    for label, s in (systematic_sensitivities or {}).items():
        v = _solve(mean_counts, vref, bits, target, s, vs_ref, direction)
        if v is not None:
            systematic[label] = v
    if value is None:
        return SupplyEstimate(None, None, roots, {}, systematic, target, "no supply makes the reading's magnitude equal local gravity")
    contributions = {}
    delta = 0.01  # counts; the solution is smooth, far from a double root in any real reading
    for i, a in enumerate(AXES[: len(mean_counts)]):
        up = list(mean_counts)
        dn = list(mean_counts)
        up[i] += delta
        dn[i] -= delta
        vu = _solve(up, vref, bits, target, s_ref, vs_ref, direction)
        vd = _solve(dn, vref, bits, target, s_ref, vs_ref, direction)
        if vu is None or vd is None:
            return SupplyEstimate(value, None, roots, {}, systematic, target, "the solution is at a double root: no derivative")
        sigma = math.sqrt(float(sem_counts[i]) ** 2 + float(quant[i]) ** 2)
        contributions[a] = abs((vu - vd) / (2 * delta)) * sigma
    u = math.sqrt(sum(c * c for c in contributions.values()))
    return SupplyEstimate(value, u, roots, contributions, systematic, target,
                          quantisation={a: float(q) for a, q in zip(AXES, quant)})


# -- one comparison ------------------------------------------------------------------
@dataclass
class AxisResult:
    axis: str
    n: int
    counts_mean: float
    counts_std: float
    g_paper_mean: float  # eq. 4 with 2^N - 1
    g_paper_std: float
    g_atmega_mean: float  # 2^N
    g_atmega_std: float
    model_counts: float
    model_g_paper: float
    model_g_atmega: float
    model_reading_g: float  # the Accelerometer's own a_out
    counts_sem: float = 0.0  # standard error of the mean, std / sqrt(n)
    band_lo_counts: Optional[float] = None
    band_hi_counts: Optional[float] = None
    band_lo_g_paper: Optional[float] = None
    band_hi_g_paper: Optional[float] = None
    band_lo_g_atmega: Optional[float] = None
    band_hi_g_atmega: Optional[float] = None
    band_margin_counts: Optional[float] = None  # the widening of the band for this mean
    in_band: Optional[bool] = None


@dataclass
class GroupResult:
    """The comparison for the rows of one orientation."""

    orientation: str
    orientation_source: str
    n_rows: int
    first_line: int
    axes: list
    magnitude_g_paper: float
    magnitude_g_atmega: float
    g_local: float
    supply: Optional[SupplyEstimate]
    band: Optional[Band]


@dataclass
class Settings:
    """Where each number of the comparison came from (log metadata, option or default)."""

    preset: str
    gravity: str
    supply: float
    adc_bits: int
    vref: float
    sensitivity: float  # V/g used in eq. 4 at `supply`
    sources: dict


@dataclass
class Comparison:
    log: str
    rows: int
    problems: list  # [{line, reason, text}]
    settings: Settings
    groups: list
    warnings: list = field(default_factory=list)  # sentences: what may make the comparison misleading

    def all_in_band(self) -> Optional[bool]:
        flags = [a.in_band for g in self.groups for a in g.axes if a.in_band is not None]
        return all(flags) if flags else None

    def as_dict(self) -> dict:
        return asdict(self)


def _metadata_line(path: Path, key: str) -> Optional[int]:
    """The line number of `# key: ...` in a log (for error messages)."""
    try:
        for i, text in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
            kv = logfile.parse_metadata(text) if text.lstrip().startswith("#") else None
            if kv and kv[0] == key:
                return i
            if not text.lstrip().startswith("#") and text.strip():
                return None
    except OSError:
        return None
    return None


def _number(log: logfile.Log, key: str, kind, lo: float, hi: float, what: str):
    raw = log.metadata.get(key)
    if raw is None:
        return None
    try:
        value = kind(raw.split()[0]) if raw.split() else None
    except ValueError:
        value = None
    if value is None or not (lo <= value <= hi):
        line = _metadata_line(log.path, key)
        where = f"{log.path}, line {line}" if line else str(log.path)
        raise UserError(f"{where}: metadata {key} = {raw!r}; expected {what} in {lo:g}..{hi:g}")
    return value


def _family(preset: str) -> str:
    return preset.split("_")[0]


def settings_for(log: logfile.Log, preset=None, gravity="Kyiv", supply=None, adc_bits=None, vref=None) -> Settings:
    """Every setting from the option if given, else the log's metadata, else the default."""
    sources = {}

    def pick(name, option, from_log, default):
        if option is not None:
            sources[name] = "option"
            return option
        if from_log is not None:
            sources[name] = "log metadata"
            return from_log
        sources[name] = "default"
        return default

    known = scenario.names("Accelerometer")
    device = log.metadata.get("device", "").strip()
    from_device = None
    if device:
        for cand in (f"{device}_typical", device):
            if cand in known:
                from_device = cand
                break
    preset = pick("preset", preset, from_device, "ADXL335_typical")
    if sources["preset"] == "log metadata":
        sources["preset"] = f"log metadata (device: {device})"
    supply = pick("supply", supply, _number(log, "supply", float, 1.0, 6.0, "a supply in volts"), 3.0)
    bits = pick("adc_bits", adc_bits, _number(log, "adc_bits", int, *logfile.ADC_BITS, "an integer number of bits"), 10)
    vref = pick("vref", vref, _number(log, "vref", float, 0.1, 10.0, "a reference in volts"), 5.0)
    sources["gravity"] = "option" if gravity != "Kyiv" else "default"
    values = scenario.accelerometer_values(preset)
    sens = eq4.ratiometric_sensitivity(values["sensitivity_nominal"], supply, values["supply_reference"])
    return Settings(preset, gravity, float(supply), int(bits), float(vref), sens, sources)


def _groups(rows: list, metadata: dict, orientation: Optional[str]) -> list[tuple[str, str, list]]:
    """(orientation, where it came from, rows) per orientation in the log."""
    if orientation is not None:
        return [(orientation, "option", rows)]
    by: dict[str, list] = {}
    for r in rows:
        if r.orientation is not None:
            by.setdefault(r.orientation, []).append(r)
    if by:
        return [(o, "orientation column", rs) for o, rs in by.items()]
    meta = metadata.get("orientation")
    if meta:
        return [(meta, "log metadata", rows)]
    return [("z-up", "default (the log names no orientation)", rows)]


def _line_texts(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return []


def _known_orientation_rows(log: logfile.Log) -> tuple[list, list]:
    """(rows whose orientation cell names a known orientation or is absent, Problems for the others):
    an unknown name in one row is a bad line (MODEL.md: reported with its line number), not the
    end of the whole log."""
    known = set(scenario.orientation_names())
    good, bad = [], []
    texts = None
    for r in log.rows:
        if r.orientation is None or r.orientation in known:
            good.append(r)
            continue
        if texts is None:
            texts = _line_texts(log.path)
        text = texts[r.line - 1] if 0 < r.line <= len(texts) else ""
        bad.append(logfile.Problem(r.line, logfile.BAD_ORIENTATION, text,
                                   f"orientation = {r.orientation!r} is not a known orientation; known: "
                                   + ", ".join(scenario.orientation_names())))
    return good, bad


def _warnings(log: logfile.Log, rows: list, st: Settings, preset_option: Optional[str], orientation: Optional[str],
              axes: tuple) -> list[str]:
    """What the log's metadata and rows say that may make the comparison misleading."""
    out = []
    device = log.metadata.get("device", "").strip()
    if device and preset_option is None and not st.sources["preset"].startswith("log metadata"):
        line = _metadata_line(log.path, "device")
        out.append(f"{log.path}, line {line}: device {device!r} names no Accelerometer preset "
                   f"(known: {', '.join(scenario.names('Accelerometer'))}); comparing with {st.preset} instead "
                   "(choose one with --preset)")
    meta = log.metadata.get("orientation", "").strip()
    column = sorted({r.orientation for r in rows if r.orientation is not None})
    if meta and column and orientation is None and any(o != meta for o in column):
        line = _metadata_line(log.path, "orientation")
        out.append(f"{log.path}, line {line}: metadata orientation {meta!r} contradicts the orientation column "
                   f"({', '.join(column)}); the column is used")
    top = 2 ** int(st.adc_bits) - 1
    for a in AXES:
        at = [r.line for r in rows if getattr(r, a) in (0, top)]
        if at and a in axes:
            rails = sorted({getattr(r, a) for r in rows if getattr(r, a) in (0, top)})
            out.append(f"{a}: {len(at)} of {len(rows)} rows at the ADC rail {' and '.join(map(str, rails))} "
                       f"(0..{top}; first at line {at[0]}): the signal may be clipped, and its mean and "
                       "std biased")
    absent = [a for a in AXES if a not in axes]
    if absent:
        used = [a for a in absent if any(getattr(r, a) != 0 for r in rows)]
        if used:
            out.append(f"{st.preset} has {len(axes)} channel(s) ({', '.join(axes)}): the log's "
                       f"{', '.join(used)} column(s) hold counts but are not compared; is the preset right?")
    return out


def compare(
    path,
    preset: Optional[str] = None,
    gravity: str = "Kyiv",
    orientation: Optional[str] = None,
    supply: Optional[float] = None,
    adc_bits: Optional[int] = None,
    vref: Optional[float] = None,
    band: str = "corners",
    duration: float = 2.0,
    rate: float = 100.0,
    seed: int = 1,
    native: bool = False,
) -> Comparison:
    """Compare the log at `path` with the model; see the module docstring."""
    path = Path(path)
    log = logfile.read(path)
    if orientation is not None:
        scenario.orientation_angles(orientation)  # an unknown name fails before anything runs
        rows, bad = list(log.rows), []
    else:
        rows, bad = _known_orientation_rows(log)
    found = sorted(list(log.problems) + bad, key=lambda p: p.line)
    problems = [{"line": p.line, "reason": p.reason, "text": p.text, "detail": getattr(p, "detail", "")} for p in found]
    if not rows:
        listed = "; ".join(str(p) for p in found[:5]) or "no data lines after the header"
        raise UserError(f"{path}: no valid rows to compare ({len(found)} bad lines: {listed})")
    st = settings_for(log, preset, gravity, supply, adc_bits, vref)
    provider = band_provider(band)
    values = scenario.accelerometer_values(st.preset)
    axes = AXES[: int(values["channels"])]
    warnings = _warnings(log, rows, st, preset, orientation, axes)
    groups = []
    for name, source, group_rows in _groups(rows, log.metadata, orientation):
        try:
            scenario.orientation_angles(name)
        except UserError as e:
            line = group_rows[0].line if source == "orientation column" else _metadata_line(path, "orientation")
            raise UserError(f"{path}, line {line}: {e}") from None
        s = Scenario(accelerometer=st.preset, gravity=st.gravity, orientation=name, supply=st.supply,
                     duration=duration, rate=rate, seed=seed, native=native,
                     adc_overrides={"bits": st.adc_bits, "vref": st.vref})
        groups.append(_compare_group(group_rows, name, source, s, st, values, axes, provider))
    return Comparison(str(path), len(rows), problems, st, groups, warnings)


def _compare_group(rows, name, source, s: Scenario, st: Settings, values: dict, axes, provider) -> GroupResult:
    model = predict(s, axes)
    band = provider(BandContext(s, axes, _family(st.preset)))
    conv = lambda c, convention: float(eq4.counts_to_g(c, st.vref, st.adc_bits, st.supply, st.sensitivity, convention))  # noqa: E731
    lsb = {c: eq4.lsb_volts(st.vref, st.adc_bits, c) / st.sensitivity for c in (eq4.PAPER, eq4.ATMEGA)}
    results = []
    means, sems, quant = [], [], []
    for a in axes:
        counts = np.array([getattr(r, a) for r in rows], dtype=float)
        cs = stats(counts)
        means.append(cs.mean)
        sems.append(cs.std / math.sqrt(cs.n))
        quant.append(quantisation_error(cs.n, cs.std))
        ar = AxisResult(
            axis=a, n=cs.n, counts_mean=cs.mean, counts_std=cs.std, counts_sem=sems[-1],
            g_paper_mean=conv(cs.mean, eq4.PAPER), g_paper_std=cs.std * lsb[eq4.PAPER],
            g_atmega_mean=conv(cs.mean, eq4.ATMEGA), g_atmega_std=cs.std * lsb[eq4.ATMEGA],
            model_counts=model.counts[a], model_g_paper=conv(model.counts[a], eq4.PAPER),
            model_g_atmega=conv(model.counts[a], eq4.ATMEGA), model_reading_g=model.reading_g[a],
        )
        if band is not None:
            ar.band_lo_counts, ar.band_hi_counts = band.lo[a], band.hi[a]
            ar.band_lo_g_paper, ar.band_hi_g_paper = conv(band.lo[a], eq4.PAPER), conv(band.hi[a], eq4.PAPER)
            ar.band_lo_g_atmega, ar.band_hi_g_atmega = conv(band.lo[a], eq4.ATMEGA), conv(band.hi[a], eq4.ATMEGA)
            ar.band_margin_counts = band_margin(sems[-1])
            ar.in_band = bool(band.lo[a] - ar.band_margin_counts <= cs.mean <= band.hi[a] + ar.band_margin_counts)
        results.append(ar)
    supply_est = None
    if len(axes) == 3:
        direction = [model.specific_force[a] / model.g_local for a in axes]
        sys_s = {}
        for corner in (f"{_family(st.preset)}_min", f"{_family(st.preset)}_max"):
            if corner in scenario.names("Accelerometer"):
                cv = scenario.accelerometer_values(corner)
                sys_s[f"sensitivity of {corner}"] = [cv[f"sensitivity_{a}"] for a in axes]
        supply_est = estimate_supply(means, sems, st.vref, st.adc_bits, model.g_local,
                                     values["sensitivity_nominal"], values["supply_reference"], direction, sys_s, quant)
    return GroupResult(
        orientation=name, orientation_source=source, n_rows=len(rows), first_line=rows[0].line, axes=results,
        magnitude_g_paper=eq4.magnitude([r.g_paper_mean for r in results]),
        magnitude_g_atmega=eq4.magnitude([r.g_atmega_mean for r in results]),
        g_local=model.g_local, supply=supply_est, band=band,
    )
