"""The tracker on the virtual rig's frames with frames missing as on a loaded rig (issue 14:
every marker tracked in >= 99 % of the frames in every demo configuration).

Frames: leaf_sim.solver.simulate (12 s, 6 m/s) in the demo's configurations -- the model's
leaves at mu = 0.6, kappa = 1 (the repeated-impact regime, `--world-like-model`), the model's
leaves at mu = kappa = 1 (constant contact) and the rig's different world
(leaf_lab/config/world_*.yaml, mu = 0.6) -- drawn by the rig's camera (leaf_lab camera_render:
560x560 reach view, 100 fps, noise 2, bright markers r = 4 px) and tracked by the tracker core
with the camera's tracker config (search_px 40), through these drop patterns:
- `all`: every frame;
- `paceR`: the tracker's own pacing at keep ratio R (Bresenham: runs of <= ceil(1/R) - 1);
- `burstS`: random bursts of 5-60 missing frames after runs of 20-120 (seed S);
- `bothR`: pacing at R of the frames a burst pattern leaves.
Per pattern: the fraction of tracked frames in which every marker is valid, the worst single
marker's valid fraction, the number of valid samples more than 3 px from their own marker
(`wrong`; the tracker's error is ~0.1 px, the closest markers 16 px apart) and the RMS / max
error of the valid ones. No timing (see bench/tracking_reacquire.py for the cost).
Last line: BENCH tracking_drops <config>_min_valid=... (%, worst pattern) wrong=... (total).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    MARKERS,
    CameraRenderer,
    RenderSettings,
    calibration_document,
    reach_view,
)
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate
from leaf_tracking.config import config_from_dict
from leaf_tracking.pacing import FramePacer
from leaf_tracking.tracker import MarkerTracker

WORLD = Path(__file__).resolve().parents[1] / "ros_ws/src/leaf_lab/config"
CONFIGS = {
    "equal_mu06": (None, None, 0.6, 1.0),
    "const_mu1": (None, None, 1.0, 1.0),
    "different": (WORLD / "world_natural.yaml", WORLD / "world_artificial.yaml", 0.6, 1.0),
}
FPS = 100.0
WRONG_PX = 3.0


def rig_frames(name, seconds=12.0):
    nat, art, mu, kappa = CONFIGS[name]
    pair = load_pair(nat, art).replace({"wind.speed_mps": 6.0, "mu": mu, "kappa": kappa})
    r = simulate(pair, seconds, output_dt_s=1.0 / FPS)
    if not r.ok:
        raise SystemExit(f"tracking_drops: {name}: the model run failed: {r.message}")
    s = RenderSettings(width=560, height=560, seed=0)
    cal = reach_view(DEFAULT_GEOMETRY, s.width, s.height)
    cam = CameraRenderer(cal, s)
    angles = [
        {"natural": (r.phi[k, 0], r.theta_e[k, 0]), "artificial": (r.phi[k, 1], r.theta_e[k, 1])}
        for k in range(r.t_s.size)
    ]
    frames = [cam.render(a)[0] for a in angles]
    truth = np.array([[cam.markers_px(a)[n] for n in MARKERS] for a in angles])
    return frames, truth, calibration_document(cal, s, cam.markers_px(angles[0]), FPS, 40.0)


def pacing(n, keep):
    """The frames tracker_node's pacer (leaf_tracking.pacing) keeps at keep ratio `keep`: a
    tracking cost of period / keep with no headroom (the first three frames, before a cost is
    known, are all kept)."""
    pacer, period = FramePacer(headroom=1.0), 1.0 / FPS
    out = []
    for k in range(n):
        if pacer.offer(k * period):
            out.append(k)
            pacer.tracked(period / keep)
    return out


def bursts(n, rng):
    keep = np.ones(n, bool)
    k = 10
    while k < n:
        k += int(rng.integers(20, 120))
        length = int(rng.integers(5, 61))
        keep[k : k + length] = False
        k += length
    return list(np.flatnonzero(keep))


def patterns(n):
    out = {"all": list(range(n))}
    for keep in (0.3, 0.5, 0.7, 0.9):
        out[f"pace{keep}"] = pacing(n, keep)
    for seed in range(3):
        out[f"burst{seed}"] = bursts(n, np.random.default_rng(seed))
    for keep, seed in ((0.5, 7), (0.8, 8)):
        b = set(bursts(n, np.random.default_rng(seed)))
        out[f"both{keep}"] = [k for k in pacing(n, keep) if k in b]
    return out


def track(frames, truth, doc, kept):
    cfg = config_from_dict(doc)
    order = [MARKERS.index(n) for n in cfg.names]
    tr = MarkerTracker(cfg)
    prev, all_valid, wrong, errs = None, 0, 0, []
    per_marker = np.zeros(len(order))
    for k in kept:
        r = tr.step(frames[k], gap=1 if prev is None else k - prev)
        prev = k
        e = np.hypot(r.x_px - truth[k, order, 0], r.y_px - truth[k, order, 1])
        all_valid += int(r.valid.all())
        per_marker += r.valid
        wrong += int(((e > WRONG_PX) & r.valid).sum())
        errs.extend(e[r.valid])
    errs = np.array(errs) if errs else np.zeros(1)
    n = len(kept)
    return dict(
        n=n,
        all_valid=100.0 * all_valid / n,
        worst=100.0 * per_marker.min() / n,
        wrong=wrong,
        rms=float(np.sqrt(np.mean(errs**2))),
        max=float(errs.max()),
    )


def main(names) -> int:
    fields, total_wrong = [], 0
    for name in names:
        frames, truth, doc = rig_frames(name)
        print(f"{name}: {len(frames)} frames at {FPS:g} fps")
        print("  pattern    tracked  all valid  worst marker  wrong  RMS px  max px")
        worst = 100.0
        for p, kept in patterns(len(frames)).items():
            m = track(frames, truth, doc, kept)
            worst = min(worst, m["all_valid"])
            total_wrong += m["wrong"]
            print(
                f"  {p:9s} {m['n']:7d} {m['all_valid']:9.2f}% {m['worst']:11.2f}% "
                f"{m['wrong']:6d} {m['rms']:7.3f} {m['max']:7.2f}"
            )
        fields.append(f"{name}_min_valid={worst:.2f}")
    print(f"BENCH tracking_drops {' '.join(fields)} wrong={total_wrong}")
    return 0


if __name__ == "__main__":
    import machine  # bench/machine.py: states the CPU and the load before the run

    machine.announce()
    sys.exit(main(sys.argv[1:] or list(CONFIGS)))
