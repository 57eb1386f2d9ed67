"""A reset of the world sim is a new run, not a contact (issue 14, the equal world's 7th episode).

On the virtual rig the world sim runs before the wind test starts and is then reset: its leaves
jump back to their start state, which is in contact. When the reset found the laminae apart, the
virtual 6517B's TENG went from apart to contact in one step: a full impact spike at the reset,
an electrical contact episode that the model (which starts in contact, its first event a
release) does not have. Whether it counted depended on whether its stamp fell a millisecond
before or after the model's first sample: 7 electrical episodes against 6 in one rig run.

Here the world's gap comes as the sim publishes it (blocks of 10 samples, ``first_index``
counting from each reset, nothing between the reset and its grid time), late and in bursts, read
through the continuous ring at 2 ms with the rig's aperture and detected as on the rig."""

from __future__ import annotations

import math

import numpy as np

from leaf_common.contacts import episodes, gap_transitions
from leaf_electrometer.detection import EventDetector
from leaf_electrometer.gap_sources import LiveGap, flapping_gap
from leaf_electrometer.virtual_6517b import Virtual6517B
from leaf_electrometer.virtual_signal import RunWatch, VirtualSignal

WORLD = flapping_gap(
    freq_hz=2.0, amp_m=3e-3, cut=0.3
)  # in contact at t = 0, apart 24-226 ms of 500
DT = 2e-3  # the world's 500 Hz samples
RESET_ASKED = 1.62  # the laminae wide apart
T0 = 2.0  # the reset's grid time: the new run starts here, in contact
T_END = 5.0


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _world_blocks():
    """(stamp, first_index, gap values) as sim_node publishes them: one block per 20 ms tick."""
    out = []
    pre = np.arange(DT, RESET_ASKED, DT)
    post = np.arange(T0, T_END, DT)
    for times, origin in ((pre, 0.0), (post, T0)):
        for k in range(0, len(times), 10):
            out.append((float(times[k]), k, WORLD(times[k : k + 10] - origin)))
    return out


def _delay(t: float) -> float:
    # the blocks of each 0.3 s arrive together, 0.3-0.6 s late (below topic_latency_s)
    return 0.3 + (0.3 - t % 0.3)


def _run():
    clock = FakeClock()
    truth = []
    sig = VirtualSignal(LiveGap(), on_truth=truth.append, clock=clock, settle_s=1.0)
    inst = Virtual6517B(sig, seed=3)
    for cmd in (
        ":SYST:ZCH OFF",
        ":SENS:FUNC 'VOLT'",
        ":SENS:VOLT:NPLC 0.12",  # the rig's whole-period aperture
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
    clock.t = 0.2
    inst.handle(":INIT")
    blocks = _world_blocks()
    arrive = [stamp + 0.02 + _delay(stamp) for stamp, _, _ in blocks]
    runs = RunWatch()
    readings: dict[float, float] = {}
    k = 0
    for now in np.arange(0.2, T_END + 1.5, 0.01):  # the node's 10 ms signal thread
        clock.t = float(now)
        while k < len(blocks) and arrive[k] <= now:
            stamp, first_index, values = blocks[k]
            if runs.block(first_index):
                sig.restart(stamp)
            for j, gap in enumerate(values):
                sig.feed(stamp + j * DT, float(gap))
            k += 1
        sig.advance()
        if round(now / 0.01) % 25 == 0:  # the driver reads the ring every 0.25 s
            items = [i for i in (inst.handle(":TRAC:DATA?") or "").split(",") if i]
            for value, tst in zip(items[::2], items[1::2]):
                readings[float(tst.removesuffix("secs"))] = float(value)
    t = np.array(sorted(readings))
    v = np.array([readings[x] for x in t])
    assert np.all(np.diff(t) < 1.5 * DT)  # a continuous ring: every reading there
    det = EventDetector("voltage", DT, load_ohm=10e6)
    events = []
    for j in range(0, len(v), 250):
        events += det.process(v[j : j + 250], float(t[j]))
    return events, truth, sig


def test_a_world_reset_makes_no_contact_episode():
    events, truth, sig = _run()
    # nothing electrical at the reset: before, an impact spike at T0 (-0.8 nC in the rig's truth)
    near = [(e.time_s - T0, e.kind) for e in events if abs(e.time_s - T0) < 0.015]
    assert near == [], near
    assert [tr for tr in truth if abs(tr.time_s - T0) < 0.015] == []
    assert sig.restarts == 1 and sig.late_samples == 0
    # the new run's episodes, electrical and the world's own (leaf_common.contacts), are the
    # same: the first one began in contact (no onset), then one per 0.5 s flap
    tw = np.arange(T0, T_END, DT)
    world = episodes(gap_transitions(tw, WORLD(tw - T0), 0.0, 1e-5))
    lo, hi = T0 - 0.1, T_END - 0.2
    elec = episodes([(e.time_s, e.kind) for e in events if lo <= e.time_s <= hi])
    world = [w for w in world if not w.release_s > hi]
    assert len(elec) == len(world) == 7, (elec, world)
    assert math.isnan(elec[0].onset_s) and math.isnan(world[0].onset_s)
    onsets_e = np.array([e.onset_s for e in elec[1:]])
    onsets_w = np.array([w.onset_s for w in world[1:]])
    assert np.max(np.abs(onsets_e - onsets_w)) < 2 * DT
    # the run before the reset was measured as usual (its contacts at 0.5 s spacing)
    assert len([e for e in events if 0.3 < e.time_s < RESET_ASKED and e.kind == "impact"]) == 2


def test_run_watch_tells_a_reset_from_a_lost_block():
    runs = RunWatch()
    assert [runs.block(i) for i in (0, 10, 20, 40, 50, 0, 10)] == [False] * 5 + [True, False]
    runs = RunWatch()
    assert [runs.state(t) for t in (0.0, 0.002, 1.5, 0.0, 0.002)] == [False] * 3 + [True, False]
