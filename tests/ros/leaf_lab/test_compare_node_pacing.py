"""compare_node in process with windows injected to cost 0.2 s each (its compute clock advanced,
no real waiting) at rate_hz 20: it leaves ticks out so that windows take at most half its time,
and says so on /diagnostics and in the summary figures. No timing assertions: ticks counted."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "unit" / "leaf_lab" / "compare"))
from synth import fill  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def compare(domain_id):
    import rclpy

    rclpy.init(args=["--ros-args", "-p", "rate_hz:=20.0"], domain_id=domain_id)
    from leaf_lab.compare_node import CompareNode

    node = CompareNode()
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def test_expensive_windows_are_spaced_out(compare, monkeypatch):
    import leaf_lab.compare_node as cn

    clock = [100.0]
    monkeypatch.setattr(cn.time, "perf_counter", lambda: clock[0])
    real = cn.compute_window

    def slow(*a, **kw):
        clock[0] += 0.2  # a window costing 4x the 50 ms tick period
        return real(*a, **kw)

    monkeypatch.setattr(cn, "compute_window", slow)
    diag = {}
    compare._diag.publish = lambda level, text, values, **kw: diag.update(values, level=level)
    for k in range(40):  # 2 s of ticks, 50 ms of new samples before each
        t = np.arange(k * 0.05, (k + 1) * 0.05, 1 / 500)
        fill(compare.data, "model", t)
        fill(compare.data, "measured", t[::5])
        compare._tick()
        clock[0] += 0.05
    # a 0.2 s window, then none for another 0.2 s (share 0.5): 1 of every 5 ticks computed
    assert len(compare.windows) == pytest.approx(40 / 5, abs=1)
    # each window is followed by 3-4 ticks left out (the first ticks have no window yet)
    assert 3 * (len(compare.windows) - 1) <= compare.skipped_ticks <= 4 * len(compare.windows)
    assert diag["skipped_ticks"] == compare.skipped_ticks
    live = compare.live_figures()
    assert live["skipped_ticks"] == compare.skipped_ticks and live["windows"] == len(
        compare.windows
    )
