"""Benchmark of the leaf_tracking core (issue 5).

Measures, on one core (cv2.setNumThreads(1); the numba kernel is single-threaded):
1. tracking rate of MarkerTracker with 6 markers on in-memory 640x480 and 1280x1024 frames
   (leaf_scene, noise 4, blur 1, dark markers r = 4 px), and its RMS error against the truth;
2. the baseline measured in the same process on the same frames: full-frame threshold +
   cv2.connectedComponentsWithStats + nearest-neighbour assignment (what Tracker-less scripts
   do; instruments_tracking_notes.md 5.2), its rate and RMS -> ratio_cc = tracker / baseline;
3. decode rate of the sources alone (MJPG AVI, uncompressed TIFF folder, PNG folder) at
   1280x1024, i.e. what bounds `track` end to end;
4. RSS before/after a 10 000-frame run (memory must stay flat).
Rates are the best of 3 repetitions because the machine is shared (the median is printed too).
Last line: BENCH tracking fps_640=... fps_1280=... decode_fps=... ratio_cc=... rms_px=...
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import psutil

from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.sources import open_source
from leaf_tracking.synthetic import leaf_scene, render_markers
from leaf_tracking.tracker import MarkerTracker

PERIOD = 150  # frames per 6 Hz cycle at 900 fps: looping over one cycle is seamless


def scene_frames(shape, origin, length, seed):
    rng = np.random.default_rng(seed)
    truths = [leaf_scene(k / 900.0, origin_px=origin, length_px=length) for k in range(PERIOD)]
    frames = [render_markers(shape, t, 4.0, "dark", 4.0, 1.0, 1.0, rng) for t in truths]
    names = tuple(truths[0])
    return frames, np.array([[t[n] for n in names] for t in truths]), names


def run_tracker(frames, truth, names, n):
    cfg = TrackerConfig(tuple(MarkerSpec(nm, *truth[0, i]) for i, nm in enumerate(names)))
    tr = MarkerTracker(cfg)
    tr.step(frames[0])
    err2, nvalid = 0.0, 0
    t0 = time.perf_counter()
    for k in range(1, n):
        r = tr.step(frames[k % PERIOD])
        d = (r.x_px - truth[k % PERIOD, :, 0]) ** 2 + (r.y_px - truth[k % PERIOD, :, 1]) ** 2
        err2 += float(d[r.valid].sum())
        nvalid += int(r.valid.sum())
    dt = time.perf_counter() - t0
    return (n - 1) / dt, (err2 / max(nvalid, 1)) ** 0.5, nvalid / ((n - 1) * len(names))


def run_cc(frames, truth, n):
    """Baseline: fixed threshold (set once from the first frame), full-frame components,
    marker-sized ones assigned to the nearest previous position."""
    f0 = frames[0]
    med = float(np.median(f0))
    thr = med - 0.5 * (med - float(f0.min()))
    prev = truth[0].copy()
    err2, cnt = 0.0, 0
    t0 = time.perf_counter()
    for k in range(1, n):
        img = frames[k % PERIOD]
        _, mask = cv2.threshold(img, thr, 255, cv2.THRESH_BINARY_INV)
        _n, _lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        keep = (stats[1:, cv2.CC_STAT_AREA] >= 15) & (stats[1:, cv2.CC_STAT_AREA] <= 400)
        c = cents[1:][keep]
        if len(c):
            d = np.hypot(c[:, None, 0] - prev[None, :, 0], c[:, None, 1] - prev[None, :, 1])
            best = c[np.argmin(d, axis=0)]
            prev = best
            e = best - truth[k % PERIOD]
            err2 += float((e ** 2).sum())
            cnt += len(best)
    dt = time.perf_counter() - t0
    return (n - 1) / dt, (err2 / max(cnt, 1)) ** 0.5


def best_of(reps, fn):
    runs = [fn() for _ in range(reps)]
    rates = [r[0] for r in runs]
    best = max(runs, key=lambda r: r[0])
    return best, statistics.median(rates)


def decode_rates(frames, tmp: Path):
    out = {}
    h, w = frames[0].shape
    video = tmp / "v.avi"
    wr = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30, (w, h), isColor=False)
    for f in frames:
        wr.write(f)
    wr.release()
    for ext in ("tif", "png"):
        d = tmp / ext
        d.mkdir()
        for k, f in enumerate(frames):
            cv2.imwrite(str(d / f"frame_{k:05d}.{ext}"), f)
    for name, path in (("mjpg_avi", video), ("tiff_folder", tmp / "tif"),
                       ("png_folder", tmp / "png")):
        src = open_source(path)
        t0 = time.perf_counter()
        n = sum(1 for _ in src)
        out[name] = n / (time.perf_counter() - t0)
    return out


def main() -> int:
    cv2.setNumThreads(1)
    proc = psutil.Process(os.getpid())
    f640, t640, names = scene_frames((480, 640), (150.0, 240.0), 200.0, 1)
    f1280, t1280, _ = scene_frames((1024, 1280), (300.0, 512.0), 500.0, 2)
    run_tracker(f640, t640, names, 50)  # numba kernels loaded/compiled outside the timing
    (fps640, rms640, v640), med640 = best_of(3, lambda: run_tracker(f640, t640, names, 3000))
    (fps1280, rms1280, v1280), med1280 = best_of(3, lambda: run_tracker(f1280, t1280, names,
                                                                        3000))
    (cc640, cc_rms640), cc_med640 = best_of(3, lambda: run_cc(f640, t640, 600))
    (cc1280, cc_rms1280), cc_med1280 = best_of(3, lambda: run_cc(f1280, t1280, 300))
    rss0 = proc.memory_info().rss / 2 ** 20
    fps_long, rms_long, v_long = run_tracker(f640, t640, names, 10_000)
    rss1 = proc.memory_info().rss / 2 ** 20
    with tempfile.TemporaryDirectory() as tmp:
        dec = decode_rates(f1280, Path(tmp))
    print("tracking core, 6 markers, one core (best of 3 | median):")
    print(f"  640x480   {fps640:8.0f} | {med640:6.0f} fps   RMS {rms640:.3f} px  valid {v640:.1%}")
    print(f"  1280x1024 {fps1280:8.0f} | {med1280:6.0f} fps   RMS {rms1280:.3f} px  valid "
          f"{v1280:.1%}")
    print("baseline: full-frame threshold + connectedComponentsWithStats + nearest assignment:")
    print(f"  640x480   {cc640:8.0f} | {cc_med640:6.0f} fps   RMS {cc_rms640:.3f} px")
    print(f"  1280x1024 {cc1280:8.0f} | {cc_med1280:6.0f} fps   RMS {cc_rms1280:.3f} px")
    print(f"  ratio tracker/baseline: {fps640 / cc640:.1f}x at 640x480, "
          f"{fps1280 / cc1280:.1f}x at 1280x1024")
    print("decode only, 1280x1024 8-bit: " + ", ".join(f"{k} {v:.0f} fps" for k, v in
                                                       dec.items()))
    print(f"10 000-frame run at 640x480: {fps_long:.0f} fps, RMS {rms_long:.3f} px, valid "
          f"{v_long:.1%}; RSS before {rss0:.1f} MiB, after {rss1:.1f} MiB "
          f"(delta {rss1 - rss0:+.1f} MiB)")
    rms = max(rms640, rms1280, rms_long)
    print(f"BENCH tracking fps_640={fps640:.0f} fps_1280={fps1280:.0f} "
          f"decode_fps={dec['mjpg_avi']:.0f} ratio_cc={fps640 / cc640:.1f} rms_px={rms:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
