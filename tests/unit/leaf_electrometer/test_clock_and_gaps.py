"""Stamps under load, sampling without gaps, and faults, against instruments in child processes.

The instrument runs in its own process (as a real one is its own box): a CPU-hogging thread in
this process then delays only the driver -- every reply it reads waits for the GIL -- not the
instrument's clock. Truth = the host monotonic time at which the instrument took each reading,
looked up by the reading's printed value (the acquisition runs on ``time.monotonic`` here).
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from strict_6517b import Emulator
from virtual_child import VirtualChild

from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig
from leaf_electrometer.readings import FLAG_INTERPOLATED
from leaf_electrometer.transport import VisaOptions


class Hog:
    """A thread that never sleeps: holds the GIL, so the driver's thread gets it only at the
    interpreter's switch interval (5 ms) -- the load that made stamps 2-10 ms late."""

    def __enter__(self) -> Hog:
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._burn, daemon=True)
        self._t.start()
        return self

    def _burn(self) -> None:
        while not self._stop.is_set():
            sum(range(3000))

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._t.join(timeout=5.0)


def run(resource, until, timeout=30.0, **cfg):
    acq = Acquisition(AcquisitionConfig(resource=resource, **cfg), clock=time.monotonic).start()
    blocks, events = [], []
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and not until(blocks):
            try:
                b, e = acq.blocks.get(timeout=0.1)
            except Exception:  # noqa: BLE001 - queue.Empty
                continue
            blocks.append(b)
            events += e
    finally:
        acq.stop()
    said = [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]
    return acq, blocks, events, said


def stamp_errors(blocks, truth):
    err = []
    for b in blocks:
        for j, v in enumerate(b.values):
            t = truth.get(float(f"{v:+.6E}")) if np.isfinite(v) else None
            if t is not None:
                err.append(b.t0_s + j * b.period_s - t)
    return np.array(err)


def within_1ms(err: np.ndarray, blocks=None, truth=None) -> None:
    """Every stamp within 1 ms of the truth (issue 12), with the per-block medians on failure.

    The stamps of a ring share one print phase (a 2 ms timer, timestamps printed to 1 ms);
    they are placed by bounds on their own scale (:FETC? probes, the :INIT), floored half a
    digit below the :READ? anchors. Before: the anchors alone set them (a steady offset of up
    to -0.9 ms, p95 1.0-1.3 ms); then the probes' line was held within half a digit of the
    anchors, so a burst of load while the anchors were taken moved every stamp early by
    their slack (1.36 ms in one of 10 loaded runs; 5-6 ms with late sends injected), and the
    drift fitted from 4 s on moved blocks by up to 1.2 ms.
    """
    a = np.abs(err)
    print(f"stamps: largest error {a.max() * 1e3:.2f} ms, median {np.median(err) * 1e3:+.2f} ms")
    per_block = [
        round(float(np.median(stamp_errors([b], truth))) * 1e3, 2)
        for b in blocks or []
        if stamp_errors([b], truth).size
    ]
    assert a.max() < 1e-3, (
        np.min(err),
        np.max(err),
        np.median(err),
        np.percentile(a, 95),
        per_block,
    )


@pytest.fixture
def strict():
    emus = []

    def make(**kwargs):
        emu = Emulator(**kwargs).start()
        emus.append(emu)
        return emu

    yield make
    for emu in emus:
        emu.stop()


# Only the default continuous mode: the runs fallback (one :INIT per run) missed even the
# 2 ms bound in one of three quiet-machine runs, an open point of issue 12 (docs).
@pytest.mark.parametrize("mode", ["continuous"])
def test_stamps_within_1ms_of_the_strict_emulator_while_a_thread_hogs_the_cpu(strict, mode):
    # its clock runs 60 ppm fast and 1234 s ahead: offset and drift must both be measured
    emu = strict(jitter_s=0.002)
    with Hog():
        acq, blocks, _, _ = run(emu.resource, lambda b: len(b) >= 16, points=250, buffer_mode=mode)
    truth = emu.truth()
    err = stamp_errors(blocks, truth)
    assert len(blocks) >= 16 and err.size > 0.8 * 250 * len(blocks)
    within_1ms(err, blocks, truth)


def test_stamps_within_1ms_of_the_virtual_instrument_while_a_thread_hogs_the_cpu():
    virt = VirtualChild().start()
    try:
        with Hog():
            acq, blocks, _, _ = run(virt.resource, lambda b: len(b) >= 14, points=250)
        truth = virt.truth()
    finally:
        virt.stop()
    err = stamp_errors(blocks, truth)
    assert len(blocks) >= 14 and err.size > 0.8 * 250 * len(blocks)
    # it gave a steady -0.9 ms (every block's median) before: its :READ? readings were stamped
    # when its thread woke from the integration sleep, and the anchors alone placed the ring
    within_1ms(err, blocks, truth)


@pytest.mark.parametrize("n", [250, 25])
def test_continuous_sampling_has_no_gaps_between_blocks(strict, n):
    # fill-and-stop runs left the instrument idle between runs (median 28-69 ms per 1 s run);
    # the ring is read while it fills, so consecutive blocks are consecutive readings
    # -- under a thread hogging the GIL; the instrument's own record of every reading it took
    # says how much of the time the published blocks really sampled (not the driver's count).
    # Issue 12: gaps <= 1 % of the time. (With 100-reading blocks in a ring of twice the block,
    # 0.4 s, 2 % of the readings were overwritten in one run at load 15: the driver's thread,
    # behind the hog, missed the ring for > 0.4 s. The ring is no longer the block: 25-reading
    # blocks (50 ms, the node's default) in the default 4 s ring.)
    emu = strict()
    with Hog():
        acq, blocks, _, _ = run(emu.resource, lambda b: len(b) >= max(8, 2000 // n), points=n)
    truth = emu.truth()
    assert len(blocks) >= max(8, 2000 // n) and acq.stats.unmeasured <= 0.01 * n * len(blocks)
    published = {float(f"{v:+.6E}") for b in blocks for v in b.values}
    t_end = blocks[-1].t0_s + n * blocks[-1].period_s
    taken = [v for v, t in truth.items() if blocks[0].t0_s - 1e-3 <= t < t_end - 1e-3]
    assert sum(v in published for v in taken) >= 0.99 * len(taken)
    t0 = np.array([b.t0_s for b in blocks])
    expected = np.array([b.period_s * b.values.size for b in blocks[:-1]])
    assert np.abs(np.diff(t0) - expected).max() < 1e-3  # no time between blocks
    assert acq.stats.sampled_fraction() >= 0.99
    assert [b.first_index for b in blocks] == [n * k for k in range(len(blocks))]


def test_readings_overwritten_during_a_stall_are_flagged_in_place(strict):
    # the host (or the link) stalls longer than the ring holds: the lost readings become NaN
    # slots flagged in their own place, the stream keeps its timeline, nothing shifts
    emu = strict()
    state = {"paused": False}

    def until(blocks):
        if len(blocks) == 3 and not state["paused"]:
            emu.set("pause_s", 1.6)  # ring = 4 blocks of 100 readings x 2 ms = 0.8 s
            state["paused"] = True
        return len(blocks) >= 14

    acq, blocks, events, said = run(
        emu.resource, until, points=100, ring_s=0.4, visa=VisaOptions(timeout_s=3.0)
    )
    truth = emu.truth()
    lost = [b for b in blocks if b.flags is not None]
    assert lost and acq.stats.unmeasured >= 300
    for b in lost:
        assert np.isnan(b.values[b.flags == FLAG_INTERPOLATED]).all()
    # contacts in the lost stretch are unmeasured, not missed and not measured: no event near
    # it is valid (its window, with the side baselines, reaches into the NaN slots)
    t_lost = np.concatenate(
        [b.t0_s + b.period_s * np.flatnonzero(b.flags == FLAG_INTERPOLATED) for b in lost]
    )
    inside = [c for c in emu.contacts() if t_lost.min() <= c[0] <= t_lost.max()]
    assert len(inside) >= 3
    valid = [e.time_s for e in events if e.measured]
    assert valid and not any(t_lost.min() - 0.01 < t < t_lost.max() + 0.01 for t in valid)
    err = stamp_errors(blocks, truth)
    assert np.max(np.abs(err)) < 1e-3  # the readings kept their places
    assert [b.first_index for b in blocks] == [100 * k for k in range(len(blocks))]
    assert any(lv == "warn" and "never arrived" in t for lv, t in said)


def test_short_blocks_survive_a_stall_the_ring_holds(strict):
    # 50 ms blocks (the default) out of the default 4 s ring: a 1 s stall of the link loses
    # nothing. Before issue 15 the ring was twice the block (here 64 readings, 0.13 s): the
    # same stall overwrote ~0.9 s of readings
    emu = strict()
    state = {"paused": False}

    def until(blocks):
        if len(blocks) == 4 and not state["paused"]:
            emu.set("pause_s", 1.0)
            state["paused"] = True
        return len(blocks) >= 70

    acq, blocks, _, _ = run(emu.resource, until, points=25, visa=VisaOptions(timeout_s=3.0))
    assert state["paused"] and len(blocks) >= 70
    assert acq.stats.unmeasured == 0 and all(b.flags is None for b in blocks)
    assert [b.first_index for b in blocks] == [25 * k for k in range(len(blocks))]


def test_link_drop_is_said_on_the_console_and_recovered(strict):
    emu = strict()
    state = {"dropped": False}

    def until(blocks):
        if len(blocks) >= 2 and not state["dropped"]:
            emu.drop()
            state["dropped"] = time.monotonic()
        # blocks held at the drop come out first; wait for two read after the reconnect
        return state["dropped"] and sum(b.t0_s > state["dropped"] for b in blocks) >= 2

    acq, blocks, _, said = run(emu.resource, until, points=100, visa=VisaOptions(timeout_s=0.5))
    assert acq.stats.reconnects >= 1 and acq.stats.connected
    idx = [b.first_index for b in blocks]
    assert idx == sorted(idx) and len(set(idx)) == len(idx)
    levels = {lv for lv, _ in said}
    text = " | ".join(t for _, t in said)
    assert "link lost" in text and "reconnected" in text and "error" in levels, text


def test_a_port_with_nothing_listening_is_said_and_retried():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    acq = Acquisition(AcquisitionConfig(resource=f"TCPIP::127.0.0.1::{port}::SOCKET"))
    acq.start()
    time.sleep(0.8)
    acq.stop()
    said = [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]
    assert not acq.stats.last_error.startswith("fatal:")  # it may be switched on later
    assert any(
        lv == "warn" and "cannot connect" in t and "refused" in t.lower() for lv, t in said
    ), said


@pytest.mark.parametrize(
    "resource",
    ["TCPIP::127.0.0.1::notaport::SOCKET", "GPIB0:27:INSTR", "TCPIP::127.0.0.1::70000::SOCKET"],
)
def test_a_malformed_resource_string_is_fatal_with_one_line(resource):
    acq = Acquisition(AcquisitionConfig(resource=resource)).start()
    acq._thread.join(timeout=10.0)
    assert not acq.running  # not retried forever
    said = [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]
    assert acq.stats.last_error.startswith("fatal:") and resource in acq.stats.last_error
    assert len(said) == 1 and said[0][0] == "error" and "\n" not in said[0][1]


def test_runs_mode_counts_its_re_arm_gaps_as_unsampled_time(strict):
    # the fallback stops between runs (transfer, re-arm): that time is said, not hidden
    emu = strict()
    acq, blocks, _, _ = run(emu.resource, lambda b: len(b) >= 8, points=100, buffer_mode="runs")
    assert len(blocks) >= 8
    t0 = np.array([b.t0_s for b in blocks])
    span = blocks[-1].t0_s + 100 * blocks[-1].period_s - t0[0]
    covered = 100 * sum(b.period_s for b in blocks)
    assert acq.stats.span_s == pytest.approx(span, abs=1e-6)
    assert acq.stats.sampled_fraction() == pytest.approx(covered / span, abs=1e-6)
    assert acq.stats.sampled_fraction() < 0.99  # runs of 0.2 s lose tens of ms each


def test_stamps_proven_early_by_later_bounds_are_said(strict, monkeypatch):
    # a busy host for the first 3.5 s, longer than the 2 s the first blocks wait: every send is
    # late by 3-6 ms, so the first blocks go out early by about that; the tighter bounds taken
    # after the burst prove it, and it is said (console, diagnostics), not passed as accurate
    from leaf_electrometer.keithley6517b import Keithley6517B
    from leaf_electrometer.node_msgs import acquisition_status

    t_first = []
    for name in ("latest", "triggered_reading", "buffer_data", "initiate"):
        method = getattr(Keithley6517B, name)

        def late(self, *a, _m=method, **k):
            t_first.append(t_first[0] if t_first else time.monotonic())
            if time.monotonic() - t_first[0] < 3.5:
                time.sleep(0.003 + 0.003 * np.random.default_rng(len(t_first)).random())
            return _m(self, *a, **k)

        monkeypatch.setattr(Keithley6517B, name, late)
    emu = strict()
    acq, blocks, _, said = run(emu.resource, lambda b: len(b) >= 14, points=250)
    truth = emu.truth()
    first = np.abs(stamp_errors(blocks[:1], truth)).max()
    assert first > 2e-3  # the burst did make the first block early
    assert acq.stats.stamps_early >= 1 and acq.stats.stamp_early_max_s > 1e-3
    assert acq.stats.stamp_early_max_s <= first + 0.2e-3  # a proof: never more than it was
    assert any(lv == "warn" and "ms early" in t and "index 0" in t for lv, t in said), said
    level, _, values = acquisition_status(acq)
    assert level == "warn" and values["stamps_early"] >= 1
    # and the blocks after the burst are within 1 ms again
    assert np.abs(stamp_errors(blocks[-6:], truth)).max() < 1e-3


def test_runs_mode_says_at_start_that_its_stamps_are_not_within_1ms():
    acq = Acquisition(
        AcquisitionConfig(resource="TCPIP::127.0.0.1::1::SOCKET", buffer_mode="runs")
    ).start()
    time.sleep(0.3)
    acq.stop()
    said = [acq.messages.get_nowait() for _ in range(acq.messages.qsize())]
    assert said and said[0][0] == "warn" and "not within 1 ms" in said[0][1], said
