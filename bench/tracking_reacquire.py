"""Re-acquisition cost of the tracker (issue 15: a frame with a lost marker cost ~100x a normal
one, which under load made the tracker skip more frames), old vs new in the same process.

Frames: the virtual rig's camera (leaf_lab camera_render, 560x560 reach view, 100 fps) on the
model's motion (leaf_sim.solver, 6 m/s, mu = 0.6, kappa = 1, 3 s). Two cases:
- `lost`: the artificial tip hidden from frame 30 on (its blob gone): CPU ms per frame over the
  frames with it lost (the growing-box search every frame, the joint full-frame attempt every
  reacquire_every frames), against the same frames with it visible (`normal`);
- `burst`: the frame after a 40-frame gap (every marker lost, all six re-assigned jointly):
  CPU ms of that frame, median over 8 gap positions.
`old` = the tracker as before this work, rebuilt in this process from the parts that changed:
detection on the whole frame (MarkerTracker.detect_in_region = False) with four labellings
(_detect_four_levels below, the former detect_blobs), and the Python loop over the lamina's
hypotheses (_hypotheses_loop below, the former LeafGeometry._lamina_hypotheses). `new` = the
tracker as it is. Both interleaved, 3 repetitions, CPU time of the thread (time.thread_time),
one OpenCV thread. Run alone: python bench/tracking_reacquire.py (also part of
bench/tracking.py's BENCH line).
"""

from __future__ import annotations

import itertools
import math
import statistics
import sys
import time
from contextlib import contextmanager

import cv2
import numpy as np

from leaf_tracking import identity, tracker
from leaf_tracking.config import config_from_dict
from leaf_tracking.tracker import MarkerTracker

FPS = 100.0
HIDDEN = "artificial_tip"


def _detect_four_levels(img, polarity, radius_px, min_contrast=None, k_noise=6.0):
    """The former detect_blobs: one labelling of the whole image per level (baseline)."""
    f = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.0)
    side = 2 * int(math.ceil(2.0 * radius_px)) + 1
    se = cv2.getStructuringElement(cv2.MORPH_RECT, (side, side))
    op = cv2.MORPH_BLACKHAT if polarity == "dark" else cv2.MORPH_TOPHAT
    resp = cv2.morphologyEx(f, op, se)
    sub = resp[::3, ::3]
    med = float(np.median(sub))
    noise = 1.4826 * float(np.median(np.abs(sub - med)))
    thr = med + k_noise * max(noise, 1e-6 * max(float(resp.max()), 1.0))
    thr = max(thr, float(min_contrast) if min_contrast is not None else 0.4 * float(resp.max()))
    a0 = math.pi * radius_px**2
    found = []
    top = float(resp.max())
    for level in (thr, 1.5 * thr, 2.2 * thr, 3.2 * thr):
        if level >= top:
            break
        mask = cv2.compare(resp, level, cv2.CMP_GT)
        n, lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        for i in range(1, n):
            x, y, w, h, area = (int(v) for v in stats[i, :5])
            if not (a0 / 4 <= area <= 4 * a0) or max(w, h) > 2.5 * min(w, h) + 1:
                continue
            cx, cy = float(cents[i, 0]), float(cents[i, 1])
            if any(math.hypot(cx - fx, cy - fy) < radius_px for fx, fy, _a, _p in found):
                continue
            win = lab[y : y + h, x : x + w] == i
            found.append((cx, cy, float(area), float(resp[y : y + h, x : x + w][win].max())))
    if not found:
        return np.zeros((0, 4))
    out = np.array(found)
    return out[np.argsort(-out[:, 3])]


def _hypotheses_loop(self, gi, la, lost_set, opts_of, cand, x, y, valid):
    """The former LeafGeometry._lamina_hypotheses: a Python loop over the combinations."""
    options = []
    for i in la.members:
        if i in lost_set:
            ok, c = opts_of[i]
            options.append(
                [(int(j), float(cj)) for j, cj in zip(ok, c)] + [(-1, identity.NONE_COST)]
            )
        elif valid[i]:
            options.append([(-2, 0.0)])
        else:
            options.append([(-1, 0.0)])
    combos = list(itertools.product(*options))
    pts = np.full((len(combos), 3, 2), np.nan)
    unary = np.zeros(len(combos))
    dup = np.zeros(len(combos), bool)
    for h, combo in enumerate(combos):
        used = [j for j, _ in combo if j >= 0]
        dup[h] = len(used) != len(set(used))
        for s, (j, c) in enumerate(combo):
            unary[h] += c
            if j >= 0:
                pts[h, s] = cand[j]
            elif j == -2:
                i = la.members[s]
                pts[h, s] = (x[i], y[i])
    cost = unary + self.lamina_cost(la, pts, gi)
    cost[dup] = np.inf
    out = []
    for h in np.argsort(cost)[: identity._TOP]:
        if not math.isfinite(cost[h]):
            break
        pairs = tuple(
            (la.members[s], j) for s, (j, _c) in enumerate(combos[h]) if la.members[s] in lost_set
        )
        out.append((float(cost[h]), pairs))
    if not out:
        out.append((identity.NONE_COST * 3, tuple((i, -1) for i in la.members if i in lost_set)))
    return out


@contextmanager
def old_tracker():
    saved = (
        tracker.detect_blobs,
        MarkerTracker.detect_in_region,
        identity.LeafGeometry._lamina_hypotheses,
    )
    tracker.detect_blobs = _detect_four_levels
    MarkerTracker.detect_in_region = False
    identity.LeafGeometry._lamina_hypotheses = _hypotheses_loop
    try:
        yield
    finally:
        (
            tracker.detect_blobs,
            MarkerTracker.detect_in_region,
            identity.LeafGeometry._lamina_hypotheses,
        ) = saved


def rig_frames(seconds=3.0):
    """(frames with every marker, frames with HIDDEN gone from frame 30, tracker config)."""
    from leaf_lab.rig.camera_render import (
        DEFAULT_GEOMETRY,
        CameraRenderer,
        RenderSettings,
        calibration_document,
        reach_view,
    )
    from leaf_sim.params import load_pair
    from leaf_sim.solver import simulate

    pair = load_pair().replace({"wind.speed_mps": 6.0, "mu": 0.6, "kappa": 1.0})
    r = simulate(pair, seconds, output_dt_s=1.0 / FPS)
    s = RenderSettings(width=560, height=560, seed=0)
    cal = reach_view(DEFAULT_GEOMETRY, s.width, s.height)
    cam = CameraRenderer(cal, s)
    angles = [
        {"natural": (r.phi[k, 0], r.theta_e[k, 0]), "artificial": (r.phi[k, 1], r.theta_e[k, 1])}
        for k in range(r.t_s.size)
    ]
    full, hidden = [], []
    for k, a in enumerate(angles):
        markers, strokes = cam.scene_px(a)
        full.append(cam._frame.render(dict(markers), strokes, 1.0))
        if k >= 30:
            markers[HIDDEN] = None
        hidden.append(cam._frame.render(markers, strokes, 1.0))
    doc = calibration_document(cal, s, cam.markers_px(angles[0]), FPS, 40.0)
    return full, hidden, config_from_dict(doc)


def _per_frame_ms(frames, cfg, start):
    tr = MarkerTracker(cfg)
    cost = []
    for f in frames:
        c0 = time.thread_time()
        tr.step(f)
        cost.append(time.thread_time() - c0)
    return 1e3 * float(np.mean(cost[start:]))


def _burst_ms(frames, cfg, gap=40, positions=8):
    out = []
    span = (len(frames) - gap - 20) // positions
    for i in range(positions):
        tr = MarkerTracker(cfg)
        k0 = 10 + i * span
        for k in range(k0):
            tr.step(frames[k])
        c0 = time.thread_time()
        r = tr.step(frames[k0 + gap], gap=gap + 1)
        out.append(time.thread_time() - c0)
        assert r.valid.sum() >= 3, "the bench's burst frame re-acquired too little"
    return 1e3 * statistics.median(out)


def reacquire_cost(reps=3) -> dict[str, float]:
    cv2.setNumThreads(1)
    full, hidden, cfg = rig_frames()
    _per_frame_ms(full[:40], cfg, 0)  # kernels loaded outside the timing
    runs = {k: [] for k in ("normal", "lost_old", "lost_new", "burst_old", "burst_new")}
    for _ in range(reps):
        runs["normal"].append(_per_frame_ms(full, cfg, 40))
        with old_tracker():
            runs["lost_old"].append(_per_frame_ms(hidden, cfg, 40))
            runs["burst_old"].append(_burst_ms(full, cfg))
        runs["lost_new"].append(_per_frame_ms(hidden, cfg, 40))
        runs["burst_new"].append(_burst_ms(full, cfg))
    return {k: statistics.median(v) for k, v in runs.items()}


def report(c: dict[str, float]) -> str:
    print("re-acquisition, virtual rig's 560x560 frames, CPU ms per frame (median of 3):")
    print(f"  every marker visible                 {c['normal']:7.3f}")
    print(
        f"  {HIDDEN} lost (mean per frame)  old {c['lost_old']:7.3f}  new {c['lost_new']:7.3f}"
        f"  old/new {c['lost_old'] / c['lost_new']:.1f}x"
    )
    print(
        f"  first frame after a 40-frame burst   old {c['burst_old']:7.3f}  new "
        f"{c['burst_new']:7.3f}  old/new {c['burst_old'] / c['burst_new']:.1f}x"
    )
    return (
        f"lost_ms_old={c['lost_old']:.2f} lost_ms_new={c['lost_new']:.2f} "
        f"lost_ratio={c['lost_old'] / c['lost_new']:.1f} normal_ms={c['normal']:.3f} "
        f"burst_ms_old={c['burst_old']:.1f} burst_ms_new={c['burst_new']:.1f}"
    )


if __name__ == "__main__":
    import os

    import machine  # bench/machine.py: states the CPU and the load before the run

    machine.announce()
    line = report(reacquire_cost())
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    print(f"BENCH tracking_reacquire {line}")
    sys.exit(0)
