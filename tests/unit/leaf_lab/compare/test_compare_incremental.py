"""The live tick's incremental pieces give exactly what one pass over the whole run gives:
contact transitions extended by the new rows (compare/incremental.py) and the Series buffer
(compare/series.py), on a noisy gap with invalid samples, cut into chunks anywhere."""

import numpy as np
import pytest

from leaf_common.contacts import gap_transitions
from leaf_lab.compare import incremental
from leaf_lab.compare.series import Series

C, H = 0.2e-3, 0.3e-3


def noisy_gap(n=6000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0
    gap = np.maximum(0.0, 3e-3 * np.sin(2 * np.pi * 1.3 * t)) + rng.normal(0, 2e-4, n)
    gap[rng.random(n) < 0.05] = np.nan  # invalid frames
    gap[2000:2003] = np.nan
    return t, gap


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_transitions_in_chunks_equal_one_pass(seed):
    t, gap = noisy_gap(seed=seed)
    ref = gap_transitions(t, gap, C, H)
    assert len(ref) > 20
    cuts = np.sort(np.random.default_rng(seed).choice(np.arange(1, len(t)), 60, replace=False))
    cache: dict = {}
    for n in [*cuts, len(t)]:
        got = incremental.transitions(cache, t[:n], gap[:n], C, H)
        assert got == gap_transitions(t[:n], gap[:n], C, H)  # bit-identical, every cut
    assert got == ref


def test_changed_rows_start_again():
    t, gap = noisy_gap()
    cache: dict = {}
    incremental.transitions(cache, t[:3000], gap[:3000], C, H)
    # the run restarted (earlier rows dropped): the cache no longer fits and is rebuilt
    assert incremental.transitions(cache, t[1000:], gap[1000:], C, H) == gap_transitions(
        t[1000:], gap[1000:], C, H
    )
    # other thresholds
    assert incremental.transitions(cache, t, gap, C, 2 * H) == gap_transitions(t, gap, C, 2 * H)


def test_series_in_place_growth_equals_the_rows_and_keeps_old_views():
    s = Series(("a",))
    rows = np.random.default_rng(0).normal(size=5000)
    views = []
    for i, v in enumerate(rows):
        s.append(i * 0.01, v)
        if i % 97 == 0:
            views.append((i, s.all()["a"]))
    assert np.array_equal(s.all()["a"], rows) and len(s) == 5000
    for i, v in views:  # handed-out views never change under later appends
        assert np.array_equal(v, rows[: i + 1])
    s.extend(np.array([10.0, 60.0]), np.array([1.0, 2.0]))  # 10.0 is out of order: sorted
    t = s.all()["t"]
    assert np.all(np.diff(t) >= 0) and len(t) == 5002
    s.drop_before(30.0)
    assert s.span() == (30.0, 60.0) and len(s) == 5002 - 3000 - 1
    s.append(61.0, 3.0)
    assert s.span() == (30.0, 61.0)


@pytest.mark.parametrize("blocks", [False, True])
def test_kept_charges_per_contact_equal_one_pass(blocks):
    """The predicted charge per contact, kept once final (compare/episodes.py CHARGE_FINAL_S),
    equals one pass over the whole run at every tick: from the TENG on the model's gap and
    from the model's own charge blocks, with model events."""
    from leaf_lab.compare import episodes as ep
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData

    cfg = CompareConfig()
    t = 100.0 + np.arange(6000) / 500.0
    gap = np.maximum(0.0, 3e-3 * np.sin(2 * np.pi * 0.9 * t))
    onsets = t[1:][(gap[1:] == 0) & (gap[:-1] > 0)]
    q = 1e-9 * np.cos(2 * np.pi * 0.9 * t) ** 3  # any Q(t) with structure at the contacts

    def fill(data, n):
        for i in range(len(data.model), n):
            data.model.append(t[i], 0, 0, 0, 0, gap[i], 0, np.nan if i % 97 == 5 else gap[i])
            if blocks:
                data.model_charge.append(t[i], np.nan if i % 89 == 3 else q[i])
                if i % 53 == 0:  # overlapping blocks repeat a stamp
                    data.model_charge.append(t[i], q[i] + 1e-12)
        for o in onsets[(onsets <= t[n - 1]) & (onsets > data.model_events.span()[1])]:
            data.model_events.append(o, 0, np.nan, np.nan, np.nan)
            data.model_events.append(o + 0.2, 1, np.nan, np.nan, np.nan)
        data.model_event_messages = len(data.model_events)

    live = CompareData()
    for n in range(500, 6001, 250):
        fill(live, n)
        teng_live = ep.teng_prediction(live, cfg)
        got = ep.model_episodes(live, cfg, teng_live).onset_charge_c
        once = CompareData()
        fill(once, n)
        teng_once = ep.teng_prediction(once, cfg)
        ref = ep.model_episodes(once, cfg, teng_once).onset_charge_c
        np.testing.assert_array_equal(got, ref)
        for name in ("t", "q", "p"):  # the TENG extended tick by tick: the one pass's floats
            np.testing.assert_array_equal(getattr(teng_live, name), getattr(teng_once, name))
        lo, hi = t[n // 3], t[n - 1]
        assert ep.energy_model(teng_live, lo, hi) == ep.energy_model(teng_once, lo, hi)
        # independently: the whole-run median step numpy gives, and the blocks' Q(t) and power
        # as the one-pass formulas of before (finite samples, the first of a repeated stamp)
        assert teng_live.dt_median == np.median(np.diff(teng_live.t))
        if blocks:
            mc = live.model_charge.all()
            ok = np.isfinite(mc["q"])
            tt, qq = mc["t"][ok], mc["q"][ok]
            keep = np.concatenate([[True], np.diff(tt) > 0])
            tt, qq = tt[keep], qq[keep]
            cur = np.concatenate([[0.0], np.diff(qq) / np.diff(tt)])
            np.testing.assert_array_equal(teng_live.t, tt)
            np.testing.assert_array_equal(teng_live.p, cur * cur * cfg.load_ohm)
    assert np.isfinite(got).sum() >= 8 and len(live.charge_cache["values"]) >= 7


@pytest.mark.parametrize("seed", range(6))
def test_episodes_in_chunks_equal_one_pass(seed):
    """episodes_of on a growing transition list equals leaf_common's one pass at every length:
    random kinds (missed impacts and separations), steps around the merge gap (bounces)."""
    from leaf_common.contacts import episodes

    rng = np.random.default_rng(seed)
    merge = 0.03
    steps = rng.choice([0.005, 0.02, 0.029, 0.031, 0.05, 0.3], size=400)
    times = 50.0 + np.cumsum(steps)
    kinds = rng.choice(["impact", "separation"], size=400, p=[0.5, 0.5])
    # mostly alternating, as real sources are, with some repeats
    kinds[::2] = np.where(rng.random(200) < 0.85, "impact", kinds[::2])
    kinds[1::2] = np.where(rng.random(200) < 0.85, "separation", kinds[1::2])
    trans = [(float(t), str(k)) for t, k in zip(times, kinds)]
    cache: dict = {}
    cuts = 0
    for n in range(1, len(trans) + 1, int(rng.integers(1, 9))):
        got = incremental.episodes_of(cache, trans[:n], merge, 0)
        assert got == episodes(trans[:n], merge), n
        cuts += cache["k"] > 0
    assert cuts > 10  # the cut was used, not only full passes
    # another generation (the transitions were rebuilt): from the start, still equal
    other = trans[:100] + [(trans[100][0], "impact")] + trans[101:200]
    assert incremental.episodes_of(cache, other, merge, 1) == episodes(other, merge)


def test_event_episodes_follow_late_and_dropped_rows():
    """Episodes from event rows (model / electrical) through the live caches equal one pass,
    also after an event sorted in before the cached end and after a reset's drop."""
    from leaf_lab.compare import episodes as ep
    from leaf_lab.compare.series import Series

    s = Series(("kind", "charge", "energy", "load"))
    rng = np.random.default_rng(8)
    t = 10.0
    for k in range(300):
        t += float(rng.choice([0.01, 0.04, 0.2]))
        s.append(t, k % 2, 1e-9 * k, np.nan, np.nan)
        if k % 7 == 0 or k in (150, 151):
            if k == 150:
                s.append(t - 1.0, 0, 5e-9, np.nan, np.nan)  # late: sorted in before the end
            if k == 200:
                s.drop_before(12.0)
            got = ep._from_events(s.all(), 0.03, s.derived)
            ref = ep._from_events(s.all(), 0.03)
            assert got.episodes == ref.episodes, k
            np.testing.assert_array_equal(got.onset_charge_c, ref.onset_charge_c)


def test_step_median_equals_numpy():
    from leaf_lab.compare.episodes import _StepMedian

    rng = np.random.default_rng(2)
    m = _StepMedian()
    steps = []
    for n in (1, 2, 3, 10, 11, 400):
        chunk = 0.002 + 2.4e-7 * rng.integers(-2, 3, n)  # few distinct values, as real stamps
        m.add(chunk)
        steps.extend(chunk.tolist())
        assert m.median() == np.median(steps), len(steps)


def test_extent_charge_of_a_slice_equals_the_whole_run():
    """The predicted extent charge read from the samples around each contact is the one
    extent_charge gives on the whole run's current (its first form), contacts near the ends
    of the run included."""
    from leaf_electrometer.detection import extent_charge
    from leaf_lab.compare import episodes as ep
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData

    data, cfg = CompareData(), CompareConfig()
    t = 7.0 + np.arange(4000) / 500.0
    gap = np.maximum(0.0, 3e-3 * np.sin(2 * np.pi * 1.1 * t))
    for i in range(len(t)):
        data.model.append(t[i], 0, 0, 0, 0, gap[i], 0, gap[i])
    teng = ep.teng_prediction(data, cfg)
    cur = np.diff(teng.q) / np.maximum(np.diff(teng.t), 1e-12)
    dt = float(np.median(np.diff(teng.t)))
    onsets = t[1:][(gap[1:] == 0) & (gap[:-1] > 0)]
    assert len(onsets) >= 8
    for o in [*onsets, t[3], t[-4]]:
        near = np.flatnonzero(np.abs(teng.t[1:] - o) <= 0.005)
        peak = int(near[np.argmax(np.abs(cur[near]))])
        ref = abs(extent_charge(cur, peak, float(np.sign(cur[peak])), True, 0.0, dt)[0])
        got = ep._extent_prediction(teng, float(o))
        assert got == ref or (np.isnan(got) and np.isnan(ref)), o
