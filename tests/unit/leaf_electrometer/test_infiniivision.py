"""InfiniiVision 7000 driver: protocol replay with binary blocks, preamble conversion, loop."""

import time

import numpy as np
import pytest

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.gap_sources import flapping_gap
from leaf_electrometer.infiniivision import InfiniiVision7000, Preamble, convert
from leaf_electrometer.protocol import ProtocolAdapter
from leaf_electrometer.scope_acquisition import ScopeAcquisition, ScopeConfig
from leaf_electrometer.scpi_server import ScpiServer
from leaf_electrometer.transport import VisaOptions, parse_block
from leaf_electrometer.virtual_scope import VirtualScope
from leaf_electrometer.virtual_signal import SignalThread, VirtualSignal

# the example preamble of pymeasure's DSOX1102G tests (notes §2)
PRE = "1,0,4,1,1.6E-08,-5.0E-04,0,7.851759E-04,0,32768"


def block(payload: bytes) -> bytes:
    return b"#8" + f"{len(payload):08d}".encode() + payload


def test_preamble_and_word_conversion_exact():
    pre = Preamble.parse(PRE)
    codes = np.array([32768, 32769, 65535, 1], dtype=">u2")
    volts = convert(codes.tobytes(), pre)
    expected = (codes.astype(float) - 32768) * 7.851759e-4
    assert volts == pytest.approx(expected, rel=1e-15)
    assert pre.x_origin == -5e-4 and pre.x_increment == 1.6e-8


def test_byte_little_endian_and_holes():
    pre = Preamble.parse("0,0,3,1,1e-6,0,0,0.1,0.0,128")
    v = convert(bytes([128, 0, 255]), pre)
    assert v[0] == 0.0 and np.isnan(v[1]) and v[2] == pytest.approx(12.7)
    pre_w = Preamble.parse("1,0,2,1,1e-6,0,0,1.0,0.0,0")
    assert convert(np.array([1, 2], "<u2").tobytes(), pre_w, big_endian=False).tolist() == [1, 2]


@pytest.mark.parametrize(
    "text, words",
    [
        ("1,0,4", "must have 10 fields, got 3"),
        ("1,0,x,1,1,1,1,1,1,1", "not a number"),
    ],
)
def test_bad_preamble(text, words):
    with pytest.raises(InstrumentError, match=words):
        Preamble.parse(text)


def test_peak_and_ascii_are_refused():
    with pytest.raises(InstrumentError, match="PEAK-detect"):
        convert(b"\x00\x01", Preamble.parse("1,1,1,1,1,0,0,1,0,0"))
    with pytest.raises(InstrumentError, match="format 4"):
        convert(b"1", Preamble.parse("4,0,1,1,1,0,0,1,0,0"))


def test_bad_blocks():
    with pytest.raises(InstrumentError, match="IEEE 488.2 block"):
        parse_block(b"1234")
    with pytest.raises(InstrumentError, match="announced 10 bytes, got 2"):
        parse_block(b"#210ab")


def test_protocol_configure_digitize_read():
    payload = np.array([32768, 40000, 20000, 32768], ">u2").tobytes()
    pairs = [
        (":WAV:FORM WORD", None),
        (":WAV:BYT MSBF", None),
        (":WAV:UNS 1", None),
        (":WAV:POIN:MODE RAW", None),
        (":WAV:POIN 100", None),
        (":TIM:REF LEFT", None),
        (":DIG CHAN1,CHAN2", None),
        (":WAV:SOUR CHAN1", None),
        (":WAV:PRE?", PRE),
        (":WAV:DATA?", block(payload)),
    ]
    with ProtocolAdapter(pairs) as ad:
        s = InfiniiVision7000(ad)
        s.configure("WORD", 100, "RAW")
        s.digitize(("CHAN1", "CHAN2"))
        pre, v = s.read_waveform("CHAN1")
        assert v[1] == pytest.approx((40000 - 32768) * 7.851759e-4)


def test_point_count_mismatch_is_an_error():
    pairs = [
        (":WAV:SOUR CHAN1", None),
        (":WAV:PRE?", PRE),
        (":WAV:DATA?", block(np.zeros(3, ">u2").tobytes())),
    ]
    with ProtocolAdapter(pairs) as ad:
        with pytest.raises(InstrumentError, match="announced 4 points, the block holds 3"):
            InfiniiVision7000(ad).read_waveform("CHAN1")


def test_bad_channel():
    with ProtocolAdapter([]) as ad:
        with pytest.raises(InstrumentError, match="channel='CHAN9' is not allowed"):
            InfiniiVision7000(ad).digitize(("CHAN9",))


def test_scope_loop_against_the_virtual_scope():
    truth = []
    signal = VirtualSignal(flapping_gap(), on_truth=truth.append)
    scope = VirtualScope(signal, noise_v=0.05)
    thread = SignalThread(signal).start()
    wall0 = time.time() - signal.now()
    with ScpiServer(scope.handle, port=0) as srv:
        acq = ScopeAcquisition(
            ScopeConfig(
                resource=f"TCPIP::127.0.0.1::{srv.port}::SOCKET",
                points=50_000,
                timebase_s_per_div=0.04,
                visa=VisaOptions(timeout_s=5.0),
            )
        ).start()
        blocks, events = [], []
        deadline = time.monotonic() + 30
        while len(blocks) < 3 and time.monotonic() < deadline:
            try:
                b, e = acq.blocks.get(timeout=0.2)
            except Exception:  # noqa: BLE001 - queue.Empty
                continue
            blocks.append(b)
            events += e
        acq.stop()
    thread.stop()
    assert len(blocks) == 3
    for k, b in enumerate(blocks):
        assert b.values.size == 50_000 and b.first_index == 50_000 * k
        assert b.period_s == pytest.approx(0.4 / 50_000)
        assert b.source.endswith(":CHAN1") and b.unit == "V"
    # peaks of V = I R across 10 MOhm: the model gives ~10 V for 5 mm / 5 Hz flapping
    peak = np.nanmax(np.abs(np.concatenate([b.values for b in blocks])))
    assert 5.0 < peak < 20.0
    t_truth = np.array([t.time_s for t in truth])
    assert len(events) >= 8
    with_charge = []
    for e in events:
        same = [t for t in truth if t.kind == e.kind]
        tr = min(same, key=lambda t: abs(t.time_s - (e.time_s - wall0)))
        # scope stamps: host time of :DIGitize (latency of a loaded machine: a few ms)
        assert abs(tr.time_s - (e.time_s - wall0)) < 0.01
        if np.isfinite(e.charge_c):  # NaN: its window reaches past the record (records are
            # 0.4 s with transfer gaps between them)
            with_charge.append(e)
            # V/R integrated: the same charge as Q(t+w)-Q(t-w); 10 % for noise and 16-bit steps
            assert e.charge_c == pytest.approx(tr.charge_c, rel=0.1)
    assert len(with_charge) >= len(events) // 2
    assert t_truth.size
