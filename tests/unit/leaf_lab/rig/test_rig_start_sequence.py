"""The virtual rig's start-up sequence (reset, config from s0, wait, reset, run)."""

from leaf_lab.rig.start_sequence import RUN, StartSequence


def test_disabled_sequence_publishes_everything():
    s = StartSequence(enabled=False)
    assert s.on_state(12.3, lambda: False) == (False, False, True)


def test_sequence_order():
    s = StartSequence(enabled=True)
    sub = {"now": False}
    ask = lambda: sub["now"]  # noqa: E731
    assert s.on_state(7.0, ask) == (True, False, False)  # first state: reset
    assert s.on_state(7.002, ask) == (False, False, False)  # still in flight before the reset
    assert s.on_state(0.0, ask) == (False, True, False)  # s0: write the tracker config
    assert s.on_state(0.5, ask) == (False, False, False)  # nobody subscribed yet
    sub["now"] = True
    assert s.on_state(0.6, ask) == (True, False, False)  # tracker subscribed: reset again
    assert s.on_state(0.602, ask) == (False, False, False)
    assert s.on_state(0.0, ask) == (False, False, True)  # s0 again: publish from here on
    assert s.phase == RUN and s.reset_requests == 2
    assert s.on_state(0.004, ask) == (False, False, True)


def test_a_slow_tracker_does_not_let_the_world_run_out():
    """While nobody has subscribed the world is reset again each time its model time passes
    REARM_S (once per reset, not per state in flight), so a world with a duration cannot end
    before the run begins."""
    from leaf_lab.rig.start_sequence import AWAIT_SUBSCRIBER, REARM_S

    s = StartSequence(enabled=True)
    ask = lambda: False  # noqa: E731
    s.on_state(5.0, ask)
    s.on_state(0.0, ask)  # s0, config written
    assert s.phase == AWAIT_SUBSCRIBER
    assert s.on_state(REARM_S - 0.01, ask) == (False, False, False)
    assert s.on_state(REARM_S + 0.01, ask) == (True, False, False)  # re-arm
    assert s.on_state(REARM_S + 0.02, ask) == (False, False, False)  # in flight: no 2nd reset
    # restarted from s0 (its first states lost from a full queue: seen at load 20), waiting
    assert s.on_state(0.3, ask) == (False, False, False)
    assert s.on_state(REARM_S + 0.01, ask) == (True, False, False)  # and again
    assert s.phase == AWAIT_SUBSCRIBER and s.reset_requests == 3
