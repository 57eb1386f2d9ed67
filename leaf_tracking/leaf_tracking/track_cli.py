"""`track`: batch marker tracking of a recorded video or image folder into CSV files.

track VIDEO --fps 900 --config markers.yaml -o tracks.csv [--preview preview.png]
track FOLDER --fps 900 --marker natural_tip=412,180 --marker ... -o tracks.csv
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from leaf_common.atomic import atomic_path, cli_errors, partial_name

from .calibration import Calibration
from .config import TrackerConfig, load_config, parse_marker_arg
from .detect import detect_blobs
from .errors import TrackingError
from .frames import to_gray
from .output import CsvWriter
from .preview import annotate
from .session import TrackingSession
from .sources import open_source, prefetch


def _pair(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected X,Y in px") from None
    return x, y


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="track", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("source", help="video file or folder of numbered TIFF/PNG frames")
    ap.add_argument(
        "--fps",
        type=float,
        help="the camera's true frame rate (overrides the "
        "config's fps; a container's fps is not trusted)",
    )
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--config", help="marker configuration YAML (see docs/tracking.md)")
    g.add_argument(
        "--marker",
        action="append",
        metavar="NAME=X,Y",
        default=[],
        help="a marker and its position in the first frame [px]; repeat per marker",
    )
    ap.add_argument("--radius", type=float, default=4.0, help="marker radius [px] for --marker")
    ap.add_argument(
        "--polarity",
        choices=("dark", "bright"),
        default="dark",
        help="marker polarity for --marker and --list-blobs",
    )
    ap.add_argument(
        "--min-snr",
        type=float,
        metavar="S",
        help="contrast / pixel noise a marker needs in the first frame and to be "
        "re-found (default 1.5, or the config's tracking: min_snr)",
    )
    ap.add_argument("--mm-per-px", type=float, help="calibration scale (overrides the config)")
    ap.add_argument("--origin", type=_pair, metavar="X,Y", help="petiole joint O [px]")
    ap.add_argument("--axis-deg", type=float, help="world x axis, ccw from image x [deg]")
    ap.add_argument("-o", "--output", help="tracks CSV (one row per marker per frame)")
    ap.add_argument("--leaves", help="per-frame leaf CSV (default: <output>_leaves.csv)")
    ap.add_argument("--preview", help="PNG of the last frame with the tracks drawn")
    ap.add_argument("--start", type=int, default=0, help="first frame to track (0-based)")
    ap.add_argument("--frames", type=int, help="track at most this many frames")
    ap.add_argument(
        "--list-blobs",
        action="store_true",
        help="print the marker-like blobs of the first frame and exit",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap


def _config(a: argparse.Namespace) -> TrackerConfig:
    if a.config:
        cfg = load_config(a.config)
    elif a.marker:
        cfg = TrackerConfig(tuple(parse_marker_arg(m, a.radius, a.polarity) for m in a.marker))
    else:
        raise TrackingError(
            "no markers: give --config markers.yaml or --marker NAME=X,Y "
            "(use --list-blobs to find the positions)"
        )
    cal = cfg.calibration
    if a.mm_per_px is not None or a.origin is not None or a.axis_deg is not None:
        cal = Calibration(
            a.mm_per_px if a.mm_per_px is not None else cal.mm_per_px,
            a.origin if a.origin is not None else cal.origin_px,
            math.radians(a.axis_deg) if a.axis_deg is not None else cal.axis_angle_rad,
        )
    fps = a.fps if a.fps is not None else cfg.fps
    params = cfg.params if a.min_snr is None else replace(cfg.params, min_snr=a.min_snr)
    return TrackerConfig(cfg.markers, cal, params, fps)


def _preview(gray, r, tracks, radius, title) -> np.ndarray:
    """Last frame cropped to the tracks (+ margin) and enlarged so that a 900-frame run of a
    few-px marker stays legible."""
    pts = np.array(
        [p for tr in tracks.values() for p in tr] or [(x, y) for x, y in zip(r.x_px, r.y_px)]
    )
    h, w = gray.shape
    m = 12 * radius + 20
    x0, y0 = max(int(pts[:, 0].min() - m), 0), max(int(pts[:, 1].min() - m), 0)
    x1, y1 = min(int(pts[:, 0].max() + m), w), min(int(pts[:, 1].max() + m), h)
    scale = int(max(1, min(4, 800 // max(x1 - x0, 1))))
    shifted = {n: [(x - x0, y - y0) for x, y in tr] for n, tr in tracks.items()}
    pic = annotate(
        gray[y0:y1, x0:x1], r.names, r.x_px - x0, r.y_px - y0, r.valid, radius, shifted, scale
    )
    cv2.putText(pic, title, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return pic


def _list_blobs(a: argparse.Namespace) -> int:
    for fr in open_source(a.source):
        blobs = detect_blobs(to_gray(fr.image), a.polarity, a.radius)
        print(f"{len(blobs)} {a.polarity} blobs of radius ~{a.radius} px in frame {fr.index}:")
        for x, y, area, _response in blobs:
            print(f"  --marker NAME={x:.1f},{y:.1f}    (area {area:.0f} px)")
        return 0
    raise TrackingError(f"source {a.source}: no frames")


class Stopped(Exception):
    """SIGTERM (a launcher's or a scheduler's stop) during a run, handled as Ctrl-C is."""

    def __init__(self, signal_name: str) -> None:
        super().__init__(signal_name)
        self.signal = signal_name


def _why(e: BaseException) -> str:
    if isinstance(e, Stopped):
        return e.signal
    return "SIGINT" if isinstance(e, KeyboardInterrupt) else f"error: {e}"


def _quiet_signals() -> None:
    """While the partial files are closed and reported, a further Ctrl-C / SIGTERM waits."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


def _track_loop(a, src, session, w, bar, tracks, valid_count, state: list) -> None:
    """Track and write frame by frame; state = [frames done, (last image, result)] so that an
    interrupted loop still tells how far it got."""
    done = 0
    for fr in prefetch(src):
        if fr.index < a.start:
            continue
        # videos have no camera counter: their index is the frame number (--start kept)
        r = session.process(fr.image, counter=fr.index if fr.counter is None else fr.counter)
        if done == 0 and session.tracker.init_failures:
            print(
                "track: warning: not found in the first frame (tracked as lost): "
                + "; ".join(session.tracker.init_failures),
                file=sys.stderr,
            )
        w.write(r)
        valid_count += r.valid
        if a.preview:
            for i, n in enumerate(r.names):
                if r.valid[i]:
                    tracks[n].append((float(r.x_px[i]), float(r.y_px[i])))
            state[1] = (fr.image, r)
        done += 1
        state[0] = done
        bar.update(1)
        if a.frames and done >= a.frames:
            break


def run(a: argparse.Namespace) -> int:
    if a.start < 0 or (a.frames is not None and a.frames < 1):
        raise TrackingError(f"--start={a.start} must be >= 0 and --frames={a.frames} >= 1")
    if a.list_blobs:
        return _list_blobs(a)
    if not a.output:
        raise TrackingError("-o/--output tracks.csv is required")
    cfg = _config(a)
    if cfg.fps is None:
        raise TrackingError(
            "the true frame rate is unknown: give --fps (e.g. --fps 900) or fps: in the config"
        )
    src = open_source(a.source, mono=True)
    if src.container_fps and abs(src.container_fps - cfg.fps) > 0.01 * cfg.fps:
        print(
            f"track: note: the container says {src.container_fps:g} fps; using --fps {cfg.fps:g}",
            file=sys.stderr,
        )
    out = Path(a.output)
    leaves = Path(a.leaves) if a.leaves else out.with_name(out.stem + "_leaves.csv")
    # CsvWriter writes atomically: an interrupted run's rows are kept as <name>.partial (plain
    # CSV for any reader, a name that says what it is), a complete run renames to <name>
    part_out, part_leaves = partial_name(out), partial_name(leaves)
    session = TrackingSession(cfg)
    n_total = len(src) - a.start if len(src) else None
    if n_total is not None and a.frames:
        n_total = min(n_total, a.frames)
    tracks: dict[str, list[tuple[float, float]]] = {n: [] for n in cfg.names}
    valid_count = np.zeros(len(cfg.names), int)
    state: list = [0, None]
    t0 = time.perf_counter()
    try:
        with (
            CsvWriter(out, leaves) as w,
            tqdm(total=n_total, unit="frame", disable=a.quiet, file=sys.stderr) as bar,
        ):
            _track_loop(a, src, session, w, bar, tracks, valid_count, state)
    except (KeyboardInterrupt, Stopped, TrackingError) as e:
        _quiet_signals()
        done = state[0]
        if not done:
            for p in (part_out, part_leaves):
                p.unlink(missing_ok=True)
            if isinstance(e, TrackingError):
                raise
            print(
                f"track: stopped ({_why(e)}) before the first frame; nothing written",
                file=sys.stderr,
            )
            return 130
        of = f" of {n_total}" if n_total else ""
        print(
            f"track: stopped at frame {done}{of} ({_why(e)}); partial output in {part_out} "
            f"and {part_leaves}",
            file=sys.stderr,
        )
        return 2 if isinstance(e, TrackingError) else 130
    done, last = state
    dt = time.perf_counter() - t0
    if done == 0:
        raise TrackingError(f"source {a.source}: no frames at or after --start={a.start}")
    if a.preview and last is not None:
        img, r = last
        radius = max(m.radius_px for m in cfg.markers)
        pic = _preview(
            to_gray(img),
            r,
            tracks,
            radius,
            f"{Path(a.source).name}: {done} frames at {cfg.fps:g} fps",
        )
        with atomic_path(a.preview) as tmp:
            if not cv2.imwrite(str(tmp), pic):
                raise TrackingError(f"--preview {a.preview}: cannot write the PNG")
    frac = ", ".join(f"{n} {c / done:.1%}" for n, c in zip(cfg.names, valid_count))
    print(
        f"track: {done} frames in {dt:.1f} s ({done / dt:.0f} fps incl. decoding, "
        f"{done / dt / cfg.fps:.2f}x real time at {cfg.fps:g} fps); "
        f"dropped frames {session.dropped.total}; valid: {frac}; wrote {out} and {leaves}",
        file=sys.stderr,
    )
    return 0


@cli_errors("track")
def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    saved = {}
    if threading.current_thread() is threading.main_thread():

        def on_term(signum, frame):
            raise Stopped(signal.Signals(signum).name)

        saved = {
            signal.SIGTERM: signal.signal(signal.SIGTERM, on_term),
            signal.SIGINT: signal.signal(signal.SIGINT, signal.default_int_handler),
        }
    try:
        return run(a)
    except TrackingError as e:
        print(f"track: error: {e}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Stopped) as e:  # before the run's loop (opening the source)
        print(
            f"track: stopped ({getattr(e, 'signal', 'SIGINT')}); nothing written", file=sys.stderr
        )
        return 130
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
