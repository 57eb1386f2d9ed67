"""Parser for every ASCII reading format of the Keithley 6517B.

Written here rather than taken from PyMeasure because PyMeasure's ``extract_value`` only accepts
4-letter units (``COUL`` readings come back as None) and its buffer reader fails whenever units
are on (see ../shared/reference/instruments_tracking_notes.md §1.6).

Formats understood (manual p.14-53/54): reading with optional status letter N/O/Z/U/R/L and
optional unit VDC/ADC/COUL/OHM (``+1.234567E-09NCOUL``), relative timestamp ``+0000012.345secs``,
real-time-clock timestamp ``09:00:20.00`` and date ``26-Mar-2015``, reading number ``+00001RDNG#``,
V-source ``+0001.000Vsrc`` and bare floats (``:FORM:ELEM READ``). Overflow (9.9E37) and zero-check
(9.91E37) values become flagged readings with NaN values instead of numbers.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from leaf_electrometer.errors import InstrumentError

FLAG_OK = 0
FLAG_OVERFLOW = 1
FLAG_ZERO_CHECK = 2
FLAG_INTERPOLATED = 3

OVERFLOW_VALUE = 9.9e37
ZERO_CHECK_VALUE = 9.91e37

UNITS = {"VDC": ("voltage", "V"), "ADC": ("current", "A"), "COUL": ("charge", "C"),
         "OHM": ("resistance", "Ohm")}
_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:E[+-]?\d+)?"
_READING = re.compile(rf"^({_NUM})([NORZUL]?)(VDC|ADC|COUL|OHM)?$", re.IGNORECASE)
_TST = re.compile(rf"^({_NUM})secs$", re.IGNORECASE)
_RNUM = re.compile(r"^([+-]?\d+)RDNG#$", re.IGNORECASE)
_VSRC = re.compile(rf"^({_NUM})Vsrc$", re.IGNORECASE)
_CLOCK = re.compile(r"^(\d{1,2}):(\d{2}):(\d{2}(?:\.\d*)?)$")
_DATE = re.compile(r"^\d{1,2}-[A-Za-z]{3}-\d{4}$")


@dataclass
class Reading:
    """One reading: value in SI (NaN when flagged), status letter, unit and optional elements."""

    value: float
    flag: int = FLAG_OK
    status: str = "N"
    unit: str = ""
    timestamp_s: float | None = None
    number: int | None = None
    vsource_v: float | None = None


def _flag_for(raw: float, status: str) -> int:
    # The instrument encodes its conditions in the number itself; compare with a relative margin
    # because the ASCII form is rounded (e.g. +9.910000E+37).
    if status == "Z" or math.isclose(raw, ZERO_CHECK_VALUE, rel_tol=1e-4):
        return FLAG_ZERO_CHECK
    if status in ("O", "L") or abs(raw) >= OVERFLOW_VALUE * 0.999:
        return FLAG_OVERFLOW
    return FLAG_OK


def parse_token(token: str) -> tuple[str, object]:
    """Classify one comma-separated element: ('reading', (raw, status, unit)), ('tst', s), ...

    Raises InstrumentError naming the offending text when it is no known element.
    """
    tok = token.strip()
    m = _READING.match(tok)
    if m:
        status, unit = (m.group(2) or "N").upper(), (m.group(3) or "").upper()
        return "reading", (float(m.group(1)), status, unit)
    m = _TST.match(tok)
    if m:
        return "tst", float(m.group(1))
    m = _RNUM.match(tok)
    if m:
        return "rnum", int(m.group(1))
    m = _VSRC.match(tok)
    if m:
        return "vsrc", float(m.group(1))
    m = _CLOCK.match(tok)
    if m:
        return "tst", int(m.group(1)) * 3600.0 + int(m.group(2)) * 60.0 + float(m.group(3))
    if _DATE.match(tok):
        return "date", tok
    raise InstrumentError(
        f"cannot parse 6517B reading element {token!r}: expected a number with optional status "
        "N/O/Z/U/R/L and unit VDC/ADC/COUL/OHM, '<n>secs', '<n>RDNG#', '<n>Vsrc' or hh:mm:ss")


def _make(raw: float, status: str, unit: str) -> Reading:
    flag = _flag_for(raw, status)
    return Reading(value=raw if flag == FLAG_OK else math.nan, flag=flag, status=status, unit=unit)


def parse_readings(text: str, *, strict: bool = True) -> tuple[list[Reading], int]:
    """Parse a reply of :READ?/:FETC?/:TRAC:DATA? holding one or many readings.

    Returns (readings, malformed): each reading element starts a new Reading and the elements
    after it (timestamp, number, V-source) attach to it. With ``strict`` the first bad element
    raises InstrumentError; otherwise bad elements (and the orphans after a bad reading) are
    skipped and counted so that one corrupted reading never loses the rest of a buffer.
    """
    readings: list[Reading] = []
    malformed = 0
    orphaned = False
    body = text.strip()
    if not body:
        if strict:
            raise InstrumentError("empty reply where 6517B readings were expected")
        return readings, 0
    for token in body.split(","):
        try:
            kind, val = parse_token(token)
        except InstrumentError:
            if strict:
                raise
            malformed += 1
            orphaned = True  # the elements that follow belong to the lost reading
            continue
        if kind == "reading":
            raw, status, unit = val  # type: ignore[misc]
            readings.append(_make(raw, status, unit))
            orphaned = False
            continue
        if orphaned or not readings:
            if strict:
                raise InstrumentError(f"6517B element {token!r} has no reading before it")
            continue
        last = readings[-1]
        if kind == "tst":
            last.timestamp_s = float(val)  # type: ignore[arg-type]
        elif kind == "rnum":
            last.number = int(val)  # type: ignore[arg-type]
        elif kind == "vsrc":
            last.vsource_v = float(val)  # type: ignore[arg-type]
    return readings, malformed


def parse_reading(text: str) -> Reading:
    """Parse a reply that must hold exactly one reading (strict)."""
    readings, _ = parse_readings(text, strict=True)
    if len(readings) != 1:
        raise InstrumentError(f"expected one 6517B reading, got {len(readings)} in {text!r}")
    return readings[0]
