"""Benchmark of the leaf_tracking core (issue 5).

Measures, on one core (cv2.setNumThreads(1); the numba kernel is single-threaded):
1. tracking rate of MarkerTracker with 6 markers on in-memory 640x480 and 1280x1024 frames
   (leaf_scene, noise 4, blur 1, dark markers r = 4 px), and its RMS error against the truth;
2. the baseline measured in the same process on the same frames: full-frame threshold +
   cv2.connectedComponentsWithStats + nearest-neighbour assignment (what Tracker-less scripts
   do; instruments_tracking_notes.md 5.2), its rate and RMS -> ratio_cc = tracker / baseline;
3. decode rate of the sources alone at 1280x1024 (raw mono AVI, MJPG AVI, uncompressed and
   LZW TIFF folders, PNG folder), and `track` end to end (decode + track + CSV, as a user runs
   it) on 900-frame 900 fps recordings: raw mono AVI at 1280x1024 and MJPG at 640x480;
4. RSS before/after a 10 000-frame run (memory must stay flat);
5. accuracy against conditions (radius, contrast / noise, blur) on 320x240 frames;
6. accuracy on the independent renderer's noisier scenes (tests/leaf_video_scene.py: markers on
   bright bending leaf strips, paint discs with a soft rim, defocus, shot + read noise, flicker)
   at contrast/noise 3 and 2.5 (noise 15), with the profile fit and, as the baseline in the same
   run, the thresholded centroid alone (the tracker before the fit);
7. the cost of rendering one frame with the project's one marker renderer
   (leaf_tracking.synthetic.FrameRenderer, issue 13): the virtual camera's default 560x560 frame
   (noise bank, flicker) with rigid and with bent 6-point laminae, and a 640x480 synth_video
   frame (fresh noise, blur 1), each against the frame period of the camera at 250 fps;
8. the re-acquisition cost (bench/tracking_reacquire.py): CPU ms per frame with a marker lost
   and for the first frame after a 40-frame burst, on the virtual rig's frames, old vs new in
   this process (issue 15).
The machine is shared with other jobs, so every rate is given twice: from the thread's CPU time
(time.thread_time: the single-core throughput, insensitive to other processes) and from wall
time (best of 3 repetitions). Tracker and baseline are measured interleaved, rep by rep, and
ratio_cc is the median of the per-rep CPU-time ratios. The BENCH line uses the CPU-time rates.
Last line: BENCH tracking fps_640=... fps_1280=... decode_fps=... (raw AVI) decode_mjpg_fps=...
e2e_raw_1280_x=... e2e_mjpg_640_x=... (x real time) ratio_cc=... rms_px=...
rms_scene_snr3_px=... rms_scene_snr2_5_px=... rms_scene_snr3_centroid_px=...
render_camera_us=... render_camera_bent_us=... render_synth_us=... (CPU time per frame)
lost_ms_old=... lost_ms_new=... lost_ratio=... normal_ms=... burst_ms_old=... burst_ms_new=...
"""

from __future__ import annotations

import array
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import cv2
import machine  # bench/machine.py: states the CPU and the load before the run
import numpy as np
import psutil
import tracking_reacquire  # bench/tracking_reacquire.py

from leaf_tracking import track_cli
from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.sources import open_source
from leaf_tracking.synthetic import leaf_scene, render_markers
from leaf_tracking.tracker import MarkerTracker

PERIOD = 150  # frames per 6 Hz cycle at 900 fps: looping over one cycle is seamless
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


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
    t0, c0 = time.perf_counter(), time.thread_time()
    for k in range(1, n):
        r = tr.step(frames[k % PERIOD])
        d = (r.x_px - truth[k % PERIOD, :, 0]) ** 2 + (r.y_px - truth[k % PERIOD, :, 1]) ** 2
        err2 += float(d[r.valid].sum())
        nvalid += int(r.valid.sum())
    dt, dc = time.perf_counter() - t0, time.thread_time() - c0
    return (
        (n - 1) / dc,
        (n - 1) / dt,
        (err2 / max(nvalid, 1)) ** 0.5,
        nvalid / ((n - 1) * len(names)),
    )


def run_cc(frames, truth, n):
    """Baseline: fixed threshold (set once from the first frame), full-frame components,
    marker-sized ones assigned to the nearest previous position."""
    f0 = frames[0]
    med = float(np.median(f0))
    thr = med - 0.5 * (med - float(f0.min()))
    prev = truth[0].copy()
    err2, cnt = 0.0, 0
    t0, c0 = time.perf_counter(), time.thread_time()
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
            err2 += float((e**2).sum())
            cnt += len(best)
    dt, dc = time.perf_counter() - t0, time.thread_time() - c0
    return (n - 1) / dc, (n - 1) / dt, (err2 / max(cnt, 1)) ** 0.5


def interleaved(reps, tracker, baseline):
    """-> (tracker cpu fps median, wall best, rms, valid), (baseline cpu, wall, rms), ratio"""
    t_runs, b_runs = [], []
    for _ in range(reps):
        t_runs.append(tracker())
        b_runs.append(baseline())
    ratio = statistics.median(t[0] / b[0] for t, b in zip(t_runs, b_runs))
    t = (
        statistics.median(r[0] for r in t_runs),
        max(r[1] for r in t_runs),
        t_runs[-1][2],
        min(r[3] for r in t_runs),
    )
    b = (statistics.median(r[0] for r in b_runs), max(r[1] for r in b_runs), b_runs[-1][2])
    return t, b, ratio


CONDITIONS = (
    (4.0, 140.0, 4.0, 1.0),
    (2.0, 140.0, 4.0, 0.7),
    (4.0, 60.0, 8.0, 1.0),
    (4.0, 40.0, 8.0, 1.0),
    (4.0, 140.0, 15.0, 1.0),
    (4.0, 140.0, 4.0, 2.5),
)


def accuracy(radius, contrast, noise, blur, n=200):
    """RMS / max error [px] and valid fraction of the 6 leaf_scene markers, 320x240."""
    rng = np.random.default_rng(0)
    truths = [leaf_scene(k / 900.0, origin_px=(60.0, 120.0), length_px=200.0) for k in range(n)]
    names = tuple(truths[0])
    tr = MarkerTracker(
        TrackerConfig(tuple(MarkerSpec(nm, *truths[0][nm], radius) for nm in names))
    )
    err, valid = [], 0
    for t in truths:
        r = tr.step(
            render_markers((240, 320), t, radius, "dark", noise, blur, 1.0, rng, contrast=contrast)
        )
        ref = np.array([t[nm] for nm in names])
        d = np.hypot(r.x_px - ref[:, 0], r.y_px - ref[:, 1])
        err += list(d[r.valid])
        valid += int(r.valid.sum())
    e = np.array(err)
    return float(np.sqrt((e**2).mean())), float(e.max()), valid / (n * len(names))


def scene_accuracy(noise, contrast, fit=True, n=300):
    """RMS / p99 error [px] and valid fraction on the independent renderer's scene."""
    from leaf_video_scene import LeafVideo, names

    v = LeafVideo(noise=noise, contrast=contrast, seed=11)
    nm = names()
    t0 = v.truth(0)
    tr = MarkerTracker(
        TrackerConfig(tuple(MarkerSpec(m, t0[m][0] + 0.8, t0[m][1] - 0.6, v.radius) for m in nm))
    )
    err, valid = [], 0
    for k in range(n):
        r = tr.step(v.frame(k))
        if k == 0 and not fit:
            tr._d2max[:] = 0.0  # the baseline: thresholded centroid only (no profile fit)
        t = v.truth(k)
        d = np.hypot(
            r.x_px - np.array([t[m][0] for m in nm]), r.y_px - np.array([t[m][1] for m in nm])
        )
        err += list(d[r.valid])
        valid += int(r.valid.sum())
    e = np.array(err)
    return float(np.sqrt((e**2).mean())), float(np.percentile(e, 99)), valid / (n * len(nm))


def render_cost(n=300, reps=5):
    """CPU-time us per frame (median of reps): the virtual camera's default frame (560x560,
    bright markers, noise bank, flicker; rigid, then both laminae bent as 6-point chains) and a
    synth_video frame (640x480, fresh noise 4, blur 1)."""
    from leaf_lab.rig.camera_render import (
        DEFAULT_GEOMETRY,
        CameraRenderer,
        LeafPose,
        RenderSettings,
        reach_view,
    )

    cam = CameraRenderer(reach_view(DEFAULT_GEOMETRY, 560, 560), RenderSettings(560, 560))

    def states(bent):
        """PERIOD world states per leaf as the node gets them (LeafState-like, array('d'))."""
        out = []
        for k in range(PERIOD):
            st = {}
            for leaf, phi, th in (("natural", -0.45, -0.52), ("artificial", -0.2, -0.31)):
                th += 0.1 * np.sin(0.05 * k)
                xs, ys = [], []
                if bent:
                    g = DEFAULT_GEOMETRY[leaf]
                    a = th + 0.3 * np.linspace(0.0, 1.0, 5) ** 2  # angles of 5 pieces
                    seg = g.lamina_length_m / 5
                    x0, y0 = g.petiole_chord_m * np.cos(phi), g.petiole_chord_m * np.sin(phi)
                    xs = x0 + seg * np.concatenate(([0.0], np.cumsum(np.cos(a))))
                    ys = y0 + seg * np.concatenate(([0.0], np.cumsum(np.sin(a))))
                st[leaf] = SimpleNamespace(
                    phi_rad=phi,
                    theta_e_rad=th,
                    lamina_x_m=array.array("d", xs),
                    lamina_y_m=array.array("d", ys),
                )
            out.append(st)
        return out

    rigid, bent = states(False), states(True)

    def camera(st):  # what virtual_camera does per frame: LeafPose.of + render
        return cam.render({leaf: LeafPose.of(s, leaf) for leaf, s in st.items()})

    rng = np.random.default_rng(0)
    truths = [leaf_scene(k / 900.0) for k in range(PERIOD)]
    jobs = {
        "camera": lambda k: camera(rigid[k % PERIOD]),
        "camera_bent": lambda k: camera(bent[k % PERIOD]),
        "synth": lambda k: render_markers(
            (480, 640), truths[k % PERIOD], 4.0, "dark", 4.0, 1.0, 1.0, rng
        ),
    }
    runs = {name: [] for name in jobs}
    for _ in range(reps):  # interleaved: the machine's load changes from rep to rep
        for name, job in jobs.items():
            c0 = time.thread_time()
            for k in range(n):
                job(k)
            runs[name].append((time.thread_time() - c0) / n * 1e6)
    return {name: statistics.median(r) for name, r in runs.items()}


def write_video(path: Path, frames, fourcc: str, n: int) -> None:
    h, w = frames[0].shape
    wr = cv2.VideoWriter(
        str(path), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), 30, (w, h), isColor=False
    )
    for k in range(n):
        wr.write(frames[k % len(frames)])
    wr.release()


def decode_rates(frames, tmp: Path):
    """Source alone, wall fps over the 150 frames: raw mono AVI (packet views), MJPG AVI
    (OpenCV in threads), uncompressed TIFF folder (tifffile), LZW TIFF and PNG folders."""
    out = {}
    write_video(tmp / "raw.avi", frames, "Y800", len(frames))
    write_video(tmp / "mjpg.avi", frames, "MJPG", len(frames))
    for name, params in (("tif", [cv2.IMWRITE_TIFF_COMPRESSION, 1]), ("lzw", []), ("png", [])):
        d = tmp / name
        d.mkdir()
        for k, f in enumerate(frames):
            cv2.imwrite(str(d / f"frame_{k:05d}.{'png' if name == 'png' else 'tif'}"), f, params)
    for name, path in (
        ("raw_avi", tmp / "raw.avi"),
        ("mjpg_avi", tmp / "mjpg.avi"),
        ("tiff_folder", tmp / "tif"),
        ("lzw_tiff_folder", tmp / "lzw"),
        ("png_folder", tmp / "png"),
    ):
        best = 0.0
        for _ in range(2):  # the first pass also fills the page cache
            src = open_source(path, mono=True)
            t0 = time.perf_counter()
            n = sum(1 for _ in src)
            best = max(best, n / (time.perf_counter() - t0))
        out[name] = best
    return out


def end_to_end(frames, truth, names, tmp: Path, fourcc: str, n: int, radius: float):
    """`track` as a user runs it (decode + track + CSV) on an n-frame 900 fps recording:
    -> (fps, x real time, RMS px against the truth)."""
    video = tmp / f"e2e_{fourcc}.avi"
    write_video(video, frames, fourcc, n)
    cfg = tmp / "markers.yaml"
    cfg.write_text(
        f"fps: 900.0\ndefaults: {{radius_px: {radius:g}, polarity: dark}}\nmarkers:\n"
        + "".join(
            f"  {nm}: [{truth[0, i, 0]:.2f}, {truth[0, i, 1]:.2f}]\n" for i, nm in enumerate(names)
        )
    )
    out = tmp / "tracks.csv"
    t0 = time.perf_counter()
    code = track_cli.main([str(video), "--config", str(cfg), "-o", str(out), "--quiet"])
    dt = time.perf_counter() - t0
    if code != 0:
        raise RuntimeError(f"track exited {code}")
    rows = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    k = rows["frame"] % len(frames)
    ref = truth[k, [names.index(m) for m in rows["marker"]]]
    ok = rows["valid"] == 1
    err = np.hypot(rows["x_px"] - ref[:, 0], rows["y_px"] - ref[:, 1])[ok]
    video.unlink()
    return n / dt, n / dt / 900.0, float(np.sqrt((err**2).mean()))


def kernel_cache() -> str:
    """Whether the numba kernels came from the on-disk cache (a miss: compiled in this run,
    e.g. after a source change or on another CPU) and how many signatures each has (more than
    one per frame type would mean a recompilation per call site), and the CPU LLVM compiled
    them for (numba's cache is per CPU model and features)."""
    import llvmlite.binding as llvm

    from leaf_tracking import frame_kernels, refine

    parts = []
    for name, f in (
        ("refine_markers", refine.refine_markers),
        ("begin_frame", frame_kernels.begin_frame),
        ("accept_tracked", frame_kernels.accept_tracked),
        ("finish_frame", frame_kernels.finish_frame),
    ):
        st = f.stats
        parts.append(
            f"{name} {len(f.signatures)} sig, {sum(st.cache_hits.values())} cached / "
            f"{sum(st.cache_misses.values())} compiled"
        )
    return f"numba kernels (LLVM cpu {llvm.get_host_cpu_name()}): " + "; ".join(parts)


def main() -> int:
    cv2.setNumThreads(1)
    proc = psutil.Process(os.getpid())
    f640, t640, names = scene_frames((480, 640), (150.0, 240.0), 200.0, 1)
    f1280, t1280, _ = scene_frames((1024, 1280), (300.0, 512.0), 500.0, 2)
    run_tracker(f640, t640, names, 50)  # numba kernels loaded/compiled outside the timing
    print(kernel_cache())
    t640r, b640r, ratio640 = interleaved(
        3, lambda: run_tracker(f640, t640, names, 3000), lambda: run_cc(f640, t640, 600)
    )
    t1280r, b1280r, ratio1280 = interleaved(
        3, lambda: run_tracker(f1280, t1280, names, 3000), lambda: run_cc(f1280, t1280, 300)
    )
    rss0 = proc.memory_info().rss / 2**20
    fps_long, wall_long, rms_long, v_long = run_tracker(f640, t640, names, 10_000)
    rss1 = proc.memory_info().rss / 2**20
    with tempfile.TemporaryDirectory() as tmp:
        dec = decode_rates(f1280, Path(tmp))
        e2e_raw = end_to_end(f1280, t1280, list(names), Path(tmp), "Y800", 900, 4.0)
        e2e_mjpg = end_to_end(f640, t640, list(names), Path(tmp), "MJPG", 900, 4.0)
    print("tracking core, 6 markers, one core: CPU-time fps (median of 3) | wall fps (best):")
    for size, (c, w, rms, v) in (("640x480  ", t640r), ("1280x1024", t1280r)):
        print(f"  {size} {c:8.0f} | {w:6.0f} fps   RMS {rms:.3f} px  valid {v:.1%}")
    print("baseline: full-frame threshold + connectedComponentsWithStats + nearest assignment:")
    for size, (c, w, rms) in (("640x480  ", b640r), ("1280x1024", b1280r)):
        print(f"  {size} {c:8.0f} | {w:6.0f} fps   RMS {rms:.3f} px")
    print(
        f"  ratio tracker/baseline (CPU time): {ratio640:.1f}x at 640x480, "
        f"{ratio1280:.1f}x at 1280x1024"
    )
    print(
        "decode only, 1280x1024 8-bit, wall fps: "
        + ", ".join(f"{k} {v:.0f}" for k, v in dec.items())
    )
    print("end to end, `track` of a 900-frame 900 fps recording (decode + track + CSV, wall):")
    for what, (fps, x, rms) in (
        ("raw mono AVI 1280x1024", e2e_raw),
        ("MJPG AVI 640x480      ", e2e_mjpg),
    ):
        print(f"  {what} {fps:6.0f} fps = {x:.2f}x real time, RMS {rms:.3f} px")
    print(
        f"10 000-frame run at 640x480: {fps_long:.0f} fps CPU ({wall_long:.0f} wall), RMS "
        f"{rms_long:.3f} px, valid {v_long:.1%}; RSS before {rss0:.1f} MiB, after "
        f"{rss1:.1f} MiB (delta {rss1 - rss0:+.1f} MiB)"
    )
    print("accuracy vs conditions (320x240, 200 frames, 6 markers):")
    print("  radius contrast noise blur |  RMS px   max px  valid")
    for c in CONDITIONS:
        rms_c, max_c, v_c = accuracy(*c)
        print(
            f"  {c[0]:6.1f} {c[1]:8.0f} {c[2]:5.0f} {c[3]:4.1f} | {rms_c:7.3f} {max_c:8.3f} "
            f"{v_c:6.1%}"
        )
    print(
        "independent renderer (tests/leaf_video_scene.py), 320x240, 300 frames, 6 markers on "
        "bright strips, noise 15:"
    )
    print("  contrast/noise  method            |  RMS px   p99 px  valid")
    scene = {}
    for c, label in ((45.0, "3"), (37.5, "2.5")):
        for fit in (True, False):
            if not fit and label != "3":
                continue
            rms_s, p99_s, v_s = scene_accuracy(15.0, c, fit)
            scene[(label, fit)] = rms_s
            print(
                f"  {label:>14}  {'profile fit' if fit else 'centroid only':16s}  | "
                f"{rms_s:7.3f} {p99_s:8.3f} {v_s:6.1%}"
            )
    cost = render_cost()
    print("rendering one frame (leaf_tracking.synthetic.FrameRenderer), CPU time:")
    for name, what in (
        ("camera", "virtual camera 560x560, rigid laminae"),
        ("camera_bent", "virtual camera 560x560, bent laminae"),
        ("synth", "synth_video 640x480, noise 4, blur 1"),
    ):
        print(
            f"  {what:38s} {cost[name]:7.0f} us = {cost[name] / 4000:.2f} x the frame period "
            "at 250 fps"
        )
    reacquire = tracking_reacquire.report(tracking_reacquire.reacquire_cost())
    rms = max(t640r[2], t1280r[2], rms_long)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    print(
        f"BENCH tracking fps_640={t640r[0]:.0f} fps_1280={t1280r[0]:.0f} "
        f"decode_fps={dec['raw_avi']:.0f} decode_mjpg_fps={dec['mjpg_avi']:.0f} "
        f"e2e_raw_1280_x={e2e_raw[1]:.2f} e2e_mjpg_640_x={e2e_mjpg[1]:.2f} "
        f"ratio_cc={ratio640:.1f} rms_px={rms:.3f} rms_scene_snr3_px={scene[('3', True)]:.3f} "
        f"rms_scene_snr2_5_px={scene[('2.5', True)]:.3f} "
        f"rms_scene_snr3_centroid_px={scene[('3', False)]:.3f} "
        f"render_camera_us={cost['camera']:.0f} render_camera_bent_us={cost['camera_bent']:.0f} "
        f"render_synth_us={cost['synth']:.0f} {reacquire}"
    )
    return 0


if __name__ == "__main__":
    machine.announce()
    sys.exit(main())
