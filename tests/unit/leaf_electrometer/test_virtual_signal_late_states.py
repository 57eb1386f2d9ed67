"""The virtual 6517B driven by a live world whose states arrive late and in bursts (a starved
process on a loaded machine), read like the driver reads it (continuous timer ring).

The world's gap is a function of its stamps; the instrument must put each contact at the stamp
of the state that carried it, with the charge it has when nothing is late, however late the
states reach it. On the loaded rig they did not: contacts moved by up to 2 s and the charge per
contact ranged 0.07-0.9 nC (virtual_electrometer took arrival times and computed past the
newest state with the last gap held)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from leaf_common.teng import contact_crossings
from leaf_electrometer.gap_sources import LiveGap, flapping_gap
from leaf_electrometer.virtual_6517b import Virtual6517B
from leaf_electrometer.virtual_signal import StampBase, VirtualSignal

WORLD = flapping_gap(freq_hz=2.0, amp_m=3e-3, cut=0.3)  # a contact every 0.5 s
STATE_DT = 2e-3  # the world's 500 Hz states
T_END = 6.0


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _run(delay_of, settle_s: float = 1.0):
    """(truth events, ring readings {t: V}, signal, {t: when first visible}) of an instrument
    whose world state stamped t arrives at delay_of(t) after t."""
    clock = FakeClock()
    truth = []
    live = LiveGap()
    sig = VirtualSignal(live, on_truth=truth.append, clock=clock, settle_s=settle_s)
    inst = Virtual6517B(sig, noise={"VOLT": 0.0})
    for cmd in (
        ":SYST:ZCH OFF",
        ":SENS:FUNC 'VOLT'",
        ":SENS:VOLT:NPLC 0.01",
        ":FORM:ELEM READ,TST",
        ":TRAC:CLE",
        ":TRAC:POIN 5000",
        ":TRAC:FEED SENS",
        ":TRAC:FEED:CONT ALW",
        ":TRIG:SOUR TIM",
        ":TRIG:TIM 0.002",
        ":TRIG:COUN INF",
    ):
        inst.handle(cmd)
    clock.t = 0.5
    inst.handle(":INIT")
    stamps = np.arange(STATE_DT, T_END, STATE_DT)
    arrive = stamps + np.array([delay_of(t) for t in stamps])
    base = StampBase(wall0=0.0)
    readings: dict[float, float] = {}
    seen: dict[float, float] = {}
    k = 0
    for now in np.arange(0.5, T_END + 2.0, 0.01):  # the node's 10 ms signal thread
        clock.t = float(now)
        while k < len(stamps) and arrive[k] <= now:
            t = base(float(stamps[k]), float(now))
            sig.feed(t, float(WORLD(np.array([stamps[k]]))[0]))
            k += 1
        sig.advance()
        if round(now / 0.01) % 25 == 0:  # the driver reads the ring every 0.25 s
            reply = inst.handle(":TRAC:DATA?") or ""
            items = [i for i in reply.split(",") if i]
            for value, tst in zip(items[::2], items[1::2]):  # READ,TST
                readings[float(tst.removesuffix("secs"))] = float(value)
                seen.setdefault(float(tst.removesuffix("secs")), float(now))
    return truth, readings, sig, seen


def _starved(t: float, stall_s: float = 0.2) -> float:
    # the states of each 0.4 s arrive together, 0.3-0.7 s late; a longer stall at 3 s
    d = 0.3 + (0.4 - t % 0.4)
    return d + (stall_s if 3.0 <= t < 3.3 else 0.0)


def test_late_states_keep_every_contact_at_its_stamp_with_its_charge():
    on_time, ring_on_time, sig_on_time, seen_on_time = _run(lambda t: 0.0)
    late, ring_late, sig, seen_late = _run(_starved)  # up to 0.9 s late, settle 1 s
    t = np.arange(0.0, T_END, STATE_DT)
    world = [tc for tc, _ in contact_crossings(t, WORLD(t)) if 1.5 < tc < T_END - 0.5]
    for events in (on_time, late):
        times = [e.time_s for e in events if 1.5 < e.time_s < T_END - 0.5]
        assert len(times) == len(world), (times, world)
        # at the world's own crossings (to the interpolation of its 2 ms states)
        assert np.max(np.abs(np.array(times) - world)) < STATE_DT
    q_on = [e.charge_c for e in on_time if 1.5 < e.time_s < T_END - 0.5]
    q_late = [e.charge_c for e in late if 1.5 < e.time_s < T_END - 0.5]
    assert np.allclose(q_late, q_on, rtol=1e-6, atol=1e-15), (q_on, q_late)
    assert min(abs(q) for q in q_on) > 0.1e-9
    # the readings the driver gets are the same readings, only later
    common = sorted(c for c in set(ring_on_time) & set(ring_late) if c >= 1.5)
    assert len(common) > 0.9 * ((T_END - 1.5) / 0.002)
    a = np.array([ring_on_time[c] for c in common])
    b = np.array([ring_late[c] for c in common])
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12)
    assert sig.late_samples == 0
    # ... and become visible a constant delay after they are taken (the driver's clock map
    # takes the newest visible reading as just taken, up to a constant): within the 0.25 s
    # between two ring reads, however late the states
    for seen in (seen_on_time, seen_late):
        lag = np.array([seen[c] - c for c in common])
        assert np.ptp(lag) <= 0.25 + 0.011, (lag.min(), lag.max())
        assert 1.0 <= lag.min() < 1.02
    # later than topic_latency_s: said (held signal, states lost), not hidden
    _, _, sig, _ = _run(lambda t: _starved(t, stall_s=0.8))
    assert sig.held_s > sig_on_time.held_s + 0.1 and sig.late_samples > 0


def test_a_stopped_world_does_not_stop_the_instrument():
    """After the world's last state the readings go on (the last gap held) topic_latency_s
    behind now: the driver would take a silent ring for a lost link."""
    clock = FakeClock()
    live = LiveGap()
    sig = VirtualSignal(live, clock=clock, settle_s=0.5)
    for t in np.arange(0.0, 1.0, STATE_DT):
        live.push(float(t), 1e-3)
    clock.t = 3.0
    assert sig.final_until() == pytest.approx(2.5)
    sig.advance(sig.final_until())
    assert sig.held_s == pytest.approx(1.5, abs=0.01)


def test_stamp_base_keeps_a_foreign_clocks_spacing():
    """A world on another clock (a replayed bag's stamps) is moved by one constant, kept for
    every later state however late it arrives; wall-clock stamps are used as they are."""
    wall = StampBase(wall0=1000.0)
    assert wall(1001.5, 0.2) == pytest.approx(1.5)
    assert wall(1002.0, 3.9) == pytest.approx(2.0)  # 1.9 s late: still its stamp
    foreign = StampBase(wall0=1.8e9)
    assert foreign(500.0, 2.0) == pytest.approx(2.0)
    assert foreign(500.5, 4.0) == pytest.approx(2.5)  # arrival ignored after the first
    assert foreign(10.0, 6.0) == pytest.approx(6.0)  # the bag looped: anchored again
    assert math.isfinite(foreign.shift)
