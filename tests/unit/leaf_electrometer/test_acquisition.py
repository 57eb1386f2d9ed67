"""The acquisition loop against the virtual 6517B: truth, malformed data, link drop/recovery."""

import time

import numpy as np
import pytest

from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig, readings_to_block
from leaf_electrometer.readings import FLAG_INTERPOLATED, FLAG_OK, Reading


def collect(acq, until, timeout=20.0):
    blocks, events = [], []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not until(blocks, events):
        try:
            b, e = acq.blocks.get(timeout=0.1)
        except Exception:  # noqa: BLE001 - queue.Empty
            continue
        blocks.append(b)
        events += e
    return blocks, events


def test_events_match_the_instruments_truth(make_rig):
    rig = make_rig()
    wall0 = time.time() - rig.signal.now()
    acq = Acquisition(AcquisitionConfig(resource=rig.resource, points=500)).start()
    try:
        blocks, events = collect(acq, lambda b, e: len(b) >= 4)
    finally:
        acq.stop()
    assert len(blocks) >= 4
    assert [b.first_index for b in blocks] == [500 * k for k in range(len(blocks))]
    truth = [
        t
        for t in rig.truth
        if blocks[0].t0_s - wall0 + 0.02 < t.time_s < blocks[-1].t0_s - wall0 + 0.98
    ]
    assert len(truth) >= 25
    matched = with_charge = 0
    for e in events:
        same = [t for t in rig.truth if t.kind == e.kind]
        tr = min(same, key=lambda t: abs(t.time_s - (e.time_s - wall0)))
        # timing: within 5 ms; an event in a re-arm gap (~15 ms between runs) is stamped at the
        # first sample after it and has no charge (NaN): it moved while nobody was measuring
        if abs(tr.time_s - (e.time_s - wall0)) < 0.005:
            matched += 1
        if np.isfinite(e.charge_c):
            with_charge += 1
            # Q(t+w)-Q(t-w) on both sides; noise 2 pC per reading: 5 % is ~20 sigma of noise,
            # the rest is the +-1 sample (2 ms) offset between the two windows
            assert e.charge_c == pytest.approx(tr.charge_c, rel=0.05), (
                e.time_s - wall0,
                tr.time_s,
                [(b.t0_s - wall0, b.values.size) for b in blocks],
            )
    assert matched >= 0.9 * len(truth)
    assert with_charge >= 0.85 * len(truth)
    assert acq.stats.malformed == 0 and acq.stats.reconnects == 0


def test_malformed_reading_is_skipped_counted_and_the_rest_kept(make_rig):
    def corrupt(handler):
        state = {"n": 0}

        def wrapped(line):
            reply = handler(line)
            if line.startswith(":TRAC:DATA?") and state["n"] == 0:
                state["n"] += 1
                parts = reply.split(",")
                parts[3 * 7] = "+1.2E-1#?garbage"  # reading 7 of the first run
                return ",".join(parts)
            return reply

        return wrapped

    rig = make_rig(handler_wrap=corrupt)
    acq = Acquisition(
        AcquisitionConfig(resource=rig.resource, points=100, buffer_mode="runs")
    ).start()
    try:
        blocks, _ = collect(acq, lambda b, e: len(b) >= 2)
    finally:
        acq.stop()
    first = blocks[0]
    assert acq.stats.malformed == 1
    assert first.flags is not None and first.flags[7] == FLAG_INTERPOLATED
    assert np.isnan(first.values[7])
    assert np.isfinite(np.delete(first.values, 7)).all()
    assert blocks[1].flags is None


@pytest.mark.parametrize("mode", ["runs", "continuous"])
def test_a_reading_cut_short_is_no_value_no_shift_no_false_impact(make_rig, mode):
    # on the wire a reading loses its tail ('+1.234500E-07NCOUL,+0000'): before, '+0000'
    # parsed as a valid 0.0, the block fell back to placing by position (every later sample
    # one slot late) and in charge mode each 0.0 was a false impact. Here the same readings
    # (by number) are cut in every reply, so that re-reading the ring cannot heal them.
    cut = (5, 60, 61, 150)
    sent, runs = {}, []

    def truncate(handler):
        def wrapped(line):
            reply = handler(line)
            if not line.startswith(":TRAC:DATA?") or not reply:
                return reply
            parts = reply.split(",")
            runs.append({})
            for i in range(0, len(parts) - 2, 3):
                n = int(parts[i + 2][:-5])
                sent[n] = runs[-1][n] = float(parts[i][:13])
                if n < 600 and n % 200 in cut:
                    parts[i + 1], parts[i + 2] = "+0000", ""
            return ",".join(p for p in parts if p)

        return wrapped

    rig = make_rig(handler_wrap=truncate)
    acq = Acquisition(
        AcquisitionConfig(resource=rig.resource, points=200, buffer_mode=mode)
    ).start()
    try:
        blocks, events = collect(acq, lambda b, e: len(b) >= 4)
    finally:
        acq.stop()
    assert acq.stats.malformed >= 3 * len(cut)
    for k, b in enumerate(blocks[:3]):
        assert b.flags is not None
        assert np.flatnonzero(b.flags == FLAG_INTERPOLATED).tolist() == list(cut)
        # no shift: every other slot holds exactly the reading the instrument took there
        if mode == "runs":  # each run is numbered from 0
            want = np.array([runs[k].get(j, np.nan) for j in range(200)])
        else:
            want = np.array([sent.get(200 * k + j, np.nan) for j in range(200)])
        assert np.delete(b.values, cut) == pytest.approx(np.delete(want, cut), rel=1e-6)
    wall0 = time.time() - rig.signal.now()
    for b in blocks[:3]:
        for k in cut:  # no event at a lost reading unless the instrument had a contact there
            t_cut = b.t0_s + k * b.period_s - wall0
            near = [e for e in events if abs(e.time_s - wall0 - t_cut) < 0.004]
            real = [t for t in rig.truth if abs(t.time_s - t_cut) < 0.008]
            assert not near or real, (k, near)


def test_link_drop_and_recovery_mid_run(make_rig):
    rig = make_rig()
    acq = Acquisition(
        AcquisitionConfig(
            resource=rig.resource,
            points=100,
            visa=__import__("leaf_electrometer.transport", fromlist=["VisaOptions"]).VisaOptions(
                timeout_s=0.5
            ),
        )
    ).start()
    try:
        before, _ = collect(acq, lambda b, e: len(b) >= 2)
        assert rig.server.drop_clients() >= 1  # the cable is pulled mid-run
        # blocks held at the drop come first (the first blocks of a ring wait for its clock
        # bounds), then those read after the reconnect (which end the outage)
        after, _ = collect(
            acq,
            lambda b, e: acq.stats.reconnects >= 1 and acq.stats.outage_since is None and b,
        )
    finally:
        acq.stop()
    assert acq.stats.reconnects >= 1
    assert acq.stats.link_gap_s > 0.0
    assert acq.stats.connected
    indices = [b.first_index for b in before + after]
    assert indices == sorted(indices) and len(set(indices)) == len(indices)  # nothing twice
    assert indices[:2] == [0, 100]  # nothing read before the drop is lost


def test_readings_to_block_places_by_number():
    rs = [Reading(1.0, number=10), Reading(2.0, number=11), Reading(4.0, number=13)]
    values, flags, over = readings_to_block(rs, 4)
    assert values[:2].tolist() == [1.0, 2.0] and np.isnan(values[2]) and values[3] == 4.0
    assert flags.tolist() == [FLAG_OK, FLAG_OK, FLAG_INTERPOLATED, FLAG_OK] and over == 0


class RefusingInstrument:
    """A 6517B that refuses one command of the configuration (-222 out of range)."""

    def __init__(self) -> None:
        self.errors: list[str] = []

    def write(self, command: str) -> None:
        if command.startswith(":SENS:CHAR:RANG "):
            self.errors.append('-222,"Parameter data out of range"')

    def query(self, command: str) -> str:
        if command == "*IDN?":
            return "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,4096123,A13/700x"
        assert command == ":SYST:ERR?", command
        return self.errors.pop(0) if self.errors else '0,"No error"'

    def close(self) -> None:
        pass


def test_refused_configuration_is_fatal_naming_the_command():
    acq = Acquisition(
        AcquisitionConfig(resource="GPIB0::27::INSTR", range_value=5e-9),
        transport_factory=RefusingInstrument,
    ).start()
    acq._thread.join(timeout=10.0)
    assert not acq.running
    assert acq.stats.last_error.startswith("fatal:")
    assert "':SENS:CHAR:RANG 5e-09' -> -222 Parameter data out of range" in acq.stats.last_error
    assert acq.blocks.empty() and acq.stats.reconnects == 0
    said = [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]
    assert any(level == "error" and ":SENS:CHAR:RANG 5e-09" in text for level, text in said)


def _said(acq):
    return [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]


def test_another_instrument_is_refused_naming_what_answered(make_rig):
    def model_2000(handler):
        return lambda line: (
            "KEITHLEY INSTRUMENTS INC.,MODEL 2000,1234567,A02"
            if line.strip() == "*IDN?"
            else handler(line)
        )

    rig = make_rig(handler_wrap=model_2000)
    acq = Acquisition(AcquisitionConfig(resource=rig.resource, points=100)).start()
    acq._thread.join(timeout=10.0)
    assert not acq.running and acq.blocks.empty()
    assert acq.stats.last_error.startswith("fatal:") and "MODEL 2000" in acq.stats.last_error
    assert any(lv == "error" and "not a Keithley 6517B" in t for lv, t in _said(acq))
    ok = Acquisition(
        AcquisitionConfig(resource=rig.resource, points=100, allow_other_model=True)
    ).start()
    try:
        blocks, _ = collect(ok, lambda b, e: len(b) >= 1)
    finally:
        ok.stop()
    assert blocks and "MODEL 2000" in ok.stats.identity


def test_zero_check_left_on_raises_warn_and_says_so(make_rig):
    from leaf_electrometer.node_msgs import acquisition_status

    rig = make_rig()
    acq = Acquisition(AcquisitionConfig(resource=rig.resource, points=100)).start()
    try:
        collect(acq, lambda b, e: len(b) >= 1)
        rig.instrument.s.zch = True  # someone presses ZCHK on the front panel
        # (blocks queued before it may still come first: the first ones of a ring are held)
        blocks, _ = collect(acq, lambda b, e: acq.stats.zero_check_on and acq.stats.zero_check)
    finally:
        acq.stop()
    assert acq.stats.zero_check_on and acq.stats.zero_check > 0

    level, message, _ = acquisition_status(acq)
    assert level == "warn" and "zero check ON" in message
    assert any(lv == "warn" and "zero check is ON" in t for lv, t in _said(acq))
