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

import functools
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from leaf_electrometer.errors import InstrumentError

FLAG_OK = 0
FLAG_OVERFLOW = 1
FLAG_ZERO_CHECK = 2
FLAG_INTERPOLATED = 3

OVERFLOW_VALUE = 9.9e37
ZERO_CHECK_VALUE = 9.91e37

UNITS = {
    "VDC": ("voltage", "V"),
    "ADC": ("current", "A"),
    "COUL": ("charge", "C"),
    "OHM": ("resistance", "Ohm"),
}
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
    timestamp_res_s: float = 0.0  # print resolution of the timestamp (0.001 for 'x.xxxsecs')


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
        "N/O/Z/U/R/L and unit VDC/ADC/COUL/OHM, '<n>secs', '<n>RDNG#', '<n>Vsrc' or hh:mm:ss"
    )


def _make(raw: float, status: str, unit: str) -> Reading:
    flag = _flag_for(raw, status)
    return Reading(value=raw if flag == FLAG_OK else math.nan, flag=flag, status=status, unit=unit)


def parse_readings(text: str, *, strict: bool = True) -> tuple[list[Reading], int]:
    """Parse a reply whose element layout is not known (a single ``:READ?`` in tests, files).

    Each reading element starts a new Reading and the elements after it attach to it. With
    ``strict`` the first bad element raises InstrumentError; otherwise bad elements (and the
    orphans after a bad reading) are skipped and counted. Buffers read by the driver go through
    ``parse_buffer`` instead, which knows the configured elements and checks every one.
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


# Elements the strict buffer parser knows, in the order the instrument sends them (manual
# p.14-53: fixed order whatever the order of the :FORM:ELEM list). STAT and UNIT are attached
# to the reading itself; CHAN/HUM/ETEM are not used by the driver.
LAYOUT_ELEMENTS = ("READ", "STAT", "UNIT", "TST", "RNUM", "VSO")


@dataclass(frozen=True)
class Layout:
    """What every reading of a reply must carry (from the configured ``:FORM:ELEM``)."""

    status: bool = True
    unit: bool = True
    timestamp: bool = True
    number: bool = True
    vsource: bool = False

    @classmethod
    def of(cls, elements: Sequence[str]) -> Layout:
        items = {str(e).strip().upper()[:4] for e in elements}
        unknown = items - set(LAYOUT_ELEMENTS)
        if "READ" not in items or unknown:
            raise InstrumentError(
                f"reading elements {list(elements)!r}: the buffer parser needs READ and takes "
                f"only {list(LAYOUT_ELEMENTS)}"
            )
        return cls(
            "STAT" in items, "UNIT" in items, "TST" in items, "RNUM" in items, "VSO" in items
        )

    @property
    def size(self) -> int:
        """Comma-separated fields per reading (an RTC timestamp adds a date field)."""
        return 1 + self.timestamp + self.number + self.vsource


_STRICT_NUM = r"[+-]?\d+\.\d+E[+-]?\d+"


def _reading_pattern(layout: Layout) -> re.Pattern:
    stat = "([NORZUL])" if layout.status else "()"
    unit = "(VDC|ADC|COUL|OHM)" if layout.unit else "()"
    # a bare number is accepted only when neither status nor unit is configured: a fragment
    # such as '+0000' (a timestamp cut short) must never pass for a reading
    num = _STRICT_NUM if (layout.status or layout.unit) else _NUM
    return re.compile(rf"^({num}){stat}{unit}$", re.IGNORECASE)


def parse_buffer(
    text: str,
    layout: Layout,
    want: Callable[[np.ndarray], np.ndarray] | None = None,
    floor: int | None = None,
) -> tuple[list[Reading], int]:
    """Parse ``:TRAC:DATA?`` / ``:FETC?`` replies strictly against ``layout``.

    A reading is kept only when every configured element is present and well formed; anything
    else (a line cut short, a garbled character, a missing reading number) makes that reading
    malformed. After a malformed one the parser resynchronises on the next field that is a
    complete reading element, so one bad reading never shifts or loses the others. Returns
    (readings, malformed) where malformed counts the bad readings (or runs of stray fields).

    ``want(numbers) -> mask``: only readings whose number it accepts are parsed and returned
    (layouts whose last element is the reading number). A ring read sends every stored
    reading each time, most of them already taken: the reply is cut after each ``RDNG#``
    and a piece whose number is not wanted is skipped unparsed (a malformed fragment in such
    a piece is not counted); every other piece goes through the strict parser, which then
    counts each bad reading on its own (a whole reply counts a run of them once). A reply
    not cut cleanly that way (junk glued to a number) is parsed whole.

    ``floor`` (with ``want``): no reading numbered below it is wanted, and the reply is a
    ring's: its numbers ascend from its oldest reading to its newest, starting anywhere in
    the reply (memory order) -- the wanted ones are the run that ends with the newest. Only
    that run's numbers are read (the newest found by bisection, the run walked back from it)
    instead of every reading's: ~2000 at each 50 ms poll of a 4 s ring, the driver's largest
    cost. A reading whose number is garbled can end the run early: the readings before it
    are read again on the next poll (still in the ring), or, once past their chance, said
    lost.
    """
    body = text.strip()
    if want is None or not layout.number or layout.vsource or not body:
        return _parse_fields(body.split(",") if body else [], layout, want)
    if floor is not None:
        wanted = want
        want = lambda m: np.asarray(wanted(m), dtype=bool) & (m >= floor)  # noqa: E731
    pieces = body.split("RDNG#")
    n = len(pieces) - 1  # pieces ending in a reading number
    try:
        if body.count("RDNG#,") != n - (not pieces[-1]):
            raise ValueError  # junk glued to a number: that reading is malformed
        run = _newest_run(pieces, n, floor) if floor is not None and n > 2 else None
        if run is None:
            index = np.arange(n)
            numbers = np.fromiter((int(p.rpartition(",")[2]) for p in pieces[:-1]), np.int64, n)
        else:
            index, numbers = run
    except ValueError:
        return _parse_fields(body.split(","), layout, want)  # the strict parser says what
    return _parse_pieces(index, numbers, pieces, layout, want)


def _number(piece: str) -> int:
    return int(piece.rpartition(",")[2])  # ValueError: not cut cleanly


def _newest_run(pieces: list[str], n: int, floor: int) -> tuple[np.ndarray, np.ndarray]:
    """(piece indices, numbers) of the run of readings numbered from ``floor`` on that ends
    with the newest reading of a ring read, oldest first; the newest is where the ascending
    numbers wrap (or the last piece), found by bisection against the first piece's number."""
    first = _number(pieces[0])
    if _number(pieces[n - 1]) >= first:
        newest = n - 1  # oldest first (or not yet wrapped)
    else:
        lo, hi = 0, n - 1  # number(lo) >= first > number(hi)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if _number(pieces[mid]) >= first:
                lo = mid
            else:
                hi = mid
        newest = lo
    index: list[int] = []
    numbers: list[int] = []
    k = newest
    for _ in range(n):
        x = _number(pieces[k])
        if x < floor:
            break
        index.append(k)
        numbers.append(x)
        k = k - 1 if k else n - 1
    return np.array(index[::-1], dtype=np.int64), np.array(numbers[::-1], dtype=np.int64)


def _parse_pieces(
    index: np.ndarray, numbers: np.ndarray, pieces: list[str], layout: Layout, want: Callable
) -> tuple[list[Reading], int]:
    """The wanted pieces (``index``, numbered ``numbers``) of a reply cut at each ``RDNG#``
    through the strict parser (each piece but the first begins with the comma after the
    previous ``RDNG#``; the last one is what follows the final ``RDNG#``)."""
    take = index[np.asarray(want(numbers), dtype=bool)] if len(index) else index
    readings: list[Reading] = []
    malformed = 0
    whole = _piece_pattern(layout)
    for k in take.tolist():
        piece = pieces[k][1:] if k else pieces[k]
        # (one reading per piece, its number wanted: no second look at it)
        m = whole.fullmatch(piece) if whole is not None else None
        if m is not None:  # the usual piece, in one match: what _parse_fields gives for it
            r = _make(float(m.group(1)), (m.group(2) or "N").upper(), (m.group(3) or "").upper())
            r.timestamp_s = float(m.group(4))
            r.timestamp_res_s = _resolution(m.group(4))
            r.number = int(m.group(5))
            readings.append(r)
            continue
        got, bad = _parse_fields((piece + "RDNG#").split(","), layout)
        readings += got
        malformed += bad
    if pieces[-1]:  # after the final RDNG#: a fragment
        got, bad = _parse_fields(pieces[-1][1:].split(","), layout, want)
        readings += got
        malformed += bad
    return readings, malformed


@functools.lru_cache(maxsize=16)
def _piece_pattern(layout: Layout) -> re.Pattern | None:
    """One reading of a ring read up to its ``RDNG#`` (reading, relative timestamp, number),
    for the layouts the driver uses; None for others (RTC timestamps: field by field)."""
    if not (layout.timestamp and layout.number) or layout.vsource:
        return None
    reading = _reading_pattern(layout).pattern[1:-1]  # without ^ and $
    return re.compile(rf"{reading},({_NUM})secs,([+-]?\d+)", re.IGNORECASE)


def _parse_fields(
    fields: list[str], layout: Layout, want: Callable[[int], bool] | None = None
) -> tuple[list[Reading], int]:
    """The field-by-field strict parser (``parse_buffer``; its pieces with ``want``)."""
    readings: list[Reading] = []
    malformed = 0
    pat = _reading_pattern(layout)
    i, n = 0, len(fields)
    while i < n:
        m = pat.match(fields[i].strip())
        if not m and layout.size == 1:
            # bare readings: one field each, so a bad field still holds its reading's place
            malformed += 1
            readings.append(Reading(math.nan, FLAG_INTERPOLATED, status="?"))
            i += 1
            continue
        if not m:
            malformed += 1
            i += 1
            while i < n and not pat.match(fields[i].strip()):
                i += 1  # stray fields of the same broken reading
            continue
        j = i + 1
        r = _make(float(m.group(1)), (m.group(2) or "N").upper(), (m.group(3) or "").upper())
        ok = True
        if layout.timestamp:
            ok, j = _take_timestamp(fields, j, r)
        if ok and layout.number:
            mm = _RNUM.match(fields[j].strip()) if j < n else None
            ok = mm is not None
            if ok:
                r.number = int(mm.group(1))
                j += 1
        if ok and layout.vsource:
            mm = _VSRC.match(fields[j].strip()) if j < n else None
            ok = mm is not None
            if ok:
                r.vsource_v = float(mm.group(1))
                j += 1
        if not ok:
            malformed += 1
            i = j if j > i + 1 else i + 1
            while i < n and not pat.match(fields[i].strip()):
                i += 1
            continue
        if want is None or want(np.array([r.number]))[0]:
            readings.append(r)
        i = j
    return readings, malformed


def _resolution(number: str) -> float:
    digits = number.split(".")[1] if "." in number else ""
    digits = digits.split("E")[0].split("e")[0]
    return 10.0 ** -len(digits)


def _take_timestamp(fields: list[str], j: int, r: Reading) -> tuple[bool, int]:
    if j >= len(fields):
        return False, j
    tok = fields[j].strip()
    m = _TST.match(tok)
    if m:
        r.timestamp_s = float(m.group(1))
        r.timestamp_res_s = _resolution(m.group(1))
        return True, j + 1
    m = _CLOCK.match(tok)
    if m and j + 1 < len(fields) and _DATE.match(fields[j + 1].strip()):
        r.timestamp_s = int(m.group(1)) * 3600.0 + int(m.group(2)) * 60.0 + float(m.group(3))
        r.timestamp_res_s = _resolution(m.group(3))
        return True, j + 2
    return False, j


def parse_reading(text: str) -> Reading:
    """Parse a reply that must hold exactly one reading (strict)."""
    readings, _ = parse_readings(text, strict=True)
    if len(readings) != 1:
        raise InstrumentError(f"expected one 6517B reading, got {len(readings)} in {text!r}")
    return readings[0]
