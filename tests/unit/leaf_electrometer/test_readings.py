"""Parser of the 6517B reading formats (manual p.14-53/54; notes §1.4)."""

import math

import numpy as np
import pytest

from leaf_electrometer.acquisition import readings_to_block
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.readings import (
    FLAG_INTERPOLATED,
    FLAG_OK,
    FLAG_OVERFLOW,
    FLAG_ZERO_CHECK,
    Layout,
    parse_buffer,
    parse_reading,
    parse_readings,
)


@pytest.mark.parametrize(
    "text, value, status, unit",
    [
        ("+1.234567E-09NCOUL", 1.234567e-09, "N", "COUL"),  # PyMeasure returns None for this
        ("-2.000000E-06NADC", -2e-06, "N", "ADC"),
        ("+1.234567E+00NVDC", 1.234567, "N", "VDC"),
        ("+1.000000E+06NOHM", 1e6, "N", "OHM"),
        ("+1.000000E+06OHM", 1e6, "N", "OHM"),  # unit without status letter
        ("+5.0E-01RVDC", 0.5, "R", "VDC"),
        ("+0.000000E+00UCOUL", 0.0, "U", "COUL"),
        ("-3.5E-12", -3.5e-12, "N", ""),  # bare float (:FORM:ELEM READ)
        ("12.5", 12.5, "N", ""),
        ("+1.5E-09N", 1.5e-9, "N", ""),  # status without unit
    ],
)
def test_reading_values(text, value, status, unit):
    r = parse_reading(text)
    assert r.value == pytest.approx(value, rel=1e-12)
    assert (r.status, r.unit, r.flag) == (status, unit, FLAG_OK)


def test_full_element_set():
    r = parse_reading("+1.234567E-09NCOUL,+0000012.345secs,+00001RDNG#,+0001.000Vsrc")
    assert r.value == pytest.approx(1.234567e-9)
    assert r.timestamp_s == pytest.approx(12.345)
    assert r.number == 1
    assert r.vsource_v == pytest.approx(1.0)


def test_real_time_clock_timestamp():
    # logged by a user with :SYST:TST:TYPE RTCL (notes §1.4)
    r = parse_reading("+01.01103E+00NVDC,09:00:20.00,26-Mar-2015,+01945RDNG#,+0001.000Vsrc")
    assert r.value == pytest.approx(1.01103)
    assert r.timestamp_s == pytest.approx(9 * 3600 + 20.0)
    assert r.number == 1945


@pytest.mark.parametrize(
    "text, flag",
    [
        ("+9.910000E+37ZCOUL", FLAG_ZERO_CHECK),
        ("+9.91E37", FLAG_ZERO_CHECK),  # bare: recognised by the number
        ("+9.900000E+37OVDC", FLAG_OVERFLOW),
        ("+9.9E37", FLAG_OVERFLOW),
        ("-9.9E37", FLAG_OVERFLOW),
        ("+1.0E+00LVDC", FLAG_OVERFLOW),  # out of limits
    ],
)
def test_flags_not_numbers(text, flag):
    r = parse_reading(text)
    assert r.flag == flag
    assert math.isnan(r.value)


def test_buffer_of_many_readings():
    text = ",".join(f"+{k}.0E-10NCOUL,+{k:07.3f}secs,+{k:05d}RDNG#" for k in range(5))
    readings, bad = parse_readings(text)
    assert bad == 0
    assert [r.number for r in readings] == [0, 1, 2, 3, 4]
    assert [r.value for r in readings] == pytest.approx([k * 1e-10 for k in range(5)])


@pytest.mark.parametrize(
    "garbage", ["", "hello", "+1.2E-09XCOUL", "1.2.3", "+1.0E-9NCOULX", "NaN", "+00001RDNG"]
)
def test_garbage_raises_naming_the_text(garbage):
    with pytest.raises(InstrumentError) as info:
        parse_readings(garbage)
    if garbage:
        assert repr(garbage.strip()) in str(info.value) or garbage in str(info.value)


def test_lenient_mode_skips_and_counts_without_losing_the_rest():
    text = (
        "+1.0E-10NCOUL,+0000000.000secs,+00000RDNG#,"
        "+2.0E-1?garbled,+0000000.002secs,+00001RDNG#,"
        "+3.0E-10NCOUL,+0000000.004secs,+00002RDNG#"
    )
    readings, bad = parse_readings(text, strict=False)
    assert bad == 1
    assert [r.number for r in readings] == [0, 2]  # orphans of the bad one are dropped
    assert readings[1].value == pytest.approx(3e-10)
    with pytest.raises(InstrumentError, match="garbled"):
        parse_readings(text, strict=True)


def test_orphan_element_is_an_error_in_strict_mode():
    with pytest.raises(InstrumentError, match="no reading before it"):
        parse_readings("+0000001.000secs,+1.0E-9NCOUL")


def _buffer(n, cut=None, number0=0):
    """n charge readings as the 6517B sends them; reading ``cut`` is cut short on the wire
    (value and the start of its timestamp arrive, the rest of it is lost)."""
    parts = []
    for k in range(n):
        text = f"+{1.0 + k:.6E}NCOUL,+{0.002 * k:011.3f}secs,+{number0 + k:05d}RDNG#"
        if k == cut:
            text = f"+{1.0 + k:.6E}NCOUL,+0000"
        parts.append(text)
    return ",".join(parts)


def test_a_reading_cut_short_is_malformed_and_shifts_nothing():
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    readings, bad = parse_buffer(_buffer(10, cut=4), layout)
    assert bad == 1
    assert [r.number for r in readings] == [0, 1, 2, 3, 5, 6, 7, 8, 9]
    assert all(r.value == pytest.approx(1.0 + r.number) for r in readings)  # no 0.0 from '+0000'
    values, flags, _ = readings_to_block(readings, 10)
    assert np.isnan(values[4]) and flags[4] == FLAG_INTERPOLATED
    assert np.delete(values, 4) == pytest.approx(np.delete(np.arange(10) + 1.0, 4))


@pytest.mark.parametrize(
    "broken",
    [
        "+1.000000E+00NCOUL,+0000000.000secs",  # reading number missing
        "+1.000000E+00COUL,+0000000.000secs,+00000RDNG#",  # status letter missing
        "+1.000000E+00N,+0000000.000secs,+00000RDNG#",  # unit missing
        "+1.0000,+0000000.000secs,+00000RDNG#",  # value cut short
        "+1.000000E+00NCOUL,+00000RDNG#",  # timestamp missing
        "+1.000000E+00NCOUL,+0000000.000secs,+000",  # reading number cut short
    ],
)
def test_every_configured_element_must_be_there(broken):
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    good = "+2.000000E+00NCOUL,+0000000.002secs,+00001RDNG#"
    readings, bad = parse_buffer(broken + "," + good, layout)
    assert bad == 1
    assert [(r.number, r.value) for r in readings] == [(1, 2.0)]


def test_first_reading_lost_keeps_slots_by_number():
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    readings, bad = parse_buffer(_buffer(6, cut=0), layout)
    assert bad == 1 and readings[0].number == 1
    values, flags, _ = readings_to_block(readings, 6)
    assert np.isnan(values[0]) and values[1:] == pytest.approx([2, 3, 4, 5, 6])


def test_bare_readings_keep_their_place():
    readings, bad = parse_buffer("+1.5E-09,garbage,+2.5E-09", Layout.of(("READ",)))
    assert bad == 1
    values, flags, _ = readings_to_block(readings, 3)
    assert values[0] == pytest.approx(1.5e-9) and np.isnan(values[1])
    assert values[2] == pytest.approx(2.5e-9)


def test_a_ring_read_parsing_only_the_wanted_readings_is_the_strict_parse():
    """The driver parses only the readings of a ring read it still needs (the whole ring comes
    at every poll): on replies cut, garbled and glued at random, the wanted readings are what
    the strict parse of the whole reply gives, and a reply with bad readings is never clean."""
    import random

    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    rng = random.Random(1)
    good = [
        f"{rng.choice('+-')}1.2345{k % 10}E-0{k % 9}{rng.choice('NNNNOZ')}"
        f"{rng.choice(['VDC', 'COUL'])},+{12.345 + k * 0.002:011.3f}secs,+{k:05d}RDNG#"
        for k in range(40)
    ]

    def key(readings):
        return [(repr(r.value), r.flag, r.unit, r.timestamp_s, r.number) for r in readings]

    for _ in range(1500):
        text = list(",".join(good[: rng.randint(0, 40)]))
        for _ in range(rng.randint(0, 4)):
            if not text:
                break
            i, op = rng.randrange(len(text)), rng.random()
            if op < 0.3:
                del text[i : i + rng.randint(1, 30)]
            elif op < 0.6:
                text.insert(i, rng.choice(",x E+-.#N0 \r"))
            else:
                text[i] = rng.choice(",x E+-.#N0RDNG")
        text = "".join(text) + rng.choice(["", "", ",", " ,", ",+1.2"])
        whole, bad = parse_buffer(text, layout)
        every, bad_every = parse_buffer(text, layout, want=lambda n: np.ones(n.size, bool))
        assert key(every) == key(whole) and (bad == 0) == (bad_every == 0), text
        odd, _ = parse_buffer(text, layout, want=lambda n: n % 2 == 1)
        assert key(odd) == key([r for r in whole if r.number % 2 == 1]), text


def test_a_ring_read_cut_short_keeps_the_readings_before_and_reports_the_cut_one():
    """A reply cut short in its newest reading (a timeout mid-line): the wanted readings
    before it are all there, each field checked, and the cut one counts as malformed."""
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    readings, bad = parse_buffer(_buffer(30, cut=29), layout, want=lambda n: n >= 20)
    assert [r.number for r in readings] == list(range(20, 29)) and bad == 1
    assert [r.value for r in readings] == [1.0 + k for k in range(20, 29)]
    assert [r.timestamp_s for r in readings] == [round(0.002 * k, 3) for k in range(20, 29)]
    assert {r.timestamp_res_s for r in readings} == {0.001}


def test_a_ring_read_with_a_floor_is_the_strict_parse_of_its_newest_run():
    """With ``floor`` only the run of readings that ends with the newest is looked at (a 4 s
    ring sends ~2000 readings a poll, ~25 of them new), the reply oldest first or in memory
    order (wrapped anywhere, as the strict emulator sends it). On replies cut, garbled and
    glued at random it gives the strict parse of the whole reply restricted to the wanted
    numbers from ``floor`` on -- all of them when the numbers still wrap cleanly, a part
    (never another reading) when a garbled number ends the run early."""
    import random
    import re

    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    rng = random.Random(2)
    good = [
        f"{rng.choice('+-')}1.2345{k % 10}E-0{k % 9}{rng.choice('NNNNOZ')}"
        f"{rng.choice(['VDC', 'COUL'])},+{12.345 + k * 0.002:011.3f}secs,+{k:05d}RDNG#"
        for k in range(60)
    ]

    def key(readings):
        return [(repr(r.value), r.flag, r.unit, r.timestamp_s, r.number) for r in readings]

    clean = 0
    for _ in range(2000):
        ring = good[: rng.randint(0, 60)]
        wrap = rng.randint(0, len(ring)) if rng.random() < 0.5 else 0
        text = list(",".join(ring[wrap:] + ring[:wrap]))  # memory order: newest mid-reply
        for _ in range(rng.choice([0, 0, 1, 2, 3])):
            if not text:
                break
            i, op = rng.randrange(len(text)), rng.random()
            if op < 0.3:
                del text[i : i + rng.randint(1, 30)]
            elif op < 0.6:
                text.insert(i, rng.choice(",x E+-.#N0 \r"))
            else:
                text[i] = rng.choice(",x E+-.#N0RDNG")
        text = "".join(text) + rng.choice(["", "", ",", " ,", ",+1.2"])
        floor = rng.randint(0, 60)
        whole, _ = parse_buffer(text, layout)
        odd, _ = parse_buffer(text, layout, want=lambda n: n % 2 == 1, floor=floor)
        expected = [r for r in whole if r.number % 2 == 1 and r.number >= floor]
        numbers = [int(n) for n in re.findall(r"([+-]?\d+)RDNG#", text)]
        top = numbers.index(max(numbers)) + 1 if numbers else 0
        if numbers[top:] + numbers[:top] == sorted(numbers):  # ascending, wrapped once
            assert sorted(key(odd)) == sorted(key(expected)), text
            clean += 1
        else:
            assert set(key(odd)) <= set(key(expected)), text
    assert clean > 1500


def test_a_ring_read_with_a_floor_reads_only_its_newest_run():
    """The point of ``floor``: the numbers of the old readings are not read at all (here a
    reading older than the floor whose number no parser could read goes unnoticed, where
    the whole reply would be parsed field by field)."""
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    ring = _buffer(2000).split(",")
    ring[3 * 500 + 2] = "+00xx0RDNG#"  # reading 500's number, unreadable
    text = ",".join(ring[3 * 1200 :] + ring[: 3 * 1200])  # memory order, newest at 1199
    readings, bad = parse_buffer(text, layout, want=lambda n: n >= 0, floor=1990)
    assert [r.number for r in readings] == list(range(1990, 2000)) and bad == 0
    readings, bad = parse_buffer(text, layout, want=lambda n: n >= 1990)
    assert [r.number for r in readings] == list(range(1990, 2000)) and bad == 1
