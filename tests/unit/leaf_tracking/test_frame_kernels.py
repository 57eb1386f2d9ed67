"""The tracker's per-frame bookkeeping kernels (frame_kernels.py): the lamina distance gates
against hand-made configurations, and warm_up covering every signature a tracker run uses (a
missed one is a compilation of seconds on a node's first camera frames)."""

import numpy as np
import pytest

from leaf_tracking import frame_kernels as fk
from leaf_tracking import refine as rf
from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.identity import lamina_bounds
from leaf_tracking.synthetic import render_markers
from leaf_tracking.tracker import MarkerTracker, warm_up

# one lamina along x: base (0, 0), centre (40, 0), tip (80, 0); the gates of bc, ct, bt as
# identity.lamina_bounds makes them for a straight lamina: chords in [0.3 arc - 3, 1.08 arc + 3]
MEMBERS = np.array([[0, 1, 2]], np.int64)
_ARCS, _LO, _HI = lamina_bounds((40.0, 40.0, 80.0), 0.0)
D_LO, D_HI = np.array([_LO]), np.array([_HI])


def _breaks(x, y, valid, new):
    bad = np.zeros(3, bool)
    fk.lamina_breaks(
        MEMBERS,
        D_LO,
        D_HI,
        np.array(x, float),
        np.array(y, float),
        np.array(valid),
        np.array(new),
        bad,
    )
    return list(np.flatnonzero(bad))


def test_lamina_bounds_follow_the_arc():
    assert _ARCS == pytest.approx((40.0, 40.0))
    assert _HI == pytest.approx((46.2, 46.2, 89.4))
    assert _LO[:2] == pytest.approx((9.0, 9.0))
    # a lamina already bent in its reference frame: the arcs are longer than the chords
    arcs, _lo, _hi = lamina_bounds((40.0, 40.0, 75.0), 0.8)
    assert arcs[0] == pytest.approx(40.0 * 0.4 / np.sin(0.4))


def test_lamina_gates():
    ok = [0.0, 40.0, 80.0]
    assert _breaks(ok, [0, 0, 0], [1, 1, 1], [0, 0, 0]) == []
    # within the gate (8 % + 3 px over the arc of 40): kept
    assert _breaks([0.0, 45.0, 80.0], [0, 0, 0], [1, 1, 1], [0, 0, 0]) == []
    # bent (centre off the chord, base->tip 40 % shorter): kept
    assert _breaks([0.0, 30.0, 48.0], [0, 26.0, 0], [1, 1, 1], [0, 0, 0]) == []
    # stretched beyond the arc: the centre, whose two pairs fail
    assert _breaks([0.0, 60.0, 80.0], [0, 30.0, 0], [1, 1, 1], [0, 1, 0]) == [1]
    # the centre on another marker's blob: both its pairs fail -> the centre only
    assert _breaks([0.0, 40.0, 80.0], [0, 60, 0], [1, 1, 1], [0, 0, 0]) == [1]
    # two present (base, tip), their one pair fails (longer than the arc): the newly found
    # one, else both
    assert _breaks([0.0, 0.0, 100.0], [0, 0, 0], [1, 0, 1], [0, 0, 1]) == [2]
    assert _breaks([0.0, 0.0, 100.0], [0, 0, 0], [1, 0, 1], [0, 0, 0]) == [0, 2]
    # folded beyond BEND_MAX (base->tip 8 px): both
    assert _breaks([0.0, 0.0, 8.0], [0, 0, 0], [1, 0, 1], [0, 0, 0]) == [0, 2]
    # every pair fails (all three moved apart): the new ones, else all three
    far = [0.0, 100.0, 300.0]
    assert _breaks(far, [0, 0, 0], [1, 1, 1], [0, 1, 0]) == [1]
    assert _breaks(far, [0, 0, 0], [1, 1, 1], [0, 0, 0]) == [0, 1, 2]
    # fewer than two valid: nothing to test
    assert _breaks(far, [0, 0, 0], [1, 0, 0], [1, 0, 0]) == []


def test_warm_up_covers_every_kernel_signature():
    kernels = (rf.refine_markers, fk.begin_frame, fk.accept_tracked, fk.finish_frame)
    warm_up(TrackerConfig((MarkerSpec("natural_tip", 20.0, 20.0),)))
    before = [len(f.signatures) for f in kernels]
    rng = np.random.default_rng(0)
    pts = {"natural_base": (20.0, 40.0), "natural_center": (40.0, 40.0), "natural_tip": (60.0, 40)}
    cfg = TrackerConfig(tuple(MarkerSpec(n, *p) for n, p in pts.items()))
    for dtype in (np.uint8, np.uint16):
        frame = render_markers((80, 80), pts, 4.0, "dark", 2.0, 1.0, 1.0, rng, dtype=dtype)
        tr = MarkerTracker(cfg)
        for gap in (1, 1, 30, 1):  # 30 > reacquire_gap: the joint re-acquisition too
            r = tr.step(frame, gap=gap)
        assert r.valid.all()
    assert [len(f.signatures) for f in kernels] == before
