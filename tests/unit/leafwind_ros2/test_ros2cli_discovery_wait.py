"""The graph verbs' wait for discovery, on a scripted graph with a fake clock (no ROS).

The scripts reproduce what a fresh participant saw on a loaded 2-core machine: participants
answering seconds apart with quiet gaps longer than any fixed spin, and endpoints discovered
before their participant's graph information (node names) arrives.
"""

import pytest

from leafwind_ros2 import graph
from leafwind_ros2.graph import GraphNode

UNKNOWN = "_NODE_NAME_UNKNOWN_"


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class Endpoint:
    def __init__(self, node_name):
        self.node_name = node_name


class ScriptedGraph:
    """Participant i answers at ``seen_at[i]``; its node's name is known from ``named_at[i]``."""

    def __init__(self, clock, seen_at, named_at):
        self.clock, self.seen_at, self.named_at = clock, seen_at, named_at

    def _answered(self):
        return [i for i, t in enumerate(self.seen_at) if self.clock.t >= t]

    def get_node_names_and_namespaces(self):
        return [(f"hb{i}", "/") for i in self._answered() if self.clock.t >= self.named_at[i]]

    def get_topic_names_and_types(self, no_demangle=False):
        return [("ros_discovery_info", ["x"]), ("rt/rosout", ["rcl_interfaces::msg::dds_::Log_"])]

    def get_publishers_info_by_topic(self, name, no_mangle=False):
        if name == "ros_discovery_info":
            return [Endpoint(UNKNOWN) for _ in self._answered()]
        return [
            Endpoint(f"hb{i}" if self.clock.t >= self.named_at[i] else UNKNOWN)
            for i in self._answered()
        ]

    def get_subscriptions_info_by_topic(self, name, no_mangle=False):
        return []


class Executor:
    def __init__(self, clock):
        self.clock = clock

    def spin_once(self, timeout_sec):
        self.clock.t += 0.05


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(graph.time, "monotonic", c)
    return c


def wait(clock, monkeypatch, seen_at, named_at, bound=10.0):
    monkeypatch.setattr(graph, "local_participant_ids", lambda domain: set(range(len(seen_at))))
    scripted = ScriptedGraph(clock, seen_at, named_at)
    g = GraphNode(scripted, Executor(clock))
    done = g.wait_for_discovery(bound)
    return done, clock.t, len(scripted.get_node_names_and_namespaces())


def test_waits_for_a_participant_that_answers_late(clock, monkeypatch):
    # ours at 0, two at 0.2 s, the last after a 2.3 s quiet gap (seen at load 11)
    done, t, nodes = wait(clock, monkeypatch, [0, 0.2, 0.2, 2.5], [0, 0.3, 0.3, 2.6])
    assert done and nodes == 4
    assert 2.6 + graph.QUIET_S <= t < 2.6 + graph.QUIET_S + 0.2


def test_waits_for_the_node_names_of_discovered_endpoints(clock, monkeypatch):
    # every participant answered at once, but one's graph information came 3 s later
    done, t, nodes = wait(clock, monkeypatch, [0, 0.1, 0.1], [0, 0.1, 3.1])
    assert done and nodes == 3
    assert t >= 3.1 + graph.QUIET_S


def test_an_idle_graph_returns_after_the_minimum(clock, monkeypatch):
    done, t, _ = wait(clock, monkeypatch, [0, 0], [0, 0])
    assert done
    assert t < graph.MIN_SPIN_S + graph.QUIET_S + 0.1


def test_the_bound_ends_the_wait_with_a_warning(clock, monkeypatch, capsys):
    done, t, nodes = wait(clock, monkeypatch, [0, 99.0], [0, 99.0], bound=3.0)
    assert not done and nodes == 1
    assert 3.0 <= t < 3.2
    err = capsys.readouterr().err
    assert err.startswith(
        "WARNING: discovery was still incomplete after 3 s (1 of 2 "
        "participants on this machine seen"
    )
