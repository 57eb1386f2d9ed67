"""The recorder's intake: one thread waiting on every recording subscription at once.

rclpy's SingleThreadedExecutor rebuilds a wait set of every entity of the node (each
subscription, its QoS event handlers, timers, services, guard conditions) in Python for every
wake-up and runs each callback as a task: ~250 us of CPU per message at the rig's mix
(bench/bags.py ``--intake``), of which recording the message is ~30 us. Here the recording
subscriptions are created in an ``IntakeGroup``, which the executor leaves out of its wait set,
and one thread waits on them, takes every ready message with its message info and serves their
QoS event handlers (message lost, incompatible QoS); the executor serves timers and services.
The event handlers cannot stay with the executor: with Fast DDS a subscription's data also
wakes a wait set that holds only its events, so the executor would still wake for (nearly)
every burst, find nothing to do, and rebuild its wait set (measured: ~190 us per message). The
thread reads them every ``EVENTS_S`` instead of waiting on them.

``coalesce_s`` (the recorder's: ``RECORDER_COALESCE_S``): after a wake-up the thread sleeps that
long before it takes, so that one turn takes what arrived meanwhile instead of one wake-up,
wait-set rebuild and rmw wait per burst (the rig's publishers send ~1100 messages/s in
~450 separate bursts: the sims' ticks, the tracker's two or three messages per frame, blocks,
diagnostics). The messages wait in their subscriptions' queues (depth 1000 for the recorder);
reception times come from the middleware, so the bag is unchanged. The turn after one that
found a backlog (a subscription drained ``DRAIN`` messages, or ``FLOOD_TURN`` taken in all)
does not sleep, nor does any while messages come at ``FLOOD_RATE`` or more (a flood). 0 (the
default, and compare_node's, whose inputs feed a live latency): no sleep.

Destroying a subscription is safe while the thread waits on it: the thread holds each handle
it waits on (rclpy then defers the destruction), and a subscription is removed from the
thread's list before it is destroyed (``remove``), under the same lock as the thread's
snapshot of the list.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from contextlib import ExitStack

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

DRAIN = 256  # messages taken from one subscription per wake-up at most: the others' turn
WAIT_NS = 200_000_000  # a stop request also wakes the wait (guard condition); this bounds it
RECORDER_COALESCE_S = 0.01  # the recorder's coalesce_s (module docstring)
# Above this rate (messages a second taken, over the last FLOOD_WINDOW_S) or after a turn that
# took FLOOD_TURN messages the load is a flood, not bursts: no coalescing sleep. A recorder
# that cannot keep up must not also sleep (under a 40 k msg/s flood the 10 ms sleeps cut it to
# 0.84-0.92 of a bare subscriber, bench/bags.py's ratio; without them 0.98-0.99). The rig's
# ~1100 messages/s coalesce.
FLOOD_TURN = 64
FLOOD_RATE = 5000.0
FLOOD_WINDOW_S = 0.25
EVENTS_S = 0.1  # how often the subscriptions' QoS events (lost counts, incompatible QoS) are read

# record(topic, data, info) for every message taken
Record = Callable[[str, bytes, dict], None]


class IntakeGroup(ReentrantCallbackGroup):
    """The recording subscriptions' group (and their QoS event handlers'): never served by the
    executor, the intake thread serves them."""

    def can_execute(self, entity) -> bool:
        return False


class _Held:
    """What the thread waits on until the subscription list changes."""

    def __init__(self, context, handles: list, by_pointer: dict, events: list) -> None:
        self.handles, self.by_pointer, self.events = handles, by_pointer, events
        self.wait_set = _rclpy.WaitSet(len(handles), 1, 0, 0, 0, 0, context.handle)
        self.event_set = _rclpy.WaitSet(0, 0, 0, 0, 0, len(events), context.handle)
        self.next_events = 0.0


class Intake:
    """The thread: ``add``/``remove`` subscriptions, ``start``, ``stop``. An exception out of
    ``record`` stops the thread and is kept in ``error`` for the node to raise."""

    def __init__(self, context, record: Record, coalesce_s: float = 0.0) -> None:
        self._context = context
        self._record = record
        self._coalesce_s = float(coalesce_s)
        self._backlog = False  # the last turn left messages queued: no coalescing sleep
        self._rate_t0, self._rate_n, self._flood = time.monotonic(), 0, False
        self.turns = 0  # wake-ups served (bench/bags.py)
        self._sleeping = threading.Event()  # set by stop: ends a coalescing sleep at once
        self._lock = threading.Lock()
        self._subs: list[tuple[Subscription, str]] = []
        self._changed = True
        self._wake = _rclpy.GuardCondition(context.handle)
        self._stopping = False
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    def add(self, sub: Subscription, topic: str) -> None:
        with self._lock:
            self._subs.append((sub, topic))
            self._changed = True
        self._wake.trigger_guard_condition()

    def remove(self, sub: Subscription) -> None:
        """Call before destroying ``sub``: the thread no longer starts a wait on it."""
        with self._lock:
            self._subs = [(s, t) for s, t in self._subs if s is not sub]
            self._changed = True
        self._wake.trigger_guard_condition()

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="bag-intake", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> bool:
        """Stop the thread (idempotent); False if it did not end within ``timeout``."""
        self._stopping = True
        self._sleeping.set()
        thread = self._thread
        if thread is None:
            return True
        try:
            self._wake.trigger_guard_condition()
        except InvalidHandle:
            pass
        thread.join(timeout)
        if thread.is_alive():
            return False
        self._thread = None
        return True

    def _run(self) -> None:
        try:
            self._loop()
        except BaseException as exc:  # noqa: BLE001 - kept for the node's thread to raise
            if not self._stopping:
                self.error = exc

    def _loop(self) -> None:
        held, state = ExitStack(), None
        try:
            while not self._stopping:
                if self._changed or state is None:
                    held.close()
                    held = ExitStack()
                    state = self._hold(held)
                try:
                    if not self._turn(state):
                        return
                except InvalidHandle:
                    # a subscription the node's thread removed and destroyed just after this
                    # turn began: take the list again
                    self._changed = True
        finally:
            held.close()

    def _flooded(self, n: int) -> bool:
        """Whether the messages taken over the last FLOOD_WINDOW_S came at FLOOD_RATE or more."""
        self._rate_n += n
        now = time.monotonic()
        if now - self._rate_t0 >= FLOOD_WINDOW_S:
            self._flood = self._rate_n / (now - self._rate_t0) >= FLOOD_RATE
            self._rate_t0, self._rate_n = now, 0
        return self._flood

    def _turn(self, state: _Held) -> bool:
        """One wait over the subscriptions, then every ready message taken and recorded;
        False when the thread is to end."""
        ready = self._wait(state, WAIT_NS)
        self.turns += 1
        if self._stopping or not self._context.ok():
            return False
        stopping = False
        if ready and self._coalesce_s and not self._backlog:
            self._sleeping.wait(self._coalesce_s)  # what arrives meanwhile: this turn's
            # a stop during the sleep still takes what had arrived (received before the stop)
            stopping = self._stopping
            ready = self._wait(state, 0)  # from every subscription that has some now
        record, by_pointer = self._record, state.by_pointer
        backlog, n = False, 0
        for pointer in ready:
            take, cls, topic = by_pointer[pointer]
            for _ in range(DRAIN):
                taken = take(cls, True)
                if taken is None:
                    break
                record(topic, taken[0], taken[1])
                n += 1
            else:
                backlog = True
        flood = self._flooded(n)  # counts every turn's messages
        self._backlog = backlog or n >= FLOOD_TURN or flood
        if stopping:
            return False
        now = time.monotonic()
        if state.events and now >= state.next_events:
            state.next_events = now + EVENTS_S
            self._serve_events(state.event_set, state.events)
        return True

    def _wait(self, state: _Held, timeout_ns: int) -> list:
        """The subscriptions with messages (pointers), after waiting up to timeout_ns."""
        wait_set = state.wait_set
        wait_set.clear_entities()
        for handle in state.handles:
            wait_set.add_subscription(handle)
        wait_set.add_guard_condition(self._wake)
        wait_set.wait(timeout_ns)
        return wait_set.get_ready_entities("subscription")

    def _hold(self, held: ExitStack) -> _Held:
        """Hold every listed subscription (its handle and its event handlers) until the list
        changes: rclpy defers destroying a held handle. Under the lock, so that a subscription
        removed and then destroyed by the node's thread is either held already or not
        listed."""
        with self._lock:
            subs, self._changed = list(self._subs), False
            handles, by_pointer, events = [], {}, []
            for sub, topic in subs:
                try:
                    held.enter_context(sub.handle)
                    for handler in sub.event_handlers:
                        held.enter_context(handler)
                except InvalidHandle:  # destroyed by someone else: nothing to take from
                    continue
                handles.append(sub.handle)
                by_pointer[sub.handle.pointer] = (sub.handle.take_message, sub.msg_type, topic)
                events.extend(sub.event_handlers)
            held.enter_context(self._wake)
            held.enter_context(self._context.handle)
        return _Held(self._context, handles, by_pointer, events)

    @staticmethod
    def _serve_events(event_set, events: list) -> None:
        # polled, not waited on with the messages: their readiness checks would cost every
        # wake-up more than the message's own recording
        event_set.clear_entities()
        for handler in events:
            handler.add_to_wait_set(event_set)
        event_set.wait(0)
        for handler in events:
            if handler.is_ready(event_set):
                data = handler.take_data()
                if data:
                    handler.callback(data)
