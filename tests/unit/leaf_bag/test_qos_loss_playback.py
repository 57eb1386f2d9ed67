"""QoS conversion and adaptation, loss accounting by sequence numbers, the playback clock."""

from __future__ import annotations

import math

import pytest

from leaf_bag import qos
from leaf_bag.errors import BagError
from leaf_bag.loss import TopicLoss, from_custom_data, to_custom_data
from leaf_bag.playback import LatenessStats, PlaybackClock

V8 = (
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: "
    "9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: "
    "854775807\n  avoid_ros_namespace_conventions: false"
)


def test_integer_enums_of_old_bags():
    (p,) = qos.parse_profiles(V8)
    assert (p["history"], p["reliability"], p["durability"], p["liveliness"]) == (
        "unknown",
        "reliable",
        "volatile",
        "automatic",
    )
    assert p["deadline"] == qos.INFINITE
    assert qos.parse_profiles(qos.dump_profiles([p])) == [p]
    with pytest.raises(BagError, match="reliability=7"):
        qos.parse_profiles("- reliability: 7")


def test_adapt_request_reliable_only_if_all_are():
    rel = qos.normalize({"reliability": "reliable", "durability": "transient_local"})
    be = qos.normalize({"reliability": "best_effort", "durability": "volatile"})
    assert qos.adapt_request([rel, rel], 100)["reliability"] == "reliable"
    assert qos.adapt_request([rel, rel], 100)["durability"] == "transient_local"
    mixed = qos.adapt_request([rel, be], 100)
    assert (mixed["reliability"], mixed["durability"], mixed["depth"]) == (
        "best_effort",
        "volatile",
        100,
    )


def test_adapt_offer_uses_recorded_profile_when_all_equal():
    tl = qos.normalize(
        {
            "history": "unknown",
            "depth": 0,
            "reliability": "reliable",
            "durability": "transient_local",
        }
    )
    out = qos.adapt_offer([tl, dict(tl, depth=3)])
    assert (out["history"], out["depth"], out["durability"]) == (
        "keep_last",
        10,
        "transient_local",
    )
    be = dict(tl, reliability="best_effort")
    assert qos.adapt_offer([tl, be]) == qos.default_profile()
    assert qos.adapt_offer([]) == qos.default_profile()


def test_sequence_gaps_single_publisher():
    t = TopicLoss()
    for s in [1, 2, 3, 7, 8, 10]:
        t.observe(s, publishers=1)
    assert (t.received, t.sequence_gaps) == (6, 3 + 1)
    t.restart()  # after a pause: what was skipped is not a loss
    t.observe(50)
    assert t.sequence_gaps == 4


def test_sequence_gaps_two_publishers_interleaved():
    t = TopicLoss()
    a = [1, 2, 3, 5, 6]  # lost 4
    b = [1, 2, 4, 5, 6, 7]  # lost 3
    for i in range(7):
        for seq in (a, b):
            if i < len(seq):
                t.observe(seq[i], publishers=2)
    assert t.sequence_gaps == 2 and t.received == 11
    text = to_custom_data({"/x": t})
    assert from_custom_data({"leaf_lab.loss": text}) == {
        "/x": {"received": 11, "sequence_gaps": 2, "middleware_lost": 0}
    }


def test_no_sequence_numbers_counts_nothing():
    t = TopicLoss()
    for _ in range(5):
        t.observe(0)
    assert (t.received, t.sequence_gaps) == (5, 0)


class FakeTime:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_playback_clock_rate_pause_continuity():
    now = FakeTime()
    c = PlaybackClock(rate=0.5, now=now)
    c.start(1_000_000_000)
    now.t += 2.0
    assert c.bag_now() == 2_000_000_000  # 2 s wall at rate 0.5 = 1 s of bag
    assert c.wall_until(3_000_000_000) == pytest.approx(2.0)
    c.pause()
    now.t += 10.0
    assert c.bag_now() == 2_000_000_000 and math.isinf(c.wall_until(3_000_000_000))
    c.resume()
    c.set_rate(2.0)
    now.t += 0.25
    assert c.bag_now() == 2_500_000_000
    with pytest.raises(BagError, match="rate 0"):
        c.set_rate(0)


def test_lateness_stats():
    s = LatenessStats()
    for ms in range(100):
        s.add(ms / 1000)
    s.add(-0.5)  # early counts as on time
    d = s.summary()
    assert d["count"] == 101 and d["max_ms"] == pytest.approx(99)
    assert d["p99_ms"] == pytest.approx(98)
