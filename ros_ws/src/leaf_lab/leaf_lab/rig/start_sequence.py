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
# While it waits for the subscribers, the camera resets the world again whenever the world's
# model time passes this: a world with duration_s counts from its last reset and, on a loaded
# machine (load average 20), ended its 12 s before the tracker had subscribed, so the run never
# began. The world restarts from the same s0, so the tracker config stays right.
REARM_S = 2.0

IDLE, AWAIT_S0, AWAIT_SUBSCRIBER, AWAIT_RESTART, RUN = (
    "idle",
    "await_s0",
    "await_subscriber",
    "await_restart",
    "run",
)


class StartSequence:
    def __init__(self, enabled: bool) -> None:
        self.phase = IDLE if enabled else RUN
        self.reset_requests = 0
        self._rearmed = False  # a re-arm reset was asked for and no fresh state seen since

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
            if t_model_s < REARM_S:
                # restarted (the t = 0 state itself may have been lost from a full queue)
                self._rearmed = False
            if subscribed():
                self.phase = AWAIT_RESTART
                return self._reset(), False, False
            if t_model_s > REARM_S and not self._rearmed:
                self._rearmed = True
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
