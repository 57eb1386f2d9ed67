"""`synth_video`: writes a synthetic recording of the flapping leaf pair (leaf_scene markers,
noise, blur) as a video or an image folder, plus the matching markers.yaml and the ground truth,
to try `track` / `tracker_node` / `camera_node` without a lab recording.

    synth_video out_dir --frames 900 --fps 900 [--format raw|avi|tif|png] [--size 640x480]

raw = uncompressed 8-bit mono AVI (Y800), what high-speed camera software exports and what
`track` reads fastest; avi = MJPG (lossy, small); tif (uncompressed) / png = numbered folder.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import cv2
import numpy as np
import yaml

from .errors import TrackingError
from .synthetic import leaf_scene, render_markers


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="synth_video",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("out_dir")
    ap.add_argument("--frames", type=int, default=900)
    ap.add_argument("--fps", type=float, default=900.0, help="true frame rate of the scene")
    ap.add_argument(
        "--format",
        choices=("raw", "avi", "tif", "png"),
        default="avi",
        help="raw = uncompressed mono AVI, avi = MJPG video (lossy), tif/png = "
        "numbered image folder",
    )
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT [px]")
    ap.add_argument("--noise", type=float, default=4.0, help="noise std [grey levels]")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
        if not (160 <= w <= 8192 and 120 <= h <= 8192) or a.frames < 1 or a.fps <= 0:
            raise ValueError
    except ValueError:
        print(
            f"synth_video: error: --size {a.size!r} must be WxH within 160x120..8192x8192, "
            f"--frames >= 1, --fps > 0",
            file=sys.stderr,
        )
        return 2
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scale = w / 640.0
    origin = (150.0 * scale, h / 2.0)
    rng = np.random.default_rng(a.seed)
    writer = None
    if a.format in ("avi", "raw"):
        # the container says 30 fps, as many high-speed exports do: the true rate is --fps
        fourcc = cv2.VideoWriter_fourcc(*("MJPG" if a.format == "avi" else "Y800"))
        writer = cv2.VideoWriter(
            str(out / "leaves.avi"), cv2.CAP_FFMPEG, fourcc, 30, (w, h), isColor=False
        )
        if not writer.isOpened():
            print(f"synth_video: error: OpenCV cannot write {a.format} AVI here", file=sys.stderr)
            return 2
    else:
        (out / "frames").mkdir(exist_ok=True)
    params = [cv2.IMWRITE_TIFF_COMPRESSION, 1] if a.format == "tif" else []
    try:
        with open(out / "truth.csv", "w", newline="") as f:
            tw = csv.writer(f)
            tw.writerow(("frame", "marker", "x_px", "y_px"))
            for k in range(a.frames):
                t = leaf_scene(
                    k / a.fps,
                    origin_px=origin,
                    length_px=200.0 * scale,
                    pivot_gap_px=30.0 * scale,
                    min_gap_px=10.0 * scale,
                )
                img = render_markers((h, w), t, 4.0 * scale, "dark", a.noise, 1.0, 1.0, rng)
                if writer is not None:
                    writer.write(img)
                else:
                    cv2.imwrite(str(out / "frames" / f"frame_{k:06d}.{a.format}"), img, params)
                tw.writerows((k, n, f"{x:.4f}", f"{y:.4f}") for n, (x, y) in t.items())
                if k == 0:
                    first = t
    except TrackingError as e:
        print(f"synth_video: error: {e}", file=sys.stderr)
        return 2
    finally:
        if writer is not None:
            writer.release()
    cfg = {
        "fps": a.fps,
        "defaults": {"radius_px": round(4.0 * scale, 2), "polarity": "dark"},
        "markers": {n: [round(x, 1), round(y, 1)] for n, (x, y) in first.items()},
        "calibration": {
            "mm_per_px": round(0.1 / scale, 4),
            "origin_px": [origin[0], origin[1]],
            "axis_angle_deg": 0.0,
        },
    }
    (out / "markers.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    src = out / ("leaves.avi" if writer is not None else "frames")
    print(f"wrote {src}, {out / 'markers.yaml'} and {out / 'truth.csv'} ({a.frames} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
