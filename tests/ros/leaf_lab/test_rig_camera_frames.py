"""The virtual camera's frame-time selection (virtual_camera_node's own code, no process) gets
the same frames from the world's states at state_rate_hz = fps (leaf_sim.state_rate) as from
every 500 Hz grid state: the rig's world sends the camera only what it renders."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

pytestmark = pytest.mark.ros
T0_NS = 1_765_000_000_123_456_789  # a wall-clock t0 that is not a multiple of any period


def _frames(fps: float, t_model_s: np.ndarray, said: list | None = None) -> list[int]:
    """Stamps [ns] of the frames VirtualCamera._on_camera_state renders from these states
    (its console warnings appended to `said`)."""
    from leaf_lab.rig.camera_render import LeafPose
    from leaf_lab.rig.start_sequence import StartSequence
    from leaf_lab.rig.state_cdr import CameraState
    from leaf_lab.rig.state_spacing import StateSpacing
    from leaf_lab.rig.virtual_camera_node import VirtualCamera

    out: list[int] = []
    cam = SimpleNamespace(
        p={"fps": fps},
        _ignore_before_ns=-math.inf,
        _next_t=-math.inf,
        sequence=StartSequence(enabled=False),
        _reset_clients=[],
        _subscribed=lambda: True,
        _calibration_written=True,
        _publish=lambda stamp_ns, angles: out.append(stamp_ns),
        _spacing=StateSpacing(),
        get_logger=lambda: SimpleNamespace(warning=(said if said is not None else []).append),
    )
    pose = LeafPose(-0.2, -0.3, (), ())
    for t in t_model_s:
        stamp = T0_NS + int(round(t * 1e9))  # as sim_node stamps (ros_convert.stamp)
        VirtualCamera._on_camera_state(cam, CameraState(stamp, float(t), pose, pose))
    return out


@pytest.mark.parametrize("fps", [100.0, 250.0, 300.0, 70.0, 500.0, 900.0])
def test_states_at_the_camera_fps_give_the_frames_of_every_grid_state(fps):
    from leaf_sim.state_rate import StatePicker

    grid = np.arange(2500) / 500.0  # 5 s of the 500 Hz world from its reset
    picker, sent = StatePicker(fps, 500.0), []
    for a in range(0, grid.size, 10):  # sim_node's 20 ms ticks
        rows = picker.rows(grid[a : a + 10])
        sent += list(grid[a : a + 10] if rows is None else grid[a : a + 10][rows])
    said: list[str] = []
    full = _frames(fps, grid, said)
    assert len(full) > 300
    assert _frames(fps, np.array(sent)) == full
    # above the world's 500 Hz grid: one frame per state, and the camera says so (once)
    assert len(said) == (1 if fps > 500 else 0), said
    if fps <= 500:  # nothing sent that is not rendered
        assert len(sent) == len(full)
