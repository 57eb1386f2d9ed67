"""One tracking run: tracker + calibration + leaf kinematics + dropped-frame detection, frame by
frame. What the CLI and the node both drive."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import TrackerConfig
from .frames import DroppedFrameDetector
from .kinematics import LeafKinematics, LeafPose
from .tracker import MarkerTracker


@dataclass
class FrameResult:
    frame_index: int
    t_s: float
    dropped_before: int
    names: tuple[str, ...]
    x_px: np.ndarray
    y_px: np.ndarray
    x_mm: np.ndarray
    y_mm: np.ndarray
    quality: np.ndarray
    valid: np.ndarray
    leaves: dict[str, LeafPose]
    separation_m: float
    separation_valid: bool


class TrackingSession:
    """process(frame, ...) -> FrameResult. t_s defaults to frame_index / fps (true rate)."""

    def __init__(self, config: TrackerConfig, fps: float | None = None) -> None:
        self.config = config
        self.fps = fps if fps is not None else config.fps
        self.tracker = MarkerTracker(config)
        self.kin = LeafKinematics(config.names, config.calibration)
        self.dropped = DroppedFrameDetector(self.fps)
        self._index = -1

    def process(
        self, frame: np.ndarray, counter: int | None = None, t_s: float | None = None
    ) -> FrameResult:
        dropped = self.dropped.update(counter, t_s)
        self._index += 1 + dropped
        if t_s is None:
            t_s = self._index / self.fps if self.fps else float("nan")
        m = self.tracker.step(frame, gap=1 + dropped)
        xm, ym = self.config.calibration.to_mm(m.x_px, m.y_px)
        poses, sep, sep_ok = self.kin.compute(m.x_px, m.y_px, m.valid, (xm, ym))
        return FrameResult(
            self._index if counter is None else int(counter),
            float(t_s),
            dropped,
            self.config.names,
            m.x_px,
            m.y_px,
            xm,
            ym,
            m.quality,
            m.valid,
            poses,
            sep,
            sep_ok,
        )
