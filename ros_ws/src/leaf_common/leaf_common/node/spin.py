"""The executor a node runs and one turn of ``run_node``'s loop.

``events`` (the default, every node's ``executor`` parameter): rclpy's experimental
EventsExecutor, ~4x less CPU per message than the SingleThreadedExecutor
(``bench/e2e_parts.py`` measures the ratio in one process). What it does in rclpy 7.1 (Jazzy),
checked for this suite (tests/ros/leaf_common/test_node_layer.py and each node's ROS tests):
timers (when driven by spin_once or spin_until_future_complete: its ``spin()`` neither runs
timers nor returns on a signal), services incl. the parameter services (``ros2 param``),
service clients, QoS event callbacks, subscriptions created and destroyed while it runs,
signals (ours, between turns). What it does not:

* a subscription callback taking the message info (``def cb(msg, info)``): the executor
  hands it the message alone (``SystemError: null argument to internal routine``). The
  recorder and compare_node need the info and declare single_threaded; any other node
  that has such a subscription under events ends with one line saying so;
* guard conditions: ``RuntimeError: Guard conditions not supported``;
* callback groups are ignored (it runs one callback at a time, as single_threaded);
* an exception out of a callback is logged by the executor as FATAL plus a WARN with the
  raising lines before it reaches the caller -- for a ``raise SystemExit(0)`` that ends an
  offline run too. ``Turn`` therefore guards the node's timer and subscription callbacks: the
  exception is kept, the turn ends at once, and ``run_node`` raises it as with
  single_threaded (one line for a refused value, exit code, a traceback only for a bug).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from leaf_common.errors import CommonError
from leaf_common.node.spec import EXECUTORS, LAYER

SPIN_PERIOD_S = 0.1  # how soon a signal is acted on while the executor waits


def make_executor(kind: str, context):
    if kind == "events":
        from rclpy.experimental.events_executor import EventsExecutor

        return EventsExecutor(context=context)
    if kind == "single_threaded":
        return SingleThreadedExecutor(context=context)
    raise CommonError(f"executor={kind!r} is not one of {', '.join(EXECUTORS)}")


def executor_kind(node: Node, executor: str | Callable[[Node], str] | None) -> str:
    """The executor a node runs: ``run_node``'s argument if given, else the node's
    ``executor`` parameter (every parameter table has it, default events), else events."""
    if executor is not None:
        return executor(node) if callable(executor) else executor
    if node.has_parameter("executor"):
        return node.get_parameter("executor").value
    return LAYER["executor"].default


class Turn:
    """``turn()``: serve the node for at most SPIN_PERIOD_S, then return (the caller looks at
    its stop flag); an exception of a callback is raised from here."""

    def __init__(self, ex, node: Node) -> None:
        self.ex, self.node = ex, node
        self.events = not isinstance(ex, SingleThreadedExecutor)
        self.pending: BaseException | None = None
        self.guarding = True
        self._done = Future()

    def __call__(self) -> None:
        if not self.events:
            self.ex.spin_once(timeout_sec=SPIN_PERIOD_S)
            return
        self._guard_new()
        # spin_once of the EventsExecutor returns after every callback (a Python round trip
        # per message); spin_until_future_complete serves every ready callback and timer for
        # the whole period (~15-20 % less CPU per message here) or until a guard ends it.
        self.ex.spin_until_future_complete(self._done, timeout_sec=SPIN_PERIOD_S)
        if self.pending is not None:
            exc, self.pending = self.pending, None
            raise exc

    def stop_guarding(self) -> None:
        """From the shutdown on, callbacks raise as they are (the loop is over)."""
        self.guarding = False

    def _guard_new(self) -> None:
        # every turn: entities created since the last one (a topic found, a re-created timer)
        for timer, entities in ((True, self.node.timers), (False, self.node.subscriptions)):
            for entity in entities:
                if getattr(entity.callback, "_leaf_turn", None) is self:
                    continue
                if not timer and _takes_message_info(entity):
                    # the executor would hand it the message alone (SystemError): say so
                    raise CommonError(
                        f"executor=events cannot serve the subscription to "
                        f"{entity.topic_name}: its callback takes the message info, which "
                        "rclpy 7.1's EventsExecutor does not pass; run the node with "
                        "-p executor:=single_threaded"
                    )
                entity.callback = self._guarded(entity.callback, timer)

    def _guarded(self, cb: Callable, timer: bool) -> Callable:
        def call(*args):
            if self.pending is not None:  # the node is ending: nothing else runs
                return None
            try:
                return cb(*args)
            except BaseException as exc:  # noqa: BLE001 - raised again by the turn
                if not self.guarding:
                    raise
                self.pending = exc
                if not self._done.done():
                    self._done.set_result(None)  # ends this turn after this callback
                return None

        if timer and not _takes_an_argument(cb):
            # the EventsExecutor passes a TimerInfo to a timer callback with a parameter
            def call_timer():
                return call()

            call_timer._leaf_turn = self  # type: ignore[attr-defined]
            return call_timer
        call._leaf_turn = self  # type: ignore[attr-defined]
        return call


def _takes_message_info(sub) -> bool:
    kind = getattr(sub, "_callback_type", None)  # rclpy's, from the callback's signature
    return getattr(kind, "name", "") == "WithMessageInfo"


def _takes_an_argument(cb: Callable) -> bool:
    try:
        return len(inspect.signature(cb).parameters) > 0
    except (TypeError, ValueError):
        return False
