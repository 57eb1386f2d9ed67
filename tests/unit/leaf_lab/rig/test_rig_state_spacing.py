"""The camera says when the world's states are too sparse for its fps (rig/state_spacing.py),
fed the frames its own selection rule picks (first grid state at or after each frame time)."""

import math

import pytest

from leaf_lab.rig.state_spacing import StateSpacing


def _frames(state_hz: float, fps: float, seconds: float = 1.0, pause_at: float | None = None):
    """Stamps of the states the camera turns into frames (virtual_camera_node's rule)."""
    step, period = round(1e9 / state_hz), round(1e9 / fps)
    out, next_t = [], -math.inf
    for k in range(int(seconds * state_hz)):
        t = k * step
        if pause_at is not None and pause_at * 1e9 <= t < (pause_at + 0.3) * 1e9:
            continue  # the world paused (a stalled sim): no states
        if t < next_t:
            continue
        next_t = t + period if t - next_t > period else next_t + period
        out.append(t)
    return out, period


@pytest.mark.parametrize(
    "state_hz, fps",
    [(500, 100), (500, 250), (500, 300), (500, 70), (100, 100), (250, 250), (500, 500)],
)
def test_states_dense_enough_say_nothing(state_hz, fps):
    frames, period = _frames(state_hz, fps, pause_at=0.5)
    w = StateSpacing()
    assert [m for t in frames if (m := w.frame(t, period))] == []


@pytest.mark.parametrize("state_hz, fps", [(100, 250), (500, 900), (100, 300)])
def test_too_sparse_states_are_reported_once(state_hz, fps):
    frames, period = _frames(state_hz, fps)
    w = StateSpacing()
    said = [m for t in frames if (m := w.frame(t, period))]
    assert len(said) == 1
    assert f"~{state_hz:.0f} frames/s instead of {1e9 / period:.0f}" in said[0]
    assert "state_rate_hz" in said[0]


def test_reported_again_after_recovering():
    w = StateSpacing()
    sparse, period = _frames(100, 250)
    dense, _ = _frames(500, 250)
    t_end = sparse[-1] + 10**9
    said = [m for t in sparse if (m := w.frame(t, period))]
    said += [m for t in dense if (m := w.frame(t + t_end, period))]
    said += [m for t in sparse if (m := w.frame(t + 2 * t_end, period))]
    assert len(said) == 2
