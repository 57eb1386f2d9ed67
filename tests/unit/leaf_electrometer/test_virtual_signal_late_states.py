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
    # ... and a reading is in the buffer once the world's states have passed it (then it is
    # final), not topic_latency_s (1 s) after it as before: the next ring read after the state
    # that covers it arrived (ring reads every 0.25 s, the signal thread every 10 ms)
    during = [c for c in common if c < T_END - 2 * STATE_DT]  # (after: the fallback, below)
    stamps = np.arange(STATE_DT, T_END, STATE_DT)
    for seen, delay_of in ((seen_on_time, lambda t: 0.0), (seen_late, _starved)):
        # states come in order: one is in once it and every one before it arrived
        arrived = np.maximum.accumulate(stamps + np.array([delay_of(t) for t in stamps]))
        taken = np.array(during) + 0.01 / 60  # (printed to 1 ms: the :INIT's phase)
        first_after = np.searchsorted(stamps, taken - 1e-9)  # the first state stamped >= it
        lag = np.array([seen[c] - c for c in during])
        covered = arrived[first_after] - np.array(during)
        assert np.all(lag >= covered - 1e-9)
        assert np.all(lag <= covered + 0.25 + 0.011), (lag - covered).max()
    assert np.median([seen_on_time[c] - c for c in during]) < 0.2  # it was 1.0-1.25 s
    # later than topic_latency_s: said (held signal, states lost), not hidden
    _, _, sig, _ = _run(lambda t: _starved(t, stall_s=0.8))
    assert sig.held_s > sig_on_time.held_s + 0.1 and sig.late_samples > 0


def test_a_stopped_world_does_not_stop_the_instrument():
    """After the world's last state the readings go on (the last gap held) topic_latency_s
    behind now: the driver would take a silent ring for a lost link. While the world's states
    come, a reading is final as far as they have come (never beyond now)."""
    clock = FakeClock()
    live = LiveGap()
    sig = VirtualSignal(live, clock=clock, settle_s=0.5)
    clock.t = 0.3
    assert sig.final_until() == pytest.approx(-0.2)  # no state yet: the fallback
    for t in np.arange(0.0, 1.0, STATE_DT):
        live.push(float(t), 1e-3)
        if t <= 0.5:
            clock.t = t + 0.02
            assert sig.final_until() == pytest.approx(t)  # the stream passed t: final
    clock.t = 0.99  # a world ahead of the instrument's clock: not beyond now
    assert sig.final_until() == pytest.approx(0.99)
    clock.t = 3.0
    assert sig.final_until() == pytest.approx(2.5)
    sig.advance(sig.final_until())
    assert sig.held_s == pytest.approx(1.5, abs=0.01)


def test_fetch_shows_the_newest_reading_taken_while_the_buffer_waits_for_the_world():
    """The driver's clock bounds take :FETC? as the newest reading taken. The buffer shows a
    reading once the world's states have passed it, so its delay follows their lateness; had
    :FETC? followed the buffer, every bound would be off by that varying delay (the drift fit
    tilted by 8 % on the rig with a varying delay)."""
    clock = FakeClock()
    live = LiveGap()
    sig = VirtualSignal(live, clock=clock, settle_s=1.0)
    inst = Virtual6517B(sig, noise={"VOLT": 0.0})
    for cmd in (":SYST:ZCH OFF", ":SENS:FUNC 'VOLT'", ":SENS:VOLT:NPLC 0.01"):
        inst.handle(cmd)
    for cmd in (":FORM:ELEM READ,TST,RNUM", ":TRAC:CLE", ":TRAC:POIN 5000"):
        inst.handle(cmd)
    for cmd in (":TRAC:FEED SENS", ":TRAC:FEED:CONT ALW", ":TRIG:SOUR TIM", ":TRIG:TIM 0.002"):
        inst.handle(cmd)
    inst.handle(":TRIG:COUN INF")
    clock.t = 0.5
    inst.handle(":INIT")  # first reading at 0.5 + 0.01/60 s
    for t in np.arange(0.0, 1.3, STATE_DT):
        live.push(float(t), float(WORLD(np.array([t]))[0]))
    clock.t = 1.6  # states up to 1.3 s: the buffer shows readings up to there
    number = lambda item: int(item.split(",")[2].removesuffix("RDNG#"))  # noqa: E731
    items = (inst.handle(":TRAC:DATA?") or "").split(",")
    newest_final = int(items[-1].removesuffix("RDNG#"))
    t_newest = 0.5 + 0.01 / 60 + newest_final * 0.002  # the newest state: 1.298 s
    assert 1.298 - 0.002 < t_newest <= 1.298
    taken = number(inst.handle(":FETC?"))
    assert taken == int((1.6 - 0.5 - 0.01 / 60) / 0.002)  # 1.6 s: taken, not yet final
    again = (inst.handle(":TRAC:DATA?") or "").split(",")
    assert int(again[-1].removesuffix("RDNG#")) == newest_final  # the buffer still waits
    assert sig.late_samples == 0 and sig.n * sig.dt <= 1.3 + 1e-9  # nothing computed ahead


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


def test_a_block_of_states_is_taken_as_one_by_one():
    """virtual_electrometer takes the world's gap blocks with one array operation (per sample
    it cost ~0.1 ms, copying the held samples each time): the same samples are held, out of
    order and repeated ones dropped alike."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        one, block = LiveGap(), LiveGap()
        for _ in range(int(rng.integers(1, 6))):
            t = np.sort(rng.uniform(0, 10, int(rng.integers(0, 30))))
            if rng.random() < 0.5:
                t = rng.uniform(0, 10, t.size)  # out of order
            g = rng.normal(0, 1e-3, t.size)
            for x, y in zip(t, g):
                one.push(float(x), float(y))
            block.push_many(t, g)
        assert np.array_equal(one._t, block._t) and np.array_equal(one._g, block._g)
        assert (one.received, one.valid_from) == (block.received, block.valid_from)


def test_a_block_for_time_the_states_already_covered_is_not_late():
    """The world's first gap block repeats time its states already gave (virtual_electrometer
    reads the states until the first block): no late samples (on the rig it warned "87 world
    states arrived after their time had been computed" at every start); samples new to the
    source but for time already computed still count."""
    clock = FakeClock()
    live = LiveGap()
    sig = VirtualSignal(live, clock=clock, settle_s=1.0)
    for t in np.arange(0.0, 1.0 + 1e-9, STATE_DT):
        sig.feed(float(t), 1e-3)
    clock.t = 1.01
    sig.advance()
    assert sig.n * sig.dt == pytest.approx(1.0, abs=2 * sig.dt)
    block = np.arange(0.9, 1.05, STATE_DT)
    sig.feed_many(block, np.full(block.size, 1e-3))
    assert sig.late_samples == 0 and live.horizon() == pytest.approx(block[-1])
    clock.t = 3.0
    sig.advance(2.0)  # a reading forced past the source (held gap)
    later = np.arange(1.1, 1.2, STATE_DT)
    sig.feed_many(later, np.full(later.size, 1e-3))
    assert sig.late_samples == later.size
