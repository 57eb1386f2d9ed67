"""The rate statistics and the text of `ros2 topic hz`."""

import pytest

from leafwind_ros2.topic_hz import format_stats, rate_stats


def test_rate_stats_and_format():
    stats = rate_stats([0.1, 0.3])
    assert stats[0] == pytest.approx(5.0)  # 1 / mean(0.2 s); exact up to float rounding
    assert stats[1:4] == pytest.approx((0.1, 0.3, 0.1))
    assert stats[4] == 3
    assert format_stats(stats) == (
        "average rate: 5.000\n\tmin: 0.100s max: 0.300s std dev: 0.10000s window: 3"
    )
