"""leaf_common.contacts: one episode rule for the model's events, a gap and electrical events."""

import math

import numpy as np
import pytest

from leaf_common.contacts import (
    IMPACT,
    SEPARATION,
    Episode,
    episodes,
    gap_transitions,
    match_episodes,
    match_times,
)
from leaf_common.errors import CommonError
from leaf_common.teng import TengCircuit, TengParams


def test_a_bounce_is_one_episode():
    """The model's rebound as seen in the virtual rig: impact, separation 2.6 ms later, a
    re-contact 13 ms after the impact, release 0.5 s later -> one episode with one bounce."""
    trans = [
        (1.2732, IMPACT),
        (1.2758, SEPARATION),
        (1.2864, IMPACT),
        (1.7901, SEPARATION),
        (3.2732, IMPACT),
        (3.7901, SEPARATION),
    ]
    eps = episodes(trans, 0.03)
    assert [(e.onset_s, e.release_s, e.bounces) for e in eps] == [
        (1.2732, 1.7901, 1),
        (3.2732, 3.7901, 0),
    ]
    assert eps[0].dwell_s == pytest.approx(0.5169)
    # without merging, the bounce is a contact of its own
    assert len(episodes(trans, 0.0)) == 3


def test_missing_transitions_are_handled_the_same_way():
    # starts in contact (release first): onset unknown; ends in contact: release unknown
    eps = episodes([(0.05, SEPARATION), (1.0, IMPACT)], 0.03)
    assert math.isnan(eps[0].onset_s) and eps[0].release_s == 0.05
    assert eps[1].onset_s == 1.0 and math.isnan(eps[1].release_s)
    # a re-contact not seen (impact, separation, separation 20 ms later): the contact went on
    eps = episodes([(1.0, IMPACT), (1.01, SEPARATION), (1.03, SEPARATION)], 0.03)
    assert [(e.onset_s, e.release_s, e.bounces) for e in eps] == [(1.0, 1.03, 1)]
    # an impact while in contact, long after the onset (the release was missed)
    eps = episodes([(1.0, IMPACT), (2.0, IMPACT), (2.5, SEPARATION)], 0.03)
    assert math.isnan(eps[0].release_s) and (eps[1].onset_s, eps[1].release_s) == (2.0, 2.5)
    with pytest.raises(CommonError):
        episodes([(1.0, "touch")])


def test_gap_transitions_use_the_hysteresis_but_date_the_crossing():
    """A gap closing and opening at 10 mm/s, sampled at 1 kHz, with 50 um of noise: one onset
    at the 0.2 mm crossing (not at each noise flicker), one release dated where the gap passes
    0.2 mm again (0.62 s), not where it has opened by the hysteresis (0.7 mm, 0.67 s)."""
    t = np.arange(0.0, 1.0, 1e-3)
    gap = np.abs(t - 0.5) * 0.01 - 0.001  # 0 at 0.4 and 0.6 s; in contact in between
    gap = np.maximum(gap, -1e-5) + np.random.default_rng(0).normal(0, 50e-6, len(t))
    tr = gap_transitions(t, gap, 0.2e-3, 0.5e-3)
    assert [k for _, k in tr] == [IMPACT, SEPARATION]
    assert tr[0][0] == pytest.approx(0.38, abs=0.01)
    assert tr[1][0] == pytest.approx(0.62, abs=0.01)
    # no hysteresis: the noise around the level makes extra transitions
    assert len(gap_transitions(t, gap, 0.2e-3, 0.0)) > 2
    # invalid frames are skipped, a series in contact throughout has no transitions
    assert gap_transitions(t, np.full(len(t), np.nan), 0.2e-3, 0.5e-3) == []
    assert gap_transitions(t, np.zeros(len(t)), 0.2e-3, 0.5e-3) == []


def test_the_tengs_spikes_and_the_gap_give_the_same_episodes():
    """The electrical view: a TENG driven by a flapping gap gives a current spike of one sign
    at each contact and of the other at each release; taken as transitions by polarity, they
    give the gap's episodes (onsets within 2 ms, releases within the rise of the charge)."""
    dt = 1e-4
    t = np.arange(0, 2.0, dt)
    gap = np.maximum(0.0, 4e-3 * np.sin(2 * np.pi * 2.0 * t + 0.3))  # 2 Hz, contact half the time
    _, i, _ = TengCircuit(TengParams(), dt).step(gap)
    thr = 0.2 * np.max(np.abs(i))
    trans = []
    k = 1
    while k < len(i):
        if abs(i[k]) > thr:
            j = k + np.argmax(np.abs(i[k : k + 200]))
            trans.append((t[j], IMPACT if i[j] < 0 else SEPARATION))
            k = j + 200
        k += 1
    elec = episodes(trans)
    geo = episodes(gap_transitions(t, gap, 0.0, 1e-5))
    m = match_episodes(geo, elec, 0.02, 0.06)
    assert len(elec) == len(geo) >= 3
    assert len(m.onset_pairs) == len([e for e in geo if math.isfinite(e.onset_s)])
    assert len(m.release_pairs) == len([e for e in geo if math.isfinite(e.release_s)])
    assert abs(m.onset_offset_s) < 2e-3


def test_match_times_one_to_one_and_offsets():
    model = np.array([0.10, 0.20, 0.30, 0.40])
    measured = np.array([0.105, 0.19, 0.36, 0.50, 0.51])
    assert match_times(model, measured, 0.02) == [(0, 0), (1, 1)]
    assert len(match_times(model, measured, 0.1)) == 4  # 0.30-0.36 and 0.40-0.50 now match
    # one measured event cannot match two model events
    assert len(match_times([0.1, 0.11], [0.105], 0.02)) == 1
    assert match_times([1.0, np.nan], [np.nan, 1.01], 0.02) == [(0, 1)]
    with pytest.raises(CommonError):
        match_times([1.0], [1.0], 0.0)
    model = [Episode(1.0, 1.5), Episode(3.0, 3.5), Episode(5.0, 5.5)]
    # a source 15 ms late at onsets and 45 ms late at releases: with the 60 ms delay search
    # everything matches within 10 ms; without it the releases are missed
    meas = [Episode(e.onset_s + 0.015, e.release_s + 0.045) for e in model]
    m = match_episodes(model, meas, 0.01, 0.06)
    assert len(m.onset_pairs) == len(m.release_pairs) == 3
    assert m.onset_offset_s == pytest.approx(0.015) and m.release_offset_s == pytest.approx(0.045)
    m0 = match_episodes(model, meas, 0.01, 0.0)
    assert m0.onset_pairs == [] and m0.release_pairs == []


def _match_times_every_cluster_solved(a, b, tol):
    """match_times as first written: the assignment solved for every cluster, pairs too."""
    from scipy.optimize import linear_sum_assignment

    ia_all, ib_all = np.flatnonzero(np.isfinite(a)), np.flatnonzero(np.isfinite(b))
    if not len(ia_all) or not len(ib_all):
        return []
    times = np.concatenate([a[ia_all], b[ib_all]])
    side = np.concatenate([np.zeros(len(ia_all), int), np.ones(len(ib_all), int)])
    index = np.concatenate([ia_all, ib_all])
    order = np.argsort(times, kind="stable")
    pairs = []
    for cl in np.split(order, np.flatnonzero(np.diff(times[order]) > tol) + 1):
        ia, ib = index[cl][side[cl] == 0], index[cl][side[cl] == 1]
        if not len(ia) or not len(ib):
            continue
        dist = np.abs(a[ia][:, None] - b[ib][None, :])
        rows, cols = linear_sum_assignment(np.where(dist <= tol, dist, 1.0 + tol * len(cl)))
        pairs += [(int(ia[r]), int(ib[c])) for r, c in zip(rows, cols) if dist[r, c] <= tol]
    return sorted(pairs)


def test_match_times_equals_the_assignment_of_every_cluster():
    """The shortcut for clusters of one time per side gives the pairs the solver gives: dense
    and sparse events, duplicates, NaN, clusters of several."""
    rng = np.random.default_rng(11)
    for k in range(200):
        a = np.sort(rng.uniform(0, 2, int(rng.integers(0, 15))))
        b = np.concatenate(
            [a[rng.random(len(a)) < 0.8], rng.uniform(0, 2, int(rng.integers(0, 4)))]
        )
        b = b + rng.normal(0, 0.01, len(b))
        if len(b) and k % 4 == 0:
            b[0] = np.nan
        if k % 5 == 0:  # exact ties: the same times on both sides, and repeated
            b = np.concatenate([a, a[:2]])
        tol = (0.005, 0.02, 0.2)[k % 3]
        assert match_times(a, b, tol) == _match_times_every_cluster_solved(a, b, tol), k
