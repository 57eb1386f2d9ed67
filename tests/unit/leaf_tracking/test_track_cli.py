"""The `track` CLI on recorded-style sources: a 16-bit TIFF folder with a missing file and a
video (FFV1, raw mono, MJPG); positions checked against the rendered ground truth (RMS <= 0.2 px,
issue 5)."""

import csv

import cv2
import numpy as np
import pytest
import yaml

from leaf_tracking.synthetic import leaf_scene
from leaf_tracking.synthetic import render_markers as render
from leaf_tracking.track_cli import main

FPS = 900.0
N = 60
MISSING = 20


def truth(k):
    return leaf_scene(k / FPS, origin_px=(60.0, 120.0), length_px=200.0)


def write_config(path, cal=True):
    t0 = truth(0)
    d = {
        "fps": FPS,
        "defaults": {"radius_px": 4.0, "polarity": "dark"},
        "markers": {n: [round(x), round(y)] for n, (x, y) in t0.items()},
    }
    if cal:
        d["calibration"] = {"mm_per_px": 0.1, "origin_px": [60.0, 120.0]}
    path.write_text(yaml.safe_dump(d))
    return path


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def tiff_folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("tif")
    rng = np.random.default_rng(4)
    for k in range(N):
        img = render((240, 320), truth(k), 4.0, "dark", 3.0, 1.0, 1.0, rng, dtype=np.uint16)
        if k != MISSING:  # a frame the camera dropped
            cv2.imwrite(str(d / f"shot_{1000 + k:06d}.tif"), img)
    return d


def test_tiff_folder_tracks_csv_and_leaves(tmp_path, tiff_folder, capsys):
    out = tmp_path / "tracks.csv"
    rc = main(
        [
            str(tiff_folder),
            "--config",
            str(write_config(tmp_path / "m.yaml")),
            "-o",
            str(out),
            "--preview",
            str(tmp_path / "p.png"),
            "--quiet",
        ]
    )
    assert rc == 0, capsys.readouterr().err
    rows = read(out)
    assert list(rows[0])[:6] == ["frame", "t_s", "marker", "x_px", "y_px", "valid"]
    assert {"x_mm", "y_mm", "quality"} <= set(rows[0])
    assert len(rows) == 6 * (N - 1)
    err = []
    for r in rows:
        k = int(r["frame"]) - 1000
        assert float(r["t_s"]) == pytest.approx(k / FPS, abs=1e-6)
        assert r["valid"] == "1"
        tx, ty = truth(k)[r["marker"]]
        err.append((float(r["x_px"]) - tx, float(r["y_px"]) - ty))
        assert float(r["x_mm"]) == pytest.approx((float(r["x_px"]) - 60.0) * 0.1, abs=1e-3)
    assert np.sqrt(np.mean(np.sum(np.square(err), axis=1))) <= 0.2
    after = [r for r in rows if int(r["frame"]) == 1000 + MISSING + 1]
    assert all(r["dropped_before"] == "1" for r in after)
    leaves = read(tmp_path / "tracks_leaves.csv")
    assert len(leaves) == N - 1
    first = leaves[0]
    t = truth(0)
    (bx, by), (tx, ty) = t["natural_base"], t["natural_tip"]
    assert float(first["natural_lamina_angle_rad"]) == pytest.approx(
        np.arctan2(-(ty - by), tx - bx), abs=2e-3
    )  # 0.2 px over 160 px ~ 1.3 mrad
    assert first["separation_valid"] == "1" and float(first["separation_m"]) > 0
    png = cv2.imread(str(tmp_path / "p.png"))
    assert png is not None and png.ndim == 3 and min(png.shape[:2]) > 100
    assert "dropped frames 1" in capsys.readouterr().err


@pytest.mark.parametrize("fourcc", ["FFV1", "Y800", "MJPG"])  # FFmpeg decode, raw packets,
def test_video_file(tmp_path, fourcc):  # OpenCV JPEG threads
    video = tmp_path / "v.avi"
    w = cv2.VideoWriter(
        str(video), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), 30, (320, 240), isColor=False
    )
    assert w.isOpened(), f"opencv-python-headless writes {fourcc} AVI"
    rng = np.random.default_rng(8)
    for k in range(40):
        w.write(render((240, 320), truth(k), 4.0, "dark", 3.0, 1.0, 1.0, rng))
    w.release()
    out = tmp_path / "t.csv"
    assert (
        main(
            [
                str(video),
                "--fps",
                "900",
                "--config",
                str(write_config(tmp_path / "m.yaml", cal=False)),
                "-o",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                str(video),
                "--fps",
                "900",
                "--config",
                str(tmp_path / "m.yaml"),
                "--start",
                "30",
                "-o",
                str(tmp_path / "s.csv"),
                "--quiet",
            ]
        )
        == 0
    )
    late = read(tmp_path / "s.csv")
    assert late[0]["frame"] == "30" and len(late) == 6 * 10 and late[-1]["valid"] == "1"
    rows = read(out)
    assert len(rows) == 6 * 40 and all(r["valid"] == "1" for r in rows)
    assert all(r["x_mm"] == "nan" for r in rows)  # no calibration -> no mm
    err = [
        np.hypot(
            float(r["x_px"]) - truth(int(r["frame"]))[r["marker"]][0],
            float(r["y_px"]) - truth(int(r["frame"]))[r["marker"]][1],
        )
        for r in rows
    ]
    assert np.sqrt(np.mean(np.square(err))) <= 0.2


def test_marker_args_and_errors(tmp_path, tiff_folder, capsys):
    t0 = truth(0)
    args = [
        str(tiff_folder),
        "--fps",
        "900",
        "-o",
        str(tmp_path / "t.csv"),
        "--quiet",
        "--frames",
        "5",
    ]
    for n in ("natural_tip", "artificial_tip"):
        args += ["--marker", f"{n}={t0[n][0]:.1f},{t0[n][1]:.1f}"]
    assert main(args + ["--start", "3"]) == 0
    rows = read(tmp_path / "t.csv")
    assert len(rows) == 10 and rows[0]["frame"] == "1003" and rows[0]["t_s"] == "0.000000"
    assert main([str(tiff_folder), "-o", str(tmp_path / "t.csv")]) == 2
    assert "give --config markers.yaml or --marker" in capsys.readouterr().err
    assert (
        main(
            [
                str(tmp_path / "nothing.avi"),
                "--marker",
                "a=1,2",
                "--fps",
                "900",
                "-o",
                str(tmp_path / "t.csv"),
            ]
        )
        == 2
    )
    assert "neither a video file nor an image folder" in capsys.readouterr().err
    assert main([str(tiff_folder), "--list-blobs"]) == 0
    assert "6 dark blobs" in capsys.readouterr().out


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupted_run_says_so_and_keeps_a_partial_file(
    tmp_path, tiff_folder, capsys, monkeypatch, sig
):
    """Ctrl-C / SIGTERM at the 10th frame: one line, no traceback, the rows so far in files
    whose name says partial (plain CSV), no tracks.csv claiming to be complete."""
    import os
    import signal

    from leaf_tracking.session import TrackingSession

    real = TrackingSession.process
    calls = []

    def process(self, *a, **kw):
        calls.append(1)
        if len(calls) == 10:
            os.kill(os.getpid(), getattr(signal, sig))
        return real(self, *a, **kw)

    monkeypatch.setattr(TrackingSession, "process", process)
    out = tmp_path / "tracks.csv"
    before = signal.getsignal(signal.SIGTERM)
    rc = main(
        [
            str(tiff_folder),
            "--config",
            str(write_config(tmp_path / "m.yaml")),
            "-o",
            str(out),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 130
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    part = tmp_path / "tracks.csv.partial"
    assert f"stopped at frame 9 of {N - 1} ({sig}); partial output in {part}" in lines[0]
    assert not out.exists() and not (tmp_path / "tracks_leaves.csv").exists()
    rows = read(part)
    assert len(rows) == 6 * 9 and {r["frame"] for r in rows} == {str(1000 + k) for k in range(9)}
    assert len(read(tmp_path / "tracks_leaves.csv.partial")) == 9
    assert signal.getsignal(signal.SIGTERM) == before  # handlers restored
    # a complete run afterwards writes the real names
    monkeypatch.setattr(TrackingSession, "process", real)
    assert (
        main([str(tiff_folder), "--config", str(tmp_path / "m.yaml"), "-o", str(out), "--quiet"])
        == 0
    )
    assert out.exists() and len(read(out)) == 6 * (N - 1)
