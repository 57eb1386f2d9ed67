"""Start-up of the virtual rig so that the tracker starts on frames it was configured for.

The tracker reads its initial marker pixels once, at start; the world keeps moving meanwhile. With
`reset_services` set, the virtual camera therefore (1) resets the world (and the model), (2)
writes the tracker config from the first state after that reset (the initial state s0), (3)
publishes nothing until the tracker subscribes, (4) resets again, so that the first published
frame shows s0 again, and world and model restart together (their stamps line up).
Pure logic (no rclpy): the node feeds states and subscriber flags, performs the resets it asks for.
"""

from __future__ import annotations

# A state with t_model_s at most this is "just after a reset" (sim_node publishes t = 0 first).
FRESH_S = 0.05

IDLE, AWAIT_S0, AWAIT_SUBSCRIBER, AWAIT_RESTART, RUN = (
    "idle", "await_s0", "await_subscriber", "await_restart", "run")


class StartSequence:
    def __init__(self, enabled: bool) -> None:
        self.phase = IDLE if enabled else RUN
        self.reset_requests = 0

    def on_state(self, t_model_s: float, subscribed) -> tuple[bool, bool, bool]:
        """(request a reset now, write the tracker config from this state, publish this state).

        `subscribed` is a callable (asked only while waiting: it queries the ROS graph)."""
        if self.phase == RUN:
            return False, False, True
        if self.phase == IDLE:
            self.phase = AWAIT_S0
            return self._reset(), False, False
        if self.phase == AWAIT_S0:
            if t_model_s <= FRESH_S:
                self.phase = AWAIT_SUBSCRIBER
                return False, True, False
            return False, False, False
        if self.phase == AWAIT_SUBSCRIBER:
            if subscribed():
                self.phase = AWAIT_RESTART
                return self._reset(), False, False
            return False, False, False
        # AWAIT_RESTART: skip the states still in flight from before the reset
        if t_model_s <= FRESH_S:
            self.phase = RUN
            return False, False, True
        return False, False, False

    def _reset(self) -> bool:
        self.reset_requests += 1
        return True
