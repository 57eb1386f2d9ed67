"""Every tool that writes files: an unwritable output is one line on stderr and exit code 2
(it used to be a traceback), and nothing that looks complete is left by a failed write."""

from __future__ import annotations

import cv2
import numpy as np


def _one_line_exit_2(code, capsys, prog, path):
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: ") and path in lines[0], err
    assert "Traceback" not in err


def test_sweep_refuses_an_unwritable_folder_before_running(capsys):
    from leaf_sim.sweep_cli import main

    code = main(
        [
            "--u",
            "6",
            "--mu",
            "1",
            "--kappa",
            "1",
            "--duration",
            "0.1",
            "-o",
            "/proc/forbidden",
            "--no-progress",
        ]
    )
    _one_line_exit_2(code, capsys, "sweep", "/proc/forbidden")


def test_drop_test_unwritable_folder(capsys):
    from leaf_sim.drop_cli import main

    code = main(["--leaf", "artificial", "--duration", "0.1", "-o", "/proc/forbidden"])
    _one_line_exit_2(code, capsys, "drop_test", "/proc/forbidden")


def test_track_unwritable_csv_keeps_nothing(tmp_path, capsys):
    from leaf_tracking.track_cli import main

    frames = tmp_path / "frames"
    frames.mkdir()
    rng = np.random.default_rng(1)
    for k in range(3):  # a dark marker on a bright, slightly noisy scene
        img = (200 + rng.normal(0, 2, (60, 80))).astype(np.uint8)
        cv2.circle(img, (20 + k, 30), 4, 30, -1)
        cv2.imwrite(str(frames / f"f_{k:04d}.png"), img)
    code = main(
        [
            str(frames),
            "--fps",
            "900",
            "--marker",
            "natural_tip=20,30",
            "--quiet",
            "-o",
            "/nonexistent/x.csv",
        ]
    )
    _one_line_exit_2(code, capsys, "track", "/nonexistent/x.csv")
    out = tmp_path / "t.csv"
    assert (
        main(
            [
                str(frames),
                "--fps",
                "900",
                "--marker",
                "natural_tip=20,30",
                "--quiet",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.exists() and (tmp_path / "t_leaves.csv").exists()
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name or p.suffix == ".partial"]
