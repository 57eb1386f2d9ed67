"""leaf_tracking.synthetic's FrameRenderer, the project's one marker renderer (issue 13): disk
coverage, painting over strokes, frame edges, noise bank vs fresh noise."""

import math

import numpy as np
import pytest

from leaf_tracking.errors import TrackingError
from leaf_tracking.synthetic import FrameRenderer, Stroke, disk_coverage


@pytest.mark.parametrize("r, tol_px", [(2.5, 0.012), (4.0, 0.008), (7.3, 0.005)])
def test_disk_coverage_is_the_disk_area_centred_on_the_centre(r, tol_px):
    """Area within 0.5 %, centroid within tol_px of the centre at 100 random sub-pixel centres.
    Tolerances: even exact pixel areas leave a centroid off by a few 1/1000 px (the pixel grid;
    measured 0.006 / 0.003 / 0.002 px in x, where the chords are exact)."""
    xy = np.random.default_rng(1).uniform(10.0, 30.0, (100, 2))
    i0, j0, cov = disk_coverage(xy, r)
    n = cov.shape[1]
    yy, xx = np.mgrid[:n, :n]
    for k, (x, y) in enumerate(xy):
        c = cov[k].astype(float)
        assert c.sum() == pytest.approx(math.pi * r * r, rel=5e-3)
        assert (c * (xx + j0[k])).sum() / c.sum() == pytest.approx(x, abs=tol_px)
        assert (c * (yy + i0[k])).sum() / c.sum() == pytest.approx(y, abs=tol_px)
        assert c.max() <= 1.0 + 1e-6 and c.min() >= 0.0


def test_markers_paint_over_strokes_and_clip_at_the_frame_edge():
    r = FrameRenderer((60, 80), background=50.0, marker_level=230.0, radius_px=4.0)
    leaf = Stroke(((0.0, 30.0), (79.0, 30.0)), 3, 80.0)
    img = r.render({"on_leaf": (40.0, 30.0), "corner": (-2.0, 1.0), "gone": (-30, 5)}, [leaf])
    assert img[30, 40] == 230  # paint, not paint + leaf
    assert img[30, 20] == 80 and img[10, 40] == 50
    assert img[1, 0] == 230 and img[1, 2] < 230  # the visible part of a disk cut by the edge


def test_noise_bank_is_reproducible_and_has_its_std():
    def frames(seed, bank):
        rng = np.random.default_rng(seed)
        r = FrameRenderer((120, 160), 100.0, 20.0, noise_std=3.0, noise_bank=bank, rng=rng)
        return [r.render({}).astype(float) for _ in range(4)]

    for bank in (0, 4):
        a, b = frames(1, bank), frames(1, bank)
        assert all(np.array_equal(x, y) for x, y in zip(a, b))
        assert np.std(a[0]) == pytest.approx(3.0, rel=0.05)  # rounding adds 1/12 grey^2
        assert not all(np.array_equal(a[0], x) for x in a[1:])


def test_brightness_blur_and_uint16():
    r = FrameRenderer((40, 40), 100.0, 200.0, blur=1.0, dtype=np.uint16)
    img = r.render({"m": (20.0, 20.0)}, brightness=0.5)
    assert img.dtype == np.uint16 and img[0, 0] == 50 * 256
    assert 50 * 256 < img[20, 20] < 100 * 256  # blurred: the centre below the full level


def test_bad_arguments_name_the_value():
    with pytest.raises(TrackingError, match="noise_std > 0 needs rng"):
        FrameRenderer((10, 10), 0.0, 1.0, noise_std=1.0)
    with pytest.raises(TrackingError, match="marker 'm'"):
        FrameRenderer((10, 10), 0.0, 1.0).render({"m": (float("nan"), 1.0)})
    with pytest.raises(TrackingError, match="shape="):
        FrameRenderer((0, 10), 0.0, 1.0)


@pytest.mark.parametrize("polarity_levels", [(50.0, 230.0), (205.0, 25.0)])
def test_reuse_clears_the_last_frame_and_gives_the_same_frames(polarity_levels):
    """reuse (the live camera's): the last frame's strokes and marker patches cleared instead of
    the scene repainted, one output buffer; frames equal to fresh renders, pixel for pixel, over
    markers jumping anywhere (in, across and out of the frame), hidden ones, crossing strokes."""
    bg, level = polarity_levels

    def renderer(reuse):
        rng = np.random.default_rng(3)
        return FrameRenderer(
            (90, 120), bg, level, 4.0, noise_std=2.0, noise_bank=4, rng=rng, reuse=reuse
        )

    fresh, reused = renderer(False), renderer(True)
    rng = np.random.default_rng(1)
    for k in range(60):
        markers = {f"m{i}": tuple(rng.uniform([-10, -10], [130, 100])) for i in range(6)}
        markers["m2"] = None if k % 5 == 0 else markers["m2"]
        strokes = [
            Stroke(rng.uniform(-20, 140, (int(rng.integers(2, 5)), 2)), int(t), 80.0)
            for t in rng.integers(1, 4, 3)
        ]
        a = fresh.render(markers, strokes, 1.0 + 0.03 * math.sin(k)).copy()
        b = reused.render(markers, strokes, 1.0 + 0.03 * math.sin(k))
        np.testing.assert_array_equal(a, b)
    assert reused.render({}) is b  # the one output buffer


@pytest.mark.parametrize("r", [2.5, 4.0, 7.3])
def test_compiled_coverage_is_the_numpy_formulas(r):
    """disk_coverage's compiled loop gives the numpy formula's numbers (the same operations in
    order), frames from it are the frames from that formula."""
    from leaf_tracking.synthetic import _disk_coverage_numpy

    xy = np.random.default_rng(3).uniform(-5.0, 45.0, (64, 2))
    xy[:8] = np.round(xy[:8])  # whole and half pixels too
    xy[8:16] = np.round(xy[8:16]) + 0.5
    for got, want in zip(disk_coverage(xy, r), _disk_coverage_numpy(xy, r)):
        assert got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)


def test_compiled_paint_is_the_numpy_paint():
    """The markers painted by the compiled loop are the numpy path's pixels (over strokes,
    overlapping each other, cut by the frame's edges, outside it)."""
    xy = np.random.default_rng(5).uniform(-6.0, 66.0, (40, 2))
    xy[-1] = (-30.0, 5.0)  # wholly outside
    r = FrameRenderer((60, 70), background=50.0, marker_level=230.0, radius_px=4.0)
    cov = disk_coverage(xy, 4.0)
    base = np.random.default_rng(6).uniform(0, 255, (60, 70)).astype(np.float32)
    a, b = base.copy(), base.copy()
    pa, pb = r._paint(a, *cov), r._paint_numpy(b, *cov)
    assert pa == pb and 30 < len(pa) < len(xy)  # some cut off, some outside
    np.testing.assert_array_equal(a, b)
