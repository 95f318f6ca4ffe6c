"""The log format (harness/logfile.py): reading, writing, the row parser fuzzed."""
from __future__ import annotations

import math
import string

import pytest
from hypothesis import given, settings, strategies as st

from harness import logfile
from harness.errors import UserError
from harness.logfile import LogError, Problem, Row

COLS = ["t_s", "x", "y", "z"]
COLS_O = ["t_s", "x", "y", "z", "orientation"]


def write(tmp_path, text: str | bytes, name="log.csv"):
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


# -- reading ---------------------------------------------------------------------
def test_read_metadata_rows_comments(tmp_path):
    p = write(tmp_path, "# device: ADXL335\n# adc_bits: 10\n#vref:5.0\n# note without a colon\n"
                        "t_s,x,y,z\n0.01,512,511,614\n# gap: port lost\n0.02,1023,0,5\n")
    log = logfile.read(p)
    assert log.metadata == {"device": "ADXL335", "adc_bits": "10", "vref": "5.0"}
    assert log.header == COLS
    assert log.rows == [Row(6, 0.01, 512, 511, 614), Row(8, 0.02, 1023, 0, 5)]
    assert log.problems == []
    assert [c.line for c in log.gaps] == [7] and log.gaps[0].text == "gap: port lost"
    assert log.adc_max == 1023


def test_bad_rows_are_problems_with_line_numbers(tmp_path):
    body = ["t_s,x,y,z", "0.0,1,2,3", "1,2,3", "x,1,2,3", "0.1,1024,1,1", "0.1,1,1,1,1", "0.1,-1,2,3",
            "0.2,1.5,2,3", "inf,1,2,3", "0.3,1,2,3"]
    log = logfile.read(write(tmp_path, "\n".join(body) + "\n"))
    assert [r.line for r in log.rows] == [2, 10]
    got = [(p.line, p.reason) for p in log.problems]
    assert got == [(3, logfile.FIELD_COUNT), (4, logfile.NON_NUMERIC), (5, logfile.OUT_OF_RANGE),
                   (6, logfile.FIELD_COUNT), (7, logfile.OUT_OF_RANGE), (8, logfile.NON_NUMERIC),
                   (9, logfile.NON_NUMERIC)]
    assert log.problems[0].text == "1,2,3"
    assert "expected 4" in log.problems[0].detail
    assert "1024 outside 0..1023" in str(log.problems[2])


def test_adc_bits_sets_the_range(tmp_path):
    text = "# adc_bits: 12\nt_s,x,y,z\n0,4095,0,1\n0,4096,0,1\n"
    log = logfile.read(write(tmp_path, text))
    assert log.adc_max == 4095 and len(log.rows) == 1 and log.problems[0].line == 4
    # an explicit adc_max wins over the metadata
    assert len(logfile.read(write(tmp_path, text), adc_max=1023).rows) == 0


def test_orientation_column(tmp_path):
    log = logfile.read(write(tmp_path, "t_s,x,y,z,orientation\n0,1,2,3,z-up\n0.1,1,2,3,x-down\n0.2,1,2,3,\n"))
    assert [r.orientation for r in log.rows] == ["z-up", "x-down"]
    assert log.problems[0].reason == logfile.BAD_ORIENTATION and log.problems[0].line == 4
    assert log.orientations() == ["z-up", "x-down"]


def test_crlf_bom_and_blank_lines(tmp_path):
    log = logfile.read(write(tmp_path, b"\xef\xbb\xbf# device: X\r\nt_s,x,y,z\r\n0,1,2,3\r\n\r\n0.5,4,5,6\r\n"))
    assert log.metadata == {"device": "X"}
    assert [(r.line, r.x) for r in log.rows] == [(3, 1), (5, 4)] and log.problems == []


def test_a_line_that_is_not_utf8_is_a_problem(tmp_path):
    log = logfile.read(write(tmp_path, b"t_s,x,y,z\n0,1,2,3\n\xff\xfe,1\n"))
    assert [(p.line, p.reason) for p in log.problems] == [(3, logfile.NOT_UTF8)]


@pytest.mark.parametrize("text, where", [
    ("", "empty"),
    ("\n\n", "empty"),
    ("# device: x\n", "no header"),
    ("# device: x\ntime,x,y,z\n", "line 2: expected the header"),
    ("0.1,1,2,3\n", "line 1: expected the header"),
    ("t_s,x,y\n", "line 1"),
    ("t_s,x,y,z,z\n", "line 1"),
    ("# adc_bits: ten\nt_s,x,y,z\n", "line 1: adc_bits = 'ten'"),
    ("# adc_bits: 40\nt_s,x,y,z\n", "line 1: adc_bits = '40'; expected an integer"),
])
def test_fatal_logs_raise_logerror_naming_file_and_line(tmp_path, text, where):
    p = write(tmp_path, text)
    with pytest.raises(LogError) as e:
        logfile.read(p)
    assert str(p) in str(e.value) and where in str(e.value)
    assert isinstance(e.value, UserError)


def test_adc_bits_are_the_adc_fmus_range(tmp_path):
    """A log's adc_bits: what the ArduinoADC FMU accepts as `bits` (its definition is
    the one source), the bounds included, one beyond either refused."""
    from fmu_src.adc.definition import ADC

    lo, hi = ADC.var("bits").min, ADC.var("bits").max
    assert logfile.ADC_BITS == (lo, hi)
    for b in (lo, hi):
        log = logfile.read(write(tmp_path, f"# adc_bits: {b}\nt_s,x,y,z\n0,{2 ** b - 1},0,0\n"))
        assert log.adc_max == 2 ** b - 1 and log.problems == []
    for b in (lo - 1, hi + 1):
        with pytest.raises(LogError, match=rf"adc_bits = '{b}'; expected an integer {lo}\.\.{hi}"):
            logfile.read(write(tmp_path, f"# adc_bits: {b}\nt_s,x,y,z\n"))


def test_missing_file_is_a_logerror(tmp_path):
    with pytest.raises(LogError, match="cannot read"):
        logfile.read(tmp_path / "nope.csv")


def test_header_only_log_has_no_rows(tmp_path):
    log = logfile.read(write(tmp_path, "t_s,x,y,z\n"))
    assert log.rows == [] and log.problems == []


# -- writing ---------------------------------------------------------------------
def test_writer_round_trip_and_flush(tmp_path):
    p = tmp_path / "w.csv"
    w = logfile.Writer(p, {"device": "ADXL335", "supply": "3.3\nV"})
    w.metadata("adc_bits", 10)
    w.row(0.01, 512, 511, 614)
    # every row is flushed: another reader sees it before the writer closes
    assert logfile.read(p).rows == [Row(5, 0.01, 512, 511, 614)]
    w.comment("gap: 1.0 s")
    w.row(1.0 / 3.0, 0, 1023, 7)
    assert w.rows_written == 2 and w.lines_written == 7
    w.close()
    log = logfile.read(p)
    assert log.metadata == {"device": "ADXL335", "supply": "3.3 V", "adc_bits": "10"}
    assert [(r.t_s, r.x, r.y, r.z) for r in log.rows] == [(0.01, 512, 511, 614), (round(1 / 3, 9), 0, 1023, 7)]
    assert [c.text for c in log.gaps] == ["gap: 1.0 s"]


def test_writer_refuses_misuse(tmp_path):
    with logfile.Writer(tmp_path / "w.csv") as w:
        with pytest.raises(ValueError, match="key"):
            w.metadata("Bad Key", 1)
        w.row(0, 1, 2, 3)
        with pytest.raises(ValueError, match="after the header"):
            w.metadata("device", "x")
        with pytest.raises(ValueError, match="orientation column"):
            w.row(0, 1, 2, 3, "z-up")
        with pytest.raises(ValueError, match="finite"):
            w.row(float("nan"), 1, 2, 3)
    with logfile.Writer(tmp_path / "o.csv", orientation_column=True) as w:
        with pytest.raises(ValueError, match="orientation"):
            w.row(0, 1, 2, 3, "z up")
        w.row(0, 1, 2, 3, "z-up")
    assert logfile.read(tmp_path / "o.csv").rows[0].orientation == "z-up"


def test_empty_writer_leaves_a_header(tmp_path):
    with logfile.Writer(tmp_path / "e.csv", {"device": "x"}):
        pass
    log = logfile.read(tmp_path / "e.csv")
    assert log.header == COLS and log.rows == [] and log.metadata == {"device": "x"}


rows_st = st.lists(st.tuples(st.floats(0, 1e6, allow_nan=False), st.integers(0, 1023), st.integers(0, 1023),
                             st.integers(0, 1023), st.sampled_from(["z-up", "x-down", "y-up"])), max_size=30)


@settings(max_examples=60, deadline=None)
@given(rows_st, st.booleans())
def test_writer_read_round_trip(tmp_path_factory, rows, with_orientation):
    p = tmp_path_factory.mktemp("rt") / "log.csv"
    with logfile.Writer(p, {"adc_bits": "10"}, orientation_column=with_orientation) as w:
        for t, x, y, z, o in rows:
            w.row(t, x, y, z, o if with_orientation else None)
    log = logfile.read(p)
    assert log.problems == []
    assert [(r.t_s, r.x, r.y, r.z, r.orientation) for r in log.rows] == [
        (round(t, 9), x, y, z, o if with_orientation else None) for t, x, y, z, o in rows]


# -- the row parser, fuzzed --------------------------------------------------------
def _is_time(s: str) -> bool:
    """An independent statement of a valid time: only these characters, and Python's
    float grammar over them (which then has no underscores, nan, inf or spaces)."""
    if not s or set(s) - set("0123456789+-.eE"):
        return False
    try:
        return math.isfinite(float(s))
    except ValueError:
        return False


def _is_count(s: str, adc_max: int) -> bool:
    body = s[1:] if s[:1] in "+-" else s
    if not body or not all(c in "0123456789" for c in body):
        return False
    if len(body.lstrip("0")) > len(str(adc_max)):  # also keeps int() off 4300+ digits
        return False
    return 0 <= int(s) <= adc_max


def _is_name(s: str) -> bool:
    return bool(s) and all(c in string.ascii_letters + string.digits + "_.+-" for c in s)


def accepts(text: str, columns: list[str], adc_max: int) -> bool:
    times = [c for c in columns if c in ("t_s", "t_ms")]
    if len(times) != 1 or sorted(c for c in columns if c not in times) not in (["x", "y", "z"], ["orientation", "x", "y", "z"]):
        return False
    fields = [f.strip(" \t") for f in text.rstrip("\r\n").split(",")]
    if len(fields) != len(columns):
        return False
    for name, f in zip(columns, fields):
        ok = (_is_time(f) if name in ("t_s", "t_ms") else _is_name(f) if name == "orientation"
              else _is_count(f, adc_max))
        if not ok:
            return False
    return True


tricky = st.sampled_from(["", " ", "nan", "inf", "-inf", "1e999", "1_0", "٣", "0x1f", "1.5", "-0", "+3", "1e3",
                          ".5", "5.", "1.e2", ".", "e5", "--1", "1 2", "\t7\t", "z-up", "z up", "1023", "1024",
                          "-1", "0" * 40 + "1", "9" * 5000, "#", "x", "\x00", "Ⅻ"])
field = st.one_of(tricky, st.integers(-5, 5000).map(str), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.text(max_size=6))
columns_st = st.sampled_from([COLS, COLS_O, ["t_ms", "x", "y", "z"], ["x", "y", "z", "t_s"],
                              ["orientation", "t_s", "z", "y", "x"]])


@settings(max_examples=600, deadline=None)
@given(st.lists(field, min_size=0, max_size=7), columns_st, st.sampled_from([1, 255, 1023, 4095]),
       st.sampled_from(["", "\n", "\r\n", "\r"]))
def test_parse_row_accepts_exactly_the_valid_rows(fields, columns, adc_max, end):
    text = ",".join(fields) + end
    r = logfile.parse_row(text, 7, columns, adc_max)
    assert isinstance(r, (Row, Problem))
    assert r.line == 7
    assert isinstance(r, Row) == accepts(text, columns, adc_max), (text, r)
    if isinstance(r, Problem):
        assert r.reason in logfile.REASONS and r.text == text.rstrip("\r\n")
    else:
        vals = dict(zip(columns, [f.strip(" \t") for f in text.rstrip("\r\n").split(",")]))
        tname = "t_ms" if "t_ms" in columns else "t_s"
        assert r.t_s == float(vals[tname]) / (1000 if tname == "t_ms" else 1)
        assert (r.x, r.y, r.z) == (int(vals["x"]), int(vals["y"]), int(vals["z"]))
        assert r.orientation == vals.get("orientation")
        assert all(0 <= c <= adc_max for c in (r.x, r.y, r.z))


@settings(max_examples=500, deadline=None)
@given(st.text(), columns_st, st.integers(0, 2**32))
def test_parse_row_never_raises(text, columns, adc_max):
    r = logfile.parse_row(text, 1, columns, adc_max)
    assert isinstance(r, (Row, Problem))
    assert isinstance(r, Row) == accepts(text, columns, adc_max)


def test_parse_row_reasons():
    assert logfile.parse_row("", 1, COLS, 1023).reason == logfile.EMPTY
    assert logfile.parse_row("1,2", 1, COLS, 1023).reason == logfile.FIELD_COUNT
    assert logfile.parse_row("a,1,2,3", 1, COLS, 1023).reason == logfile.NON_NUMERIC
    assert logfile.parse_row("1e999,1,2,3", 1, COLS, 1023).reason == logfile.NOT_FINITE
    assert logfile.parse_row("0,1,2,1024", 1, COLS, 1023).reason == logfile.OUT_OF_RANGE
    assert logfile.parse_row("0,1,2," + "9" * 5000, 1, COLS, 1023).reason == logfile.OUT_OF_RANGE
    r = logfile.parse_row("1234,1,2,3\r\n", 3, ["t_ms", "x", "y", "z"], 1023)
    assert r == Row(3, 1.234, 1, 2, 3)


def test_parse_header():
    assert logfile.parse_header("t_s,x,y,z") == COLS
    assert logfile.parse_header(" T_MS , x,y,z\r\n") == ["t_ms", "x", "y", "z"]
    assert logfile.parse_header("t_s,x,y,z,orientation") == COLS_O
    for bad in ("t_s,x,y", "t_s,t_ms,x,y,z", "t_s,x,y,z,w", "x,y,z", "t_s,x,x,y,z", "", "0,1,2,3"):
        assert logfile.parse_header(bad) is None, bad


def valid_field(name: str, adc_max: int):
    if name in ("t_s", "t_ms"):
        return st.one_of(st.floats(-1e9, 1e9, allow_nan=False).map(repr), st.integers(0, 10**9).map(str),
                         st.sampled_from(["0", ".5", "5.", "1e3", "+2.5E-3", " 7 "]))
    if name == "orientation":
        return st.sampled_from(["z-up", "x-down", "pos_3", "a.b+c"])
    return st.one_of(st.integers(0, adc_max).map(str), st.sampled_from(["0", str(adc_max), "+1", "007", "\t5"]))


@settings(max_examples=600, deadline=None)
@given(st.data(), columns_st, st.sampled_from([1, 1023, 4095]))
def test_parse_row_on_near_valid_rows(data, columns, adc_max):
    """Mostly valid fields with some bad ones mixed in: both decisions are exercised."""
    fields = [data.draw(st.one_of(valid_field(c, adc_max), valid_field(c, adc_max), tricky)) for c in columns]
    if data.draw(st.integers(0, 9)) == 0:  # now and then a field too many or too few
        fields = fields[:-1] if data.draw(st.booleans()) else fields + ["1"]
    text = ",".join(fields)
    r = logfile.parse_row(text, 2, columns, adc_max)
    assert isinstance(r, Row) == accepts(text, columns, adc_max), (text, r)


def test_the_fuzz_predicate_is_not_trivial():
    """The independent predicate itself, on cases decided by hand."""
    assert accepts("0.5,1,2,3", COLS, 1023) and accepts(" 1e3 ,+0,0,1023", COLS, 1023)
    assert not accepts("1,2,3,z-up", ["t_ms", "x", "y", "orientation"], 1023)  # columns without z: nothing is valid
    assert logfile.parse_row("1,2,3,z-up", 1, ["t_ms", "x", "y", "orientation"], 1023).reason == logfile.FIELD_COUNT
    for bad in ("nan,1,2,3", "1,2,3", "1_0,1,2,3", "0,1024,2,3", "0,-1,2,3", "0,1.0,2,3", "0,٣,2,3", "0,1,2,3,4"):
        assert not accepts(bad, COLS, 1023), bad
