"""FramePacer in simulated time: a tracker slower than its camera, and a stall, behind a
KEEP_LAST queue like the node's (no wall clock, no timing assertions: runs and ages are counted
in the simulation)."""

import math
from collections import deque

import pytest

from leaf_tracking.errors import TrackingError
from leaf_tracking.pacing import FramePacer

PERIOD = 0.010  # 100 fps camera
SKIP_COST = 0.0001  # parsing a frame's header to skip it


def simulate(pacer, cost, n_frames=2000, depth=100, stall_at=None, stall_s=0.3):
    """Frames k * PERIOD into a queue of `depth` (the oldest evicted when full, as DDS
    KEEP_LAST); one consumer takes the oldest, offers it (pacer None: tracks all) and spends
    `cost` on a tracked frame (stall_s once, on the frame stall_at). Returns the indices
    tracked and the age of each when its tracking began."""
    queue, tracked, ages = deque(), [], []
    now, k = 0.0, 0
    while k < n_frames or queue:
        while k < n_frames and k * PERIOD <= now:
            queue.append(k)
            if len(queue) > depth:
                queue.popleft()
            k += 1
        if not queue:
            now = k * PERIOD
            continue
        i = queue.popleft()
        if pacer is not None and not pacer.offer(i * PERIOD):
            now += SKIP_COST
            continue
        tracked.append(i)
        ages.append(now - i * PERIOD)
        spent = stall_s if i == stall_at else cost
        if pacer is not None:
            pacer.tracked(spent)
        now += spent
    return tracked, ages


def longest_run(tracked):
    return max(b - a - 1 for a, b in zip(tracked, tracked[1:]))


def test_a_slower_tracker_skips_evenly_and_stays_current():
    cost = 3.5 * PERIOD  # can track 29 % of the frames
    pacer = FramePacer(headroom=0.8)
    tracked, ages = simulate(pacer, cost)
    steady = tracked[len(tracked) // 4 :]
    # keep ratio 0.8 / 3.5: runs of 3 or 4 skipped frames, never more
    assert longest_run(steady) <= math.ceil(3.5 / 0.8)
    assert pacer.keep == pytest.approx(0.8 / 3.5, rel=0.05)
    # current: a tracked frame waits less than one tracking cost plus a period
    assert max(ages[len(ages) // 4 :]) < cost + PERIOD
    assert pacer.skipped == 2000 - len(tracked)


def test_without_pacing_the_queue_turns_the_shortfall_into_a_second_of_lag():
    # the reference the pacer is measured against: the same consumer tracking every frame
    tracked, ages = simulate(None, 3.5 * PERIOD)
    assert max(ages[len(ages) // 4 :]) > 50 * PERIOD


def test_a_stall_is_caught_up_evenly():
    pacer = FramePacer()
    tracked, ages = simulate(pacer, 0.3 * PERIOD, stall_at=500)
    after = [i for i in tracked if i > 500]
    # the 30 frames queued in the stall are thinned, not tracked one by one nor dropped in a
    # block: short runs only, and the lag is gone 0.1 s after the stall ended (frame 530)
    assert longest_run([500, *after]) <= 5
    late = [a for i, a in zip(tracked, ages) if i >= 540]
    assert max(late) < 2 * PERIOD
    assert pacer.keep == 1.0  # fast again: every frame tracked
    # and the stall's backlog without pacing: tracked one by one, 0.3 s late at first
    _, ages_ref = simulate(None, 0.3 * PERIOD, stall_at=500)
    assert max(ages_ref) > 0.25


def test_a_fast_tracker_keeps_every_frame():
    pacer = FramePacer()
    tracked, _ = simulate(pacer, 0.3 * PERIOD)
    assert len(tracked) == 2000 and pacer.skipped == 0 and pacer.longest_run == 0


@pytest.mark.parametrize("kw", [{"headroom": 0.0}, {"headroom": 1.5}, {"smoothing": 0.0}])
def test_bad_settings_are_refused(kw):
    with pytest.raises(TrackingError, match="must be in"):
        FramePacer(**kw)


def test_one_slow_first_frame_does_not_stop_the_frames_after_it():
    """A first call (kernels loading) or a re-acquisition can cost 50x a normal frame; with the
    cost taken as the median of the last frames, the frames after it are all tracked again
    within a few frames instead of being skipped in long runs while an average decays."""
    pacer = FramePacer(headroom=0.8)
    period, normal, first = 0.01, 0.002, 0.5
    kept = []
    for i in range(200):
        k = pacer.offer(i * period)
        kept.append(k)
        if k:
            pacer.tracked(first if i == 0 else normal)
    assert all(kept[5:]), [i for i, k in enumerate(kept) if not k]
    assert pacer.longest_run <= 1
