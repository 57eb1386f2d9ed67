"""The electrometer acquisition loop (no rclpy): buffered reads, reconnect, counters, events.

A worker thread runs the instrument's timer-triggered buffer (continuous: one endless run into a
ring of ``ring_s``, read every block; runs: fill-and-stop runs of ``points``), and hands out
uniform blocks of ``points`` readings (plus the events detected in them) through ``blocks`` (a
queue the node drains). When the link drops it keeps trying to reconnect with exponential
backoff, re-configures the instrument (which may have been power-cycled: zero check on again),
and records the gap.
Blocks already read are queued before any further I/O, so a later fault never loses them.
"""

from __future__ import annotations

import math
import queue
import random
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from leaf_electrometer.clock_map import ClockMap
from leaf_electrometer.detection import Event, EventDetector
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.file_sources import FileSource
from leaf_electrometer.keithley6517b import BUFFER_MAX, UNIT_OF, Keithley6517B
from leaf_electrometer.readings import (
    FLAG_INTERPOLATED,
    FLAG_OK,
    FLAG_OVERFLOW,
    FLAG_ZERO_CHECK,
    Reading,
)
from leaf_electrometer.transport import Transport, VisaOptions


@dataclass
class AcquisitionConfig:
    resource: str
    function: str = "charge"
    range_value: float | None = None  # None: autorange
    nplc: float = 0.01
    # readings per published block (runs mode: per run); continuous mode polls the ring once
    # per block, so the block's length is also the poll period
    points: int = 250
    ring_s: float = 4.0  # continuous mode: the ring holds this long (a stall shorter is no loss)
    interval_s: float = 0.002
    zero_correct: bool = False
    auto_discharge: bool = False
    visa: VisaOptions = field(default_factory=VisaOptions)
    realtime: bool = True  # file sources: replay at the file's own rate
    allow_other_model: bool = False  # accept an instrument whose *IDN? is no 6517B
    buffer_mode: str = "continuous"  # continuous (ring, never stops) | runs
    anchor_probes: int = 24  # :READ? clock anchors at each connect
    # continuous mode: mean spacing of the :FETC? clock probes between ring reads [s] (each at
    # a random phase, 0.5-1.5x). Every 5 ms (200/s) before; see test_clock_and_gaps
    probe_s: float = 0.0125
    detector: dict = field(default_factory=dict)


@dataclass
class SampleBlockData:
    t0_s: float  # host wall time of values[0]
    period_s: float
    first_index: int
    values: np.ndarray
    flags: np.ndarray | None  # None when every sample is FLAG_OK
    quantity: str
    unit: str
    source: str


@dataclass
class Stats:
    connected: bool = False
    readings: int = 0
    malformed: int = 0
    overflow: int = 0
    zero_check: int = 0
    reconnects: int = 0
    link_gap_s: float = 0.0  # length of the last outage (last good read -> next)
    outage_total_s: float = 0.0  # all outages since start
    outage_since: float | None = None  # wall time the current outage began
    last_error: str = ""
    events: int = 0
    zero_check_on: bool = False  # :SYST:ZCH? read back (front panel may turn it on)
    unmeasured: int = 0  # slots published without a reading (lost, overwritten)
    sampled_s: float = 0.0  # time covered by published slots with a reading
    span_s: float = 0.0  # time covered by published blocks and the gaps between
    last_end: float | None = None  # host time just after the last published block
    # published blocks whose stamps later clock bounds prove early by more than 1 ms, and the
    # largest such amount (the stamps are lower bounds: a later, larger one is a proof)
    stamps_early: int = 0
    stamp_early_max_s: float = 0.0

    def add_span(self, t0: float, points: int, missing: int, period: float) -> None:
        """Count a published block and the unsampled time before it (re-arm, reconnect)."""
        gap = 0.0 if self.last_end is None else max(0.0, t0 - self.last_end)
        self.span_s += gap + points * period
        self.sampled_s += (points - missing) * period
        self.unmeasured += missing
        self.last_end = t0 + points * period

    def sampled_fraction(self) -> float:
        return self.sampled_s / self.span_s if self.span_s > 0 else 0.0

    identity: str = ""
    recent: deque = field(default_factory=lambda: deque(maxlen=64))  # (wall time, readings)

    def rate(self) -> float:
        if len(self.recent) < 2:
            return 0.0
        (t0, _), (t1, _) = self.recent[0], self.recent[-1]
        n = sum(c for _, c in list(self.recent)[1:])
        return n / (t1 - t0) if t1 > t0 else 0.0


def readings_to_block(
    readings: list[Reading],
    points: int,
    *,
    base: int | None = None,
    period_s: float | None = None,
    tst0: float | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Place readings in ``points`` slots by reading number, else by timestamp; never by their
    position in the reply (a reading lost in between would shift every later one).

    ``base`` is the reading number of slot 0 (default: 0 when the numbers fit the run, as the
    buffer numbers each run from 0, else the smallest number seen); without numbers, slot =
    (timestamp - ``tst0``) / ``period_s``. Empty slots are NaN with FLAG_INTERPOLATED; a
    reading whose slot is outside the run or already taken is dropped. Returns (values,
    flags, overflow count).
    """
    values = np.full(points, np.nan)
    flags = np.full(points, FLAG_INTERPOLATED, dtype=np.uint8)
    numbered = bool(readings) and all(r.number is not None for r in readings)
    timed = bool(readings) and all(r.timestamp_s is not None for r in readings)
    if numbered and base is None:
        nums = [r.number for r in readings]
        base = 0 if min(nums) >= 0 and max(nums) < points else min(nums)  # type: ignore[type-var]
    if not numbered and timed and period_s and tst0 is None:
        tst0 = min(r.timestamp_s for r in readings)  # type: ignore[type-var]
    over = 0
    for k, r in enumerate(readings):
        if numbered:
            pos = r.number - base  # type: ignore[operator]
        elif timed and period_s:
            pos = int(round((r.timestamp_s - tst0) / period_s))  # type: ignore[operator]
        else:
            pos = k  # bare readings: one field per reading, a bad field still holds its place
        if not 0 <= pos < points or flags[pos] != FLAG_INTERPOLATED:
            continue
        values[pos] = r.value
        flags[pos] = r.flag
        over += r.flag == FLAG_OVERFLOW
    return values, flags, over


HOLD_S = 2.0  # the first blocks of a ring wait for this much history of clock probes [s]
STAMP_TOL_S = 1e-3  # stamps proven early by more than this are said (issue 12: 1 ms) [s]


class _Ring:
    """Readings of one continuous run, placed in stream slots by reading number (timestamps
    confirm them), cut into blocks of ``points`` once each slot is in or can no longer come.

    The block is not the ring: a short block (50 ms) is out one poll after its last reading,
    while the ring (seconds) keeps the readings for a host that stalls."""

    def __init__(self, points: int, ring: int, dt: float, poll_points: int = 0) -> None:
        self.points, self.ring, self.period = points, ring, dt
        # a missing slot has had its chance once the newest reading is this far past its
        # block: it was in the ring for more than one poll after that block was complete
        self.chance = min(max(points, 2 * poll_points), ring // 2)
        self.slots: dict[int, Reading] = {}
        self.first: Reading | None = None  # the run's first reading (slot 0)
        self.n0 = 0  # its reading number
        self.newest = -1  # newest slot seen
        self.newest_tau: float | None = None
        self.emit_from = 0
        self.anchored = False
        self.inconsistent = 0
        self._sums = np.zeros(5)  # n, sum k, sum k^2, sum dtau, sum k dtau
        self._tau0 = 0.0  # fitted (timestamps are printed to 1 ms)

    def tau_of(self, slot: int) -> float | None:
        if self.first is None or self.first.timestamp_s is None:
            return None
        return self.first.timestamp_s + self._tau0 + slot * self.period

    def _fit(self) -> None:
        n, sk, skk, sy, sky = self._sums
        den = n * skk - sk * sk
        if n >= 20 and den > 0 and self.newest > 50:
            self.period = float((n * sky - sk * sy) / den)
            self._tau0 = float((sy - self.period * sk) / n)

    def want(self, numbers: np.ndarray) -> np.ndarray:
        """Which reading numbers of a ring read are still needed (not yet in, not published):
        the rest of the reply is skipped unparsed (the whole ring comes at every read)."""
        if self.first is None:
            return np.ones(numbers.size, dtype=bool)
        slots = numbers - self.n0
        need = slots >= self.emit_from
        if self.slots:
            need &= ~np.isin(slots, np.fromiter(self.slots, np.int64, len(self.slots)))
        return need

    def floor(self) -> int | None:
        """The lowest reading number still needed (None before the first reading): the
        readings of published blocks are never needed again."""
        return None if self.first is None else self.n0 + self.emit_from

    def ingest(self, readings: list[Reading]) -> int:
        good = [r for r in readings if r.number is not None]
        if not good:
            return 0
        if self.first is None:
            self.first = min(good, key=lambda r: r.number)  # type: ignore[arg-type,return-value]
            self.n0 = self.first.number  # type: ignore[assignment]
        fresh = 0
        for r in good:
            slot = r.number - self.n0  # type: ignore[operator]
            if slot < self.emit_from or slot in self.slots:
                continue
            tau = self.tau_of(slot)
            if (
                tau is not None
                and r.timestamp_s is not None
                and abs(r.timestamp_s - tau) > 0.5 * self.period + 1e-3
            ):
                self.inconsistent += 1  # number and timestamp disagree: trust neither
                continue
            self.slots[slot] = r
            fresh += 1
            if r.timestamp_s is not None and self.first.timestamp_s is not None:
                d = r.timestamp_s - self.first.timestamp_s
                self._sums += (1.0, slot, slot * slot, d, slot * d)
            if slot > self.newest:
                self.newest, self.newest_tau = slot, r.timestamp_s
        # the instrument's own timer fixes the period; a line through all its (1 ms-printed)
        # timestamps measures it and the run's start to far better than the print
        self._fit()
        return fresh

    def blocks(self):
        """Complete blocks: every slot in, or past its chance (out of the ring, or read again
        on a later poll while still in it and still not intact)."""
        while self.newest >= self.emit_from + self.points - 1:
            start, end = self.emit_from, self.emit_from + self.points
            present = sum(1 for k in range(start, end) if k in self.slots)
            settled = self.newest - (end - 1) >= self.chance or start < self.newest - self.ring + 1
            if present < self.points and not settled:
                return
            values = np.full(self.points, np.nan)
            flags = np.full(self.points, FLAG_INTERPOLATED, dtype=np.uint8)
            for k in range(start, end):
                r = self.slots.pop(k, None)
                if r is not None:
                    values[k - start], flags[k - start] = r.value, r.flag
            self.emit_from = end
            yield start, values, flags, self.points - present


class Acquisition:
    def __init__(
        self,
        config: AcquisitionConfig,
        transport_factory: Callable[[], Transport] | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        if config.function not in UNIT_OF:
            raise InstrumentError(f"function={config.function!r}; allowed: {sorted(UNIT_OF)}")
        self.cfg = config
        self._factory = transport_factory
        self.clock = clock
        self.stats = Stats()
        self.blocks: queue.Queue[tuple[SampleBlockData, list[Event]]] = queue.Queue()
        # (level, text) for the console: connects, drops, recoveries, every error (the node
        # drains them into its logger; this module has no rclpy)
        self.messages: queue.Queue[tuple[str, str]] = queue.Queue()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="electrometer", daemon=True)
        self._next_index = 0
        self._last_good: float | None = None
        self._ever_connected = False
        self.clock_map = ClockMap()  # instrument time -> host time
        self._stamped: deque = deque(maxlen=16)  # (tau0, t0, index) of recent blocks
        self._jitter = random.Random(0x6517)  # probe phases
        self._tst_last: float | None = None
        self.detector: EventDetector | None = None
        if config.function in ("charge", "current", "voltage"):
            period = config.interval_s
            if config.resource.startswith("file:"):
                period = FileSource(config.resource[5:], 1).period_s
            self.detector = EventDetector(config.function, period, **config.detector)
            self.detector.warm_up()  # compile now, not in the middle of the first run
        self.source = ("file:" if config.resource.startswith("file:") else "6517B:") + (
            config.resource[5:] if config.resource.startswith("file:") else config.resource
        )

    def start(self) -> Acquisition:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10.0)

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    # --- worker ----------------------------------------------------------------------------
    def _run(self) -> None:
        if self.cfg.resource.startswith("file:"):
            self._run_file()
            return
        backoff = 0.25
        if self.cfg.buffer_mode == "runs":
            self._say(
                "warn",
                "buffer_mode=runs: fill-and-stop runs leave the instrument idle between runs "
                "(tens of ms per run, counted in sampled_fraction) and the stamps are not "
                "within 1 ms (each run's own timestamp rounding; up to 1.7 ms measured); "
                "use buffer_mode=continuous unless the instrument refuses it",
            )
        while not self._stop.is_set():
            inst = None
            try:
                inst = self._connect()
                backoff = 0.25
                if self.cfg.buffer_mode == "continuous":
                    self._continuous(inst)
                else:
                    self._anchors(inst)  # so that the first run is not stamped by one bound
                while not self._stop.is_set():
                    self._one_run(inst)
            except InstrumentError as exc:
                if self._stop.is_set():
                    # stopping (the node shuts down, likely with the instrument on the same
                    # launch): a read cut short then is no link lost
                    self.stats.connected = False
                    break
                was_connected = self.stats.connected
                self._outage(exc)
                if exc.fatal or (not exc.link_lost and not self._ever_connected):
                    # a configuration the instrument refuses, another instrument answering or a
                    # malformed resource string will not get better by retrying
                    self.stats.last_error = f"fatal: {exc}"
                    self._say("error", str(exc))
                    return
                if was_connected:
                    self._say("error", f"link lost: {exc}; reconnecting")
                elif backoff == 0.25 or backoff >= 5.0:
                    self._say("warn", f"cannot connect: {exc}; retrying every {backoff:g} s")
            finally:
                if inst is not None:
                    inst.close()
            self._stop.wait(backoff)
            backoff = min(backoff * 2.0, 5.0)

    def _connect(self) -> Keithley6517B:
        if self._factory is not None:
            inst = Keithley6517B(self._factory())
        else:
            inst = Keithley6517B(self.cfg.resource, self.cfg.visa)
        try:
            self.stats.identity = inst.check_identity(self.cfg.allow_other_model)
            inst.configure(
                self.cfg.function,
                range_value=self.cfg.range_value,
                nplc=self.cfg.nplc,
                zero_correct=self.cfg.zero_correct,
                auto_discharge=self.cfg.auto_discharge,
            )
            self._check_zero(inst)
        except InstrumentError:
            inst.close()
            raise
        if self._ever_connected:
            self.stats.reconnects += 1
            gap = self.clock() - (self.stats.outage_since or self.clock())
            self._say(
                "info",
                f"reconnected to {self.cfg.resource} after {gap:.2f} s "
                f"(reconnect {self.stats.reconnects})",
            )
        else:
            self._say("info", f"connected to {self.cfg.resource}: {self.stats.identity}")
        self._ever_connected = True
        if self.detector is not None:
            self.detector.reset()  # a re-zeroed instrument is not the same stream
        self.clock_map.reset()  # configure reset the instrument's timestamps
        self._stamped.clear()
        self._tst_last = None
        self.stats.connected = True
        return inst

    def _say(self, level: str, text: str) -> None:
        self.messages.put((level, text))

    def _check_zero(self, inst: Keithley6517B) -> None:
        """Read :SYST:ZCH? back: zero check left on (front panel) makes every reading 9.91E37."""
        on = bool(inst.zero_check)
        if on and not self.stats.zero_check_on:
            self._say(
                "warn",
                "zero check is ON at the instrument (:SYST:ZCH? = 1): readings "
                "are flagged zero-check (NaN); turn ZCHK off on the front panel",
            )
        elif not on and self.stats.zero_check_on:
            self._say("info", "zero check is off again: readings are valid")
        self.stats.zero_check_on = on

    def _outage(self, exc: InstrumentError) -> None:
        self.stats.connected = False
        self.stats.last_error = str(exc)
        if self.stats.outage_since is None:
            self.stats.outage_since = self._last_good or self.clock()

    # --- continuous mode: one never-ending timer run into a ring, read while it fills -------
    def _anchors(self, inst: Keithley6517B) -> None:
        """Clock anchors: ``:READ?`` takes its reading on arrival, so the host time read just
        before the send is a lower bound on that reading's host time (a busy host only loosens
        it); the largest of a few is within the link's one-way latency."""
        if not inst.layout.timestamp:
            return
        inst.single_trigger()
        for _ in range(self.cfg.anchor_probes):
            # spread over ~0.1 s: one of them meets an instrument (and a link) not busy
            self._stop.wait(0.004)
            t_before = self.clock()
            r = inst.triggered_reading()
            t_after = self.clock()
            self.clock_map.quantum_s = r.timestamp_res_s
            # ... and it was taken by the time its reply was in: a ceiling (loose on a busy
            # host, where the reply waits for the GIL, but never wrong)
            self.clock_map.add_ceiling(
                r.timestamp_s - 0.5 * r.timestamp_res_s,  # type: ignore[operator]
                t_after,
            )
            # the print rounds the timestamp: the reading may be up to half a digit later
            self.clock_map.add(
                r.timestamp_s + 0.5 * r.timestamp_res_s,  # type: ignore[operator]
                t_before,
            )

    def _continuous(self, inst: Keithley6517B) -> None:
        held: list = []
        try:
            self._continuous_run(inst, held)
        finally:
            # blocks read before a fault (or a stop) are published, stamped as well as the
            # bounds taken so far allow
            for start, values, flags, lost in held:
                c = self._ring
                self._emit(values, flags, lost, c.tau_of(start), c.period, self.cfg.points)

    def _continuous_run(self, inst: Keithley6517B, held: list) -> None:
        cfg = self.cfg
        points, dt = cfg.points, cfg.interval_s
        # the ring holds ring_s (at least 4 blocks): a host or link stalled for less loses no
        # reading; it is read once per block (every read sends the whole ring: its cost grows
        # with ring_s / block, see docs/electrometer.md)
        ring = min(BUFFER_MAX, max(int(math.ceil(cfg.ring_s / dt)), 4 * points, 64))
        poll_s = max(0.01, points * dt)
        self._anchors(inst)
        inst.prepare_continuous(ring, dt)
        t_init = self.clock()
        inst.initiate()
        c = self._ring = _Ring(points, ring, dt, int(math.ceil(poll_s / dt)))
        next_poll = time.monotonic() + poll_s
        last_fresh, quiet_s = time.monotonic(), max(2.0, 4.0 * poll_s + 20.0 * dt)
        while not self._stop.is_set():
            # between ring reads, cheap :FETC? probes: the newest reading's successor was not
            # yet taken when the probe left, a bound that measures the clocks' drift. At least
            # one per ring read: they are the only lower bounds, and on a busy host the reads
            # alone can fill the poll period (25-reading blocks under a GIL hog: no probe ran,
            # so the first blocks, waiting for HOLD_S of probes, were never published)
            probed = False
            while not probed or time.monotonic() < next_poll - 0.5 * cfg.probe_s:
                probed = True
                if c.first is not None:
                    t_probe = self.clock()
                    try:
                        r = inst.latest()
                    except InstrumentError as exc:
                        if exc.link_lost:
                            raise
                        r = None  # a malformed probe reply: the ring read still counts it
                    t_reply = self.clock()
                    newest = None if r is None or r.number is None else r.number - c.n0
                    if newest is not None and newest >= 0:
                        # on the stamps' own scale (the run's fitted timestamps): the print
                        # phase the stamps share is in these bounds, not in the anchors'
                        self.clock_map.add(c.tau_of(newest + 1), t_probe, anchor=False)
                        # ... and the newest reading existed when its reply was in
                        self.clock_map.add_upper(c.tau_of(newest), t_reply)
                # at random phases of the 2 ms sampling: the best of them is tight
                pause = cfg.probe_s * (0.5 + self._jitter.random())
                if self._stop.wait(min(pause, max(0.0, next_poll - time.monotonic()))):
                    return
            if self._stop.wait(max(0.0, next_poll - time.monotonic())):
                return
            next_poll = max(next_poll + poll_s, time.monotonic() + 0.25 * poll_s)
            readings, malformed = inst.buffer_data(c.want, c.floor())
            t_reply = self.clock()
            self.stats.malformed += malformed
            if malformed:
                self._say(
                    "warn",
                    f"{malformed} malformed reading(s) in a ring read: left out "
                    "(read again on the next poll while still in the ring)",
                )
            newest_before = c.newest
            fresh = c.ingest(readings)
            if c.first is not None and not c.anchored and c.newest > 50:
                c.anchored = True
                tau_first = c.tau_of(0)  # the :INIT's own reading, from the fitted line
                if tau_first is not None:
                    if len(self.clock_map) and tau_first < self._tst_last_anchor():
                        # buffer timestamps count from the buffer's first reading, not from
                        # the timestamp reset: only the :INIT itself anchors them
                        self.clock_map.reset()
                        self.clock_map.quantum_s = 0.0  # the stamps' scale is the anchor's
                        self.clock_map.add(tau_first, t_init)
                    else:
                        self.clock_map.add_floor(tau_first, t_init)
            if c.newest > newest_before and c.first is not None:
                # the newest reading existed when the reply was in. (Its successor not being in
                # the reply is no lower bound here: a buffer may show readings later than it
                # takes them -- the virtual 6517B's waits for its world -- while :FETC? shows
                # the newest taken; the probes are the lower bounds.)
                self.clock_map.add_upper(c.tau_of(c.newest), t_reply)
            if fresh:
                last_fresh = time.monotonic()
            elif time.monotonic() - last_fresh > quiet_s:
                # someone stopped it at the front panel, or it was reset: arm it again
                raise InstrumentError(
                    f"the instrument stored no new reading for {quiet_s:g} s", link_lost=True
                )
            self._check_zero(inst)
            held.extend(c.blocks())
            # the first blocks wait for HOLD_S of clock bounds after the run's start: bounds
            # taken in the start-up (connect, imports, the node's first callbacks) alone can
            # be loose by ms, and a block is stamped once; later ones pass at once
            while held and self.clock_map.probe_span_s() >= HOLD_S:
                start, values, flags, lost = held.pop(0)
                self._emit(values, flags, lost, c.tau_of(start), c.period, points)

    def _check_stamps(self) -> None:
        """Re-place the recent blocks with the bounds taken since they were published: a block
        placed later than published by > STAMP_TOL_S was published that much early (its
        bounds were loose: a busy host while they were taken). Said once per block."""
        st = self.stats
        keep = []
        for tau0, t0, index in self._stamped:
            early = self.clock_map.host(tau0) - t0
            if early > STAMP_TOL_S:
                st.stamps_early += 1
                st.stamp_early_max_s = max(st.stamp_early_max_s, early)
                self._say(
                    "warn",
                    f"the stamps of the block at index {index} were {early * 1e3:.1f} ms early "
                    "(the clock bounds at its publication were loose: a busy host); later "
                    "bounds place it, the published stamps stand",
                )
            else:
                keep.append((tau0, t0, index))
        self._stamped = deque(keep, maxlen=self._stamped.maxlen)

    def _tst_last_anchor(self) -> float:
        return max(t for t, _ in self.clock_map._anchors)

    def _emit(
        self,
        values: np.ndarray,
        flags: np.ndarray,
        lost: int,
        tau0: float | None,
        period_inst: float,
        points: int,
    ) -> None:
        st = self.stats
        if tau0 is None or not len(self.clock_map):
            return
        t0 = self.clock_map.host(tau0)
        period = period_inst * (1.0 + self.clock_map.drift)
        # re-placing a block costs a pass over the bounds: with short blocks, one block per
        # ~second is kept for the check (the blocks between share its bounds), and checked then
        stride = max(1, round(1.0 / (points * period_inst))) if points * period_inst else 1
        if (self._next_index // points) % stride == 0:
            self._check_stamps()
            self._stamped.append((tau0, t0, self._next_index))
        n_ok = int(np.sum(np.isfinite(values)))
        over = int(np.sum(flags == FLAG_OVERFLOW))
        n_zero = int(np.sum(flags == FLAG_ZERO_CHECK))
        if n_zero and not st.zero_check:
            self._say(
                "warn",
                f"{n_zero} readings flagged zero-check (9.91E37) in the block at "
                f"index {self._next_index}: zero check is on",
            )
        if lost:
            self._say(
                "warn",
                f"{lost} reading(s) of the block at index {self._next_index} "
                "never arrived intact (overwritten or malformed): NaN, flagged",
            )
        st.zero_check += n_zero
        st.overflow += over
        st.readings += n_ok + over + n_zero
        st.add_span(t0, points, lost, period)
        now = self.clock()
        st.recent.append((now, points - lost))
        if st.outage_since is not None:
            st.link_gap_s = t0 - st.outage_since
            st.outage_total_s += max(st.link_gap_s, 0.0)
            st.outage_since = None
        # the outage starts after the last reading published (a held block goes out late)
        self._last_good = st.last_end
        block = SampleBlockData(
            t0,
            period,
            self._next_index,
            values,
            None if np.all(flags == FLAG_OK) else flags,
            self.cfg.function,
            UNIT_OF[self.cfg.function],
            self.source,
        )
        self._next_index += points
        events = self.detector.process(values, t0) if self.detector is not None else []
        st.events += len(events)
        self.blocks.put((block, events))

    # --- runs mode: fill-and-stop buffer runs, re-armed in between --------------------------
    def _one_run(self, inst: Keithley6517B) -> None:
        points, dt = self.cfg.points, self.cfg.interval_s
        inst.prepare_buffer(points, dt)
        t_init = self.clock()  # read just before the :INIT: its first reading is no earlier
        inst.initiate()
        self._check_zero(inst)  # while the run fills: costs no sampling time
        # sleep until the run should be complete, then poll finely: the time between runs is
        # time without samples, so it is kept to the transfer and the re-arm
        t_mono = time.monotonic()
        deadline = t_mono + points * dt * 2.0 + 5.0
        if self._stop.wait(points * dt + 0.001):
            return
        while inst.buffer_count < points:
            if time.monotonic() > deadline:
                raise InstrumentError(
                    f"buffer of {points} readings did not fill in time", link_lost=True
                )
            if self._stop.wait(min(0.002, dt)):
                return
        readings, malformed = inst.buffer_data()
        self._publish(readings, malformed, t_init, points, dt)

    def _publish(
        self, readings: list[Reading], malformed: int, t_init: float, points: int, dt: float
    ) -> None:
        values, flags, over = readings_to_block(readings, points)
        period, tst0, tst_last = dt, None, None
        timed = [r for r in readings if r.number is not None and r.timestamp_s is not None]
        if len(timed) == len(readings) and timed:
            nums = np.array([r.number for r in timed], dtype=float)
            tst = np.array([r.timestamp_s for r in timed])
            base = 0 if nums.min() >= 0 and nums.max() < points else nums.min()
            if len(timed) >= 3 and np.ptp(nums) > 0:
                # a line through the (1 ms-printed) timestamps: the instrument's real period
                # and the time of slot 0, even when the run's first reading was malformed
                period, tst0 = np.polyfit(nums - base, tst, 1)
                period, tst0 = float(period), float(tst0)
            else:
                tst0 = float(tst[0] - (nums[0] - base) * dt)
            tst_last = float(tst.max())
        res = max((r.timestamp_res_s for r in timed), default=0.0)
        t0 = self._anchor(t_init, tst0, tst_last, res)
        period = self._period_host(period)
        now = self.clock()
        st = self.stats
        st.readings += len(readings)
        st.malformed += malformed
        st.overflow += over
        n_zero = int(np.sum(flags == FLAG_ZERO_CHECK))
        if n_zero and not st.zero_check:
            self._say(
                "warn",
                f"{n_zero} readings flagged zero-check (9.91E37) in the block at "
                f"index {self._next_index}: zero check is on",
            )
        if malformed:
            self._say(
                "warn",
                f"{malformed} malformed reading(s) in the block at index "
                f"{self._next_index}: their slots are NaN (flagged)",
            )
        st.zero_check += n_zero
        st.add_span(t0, points, int(np.sum(flags == FLAG_INTERPOLATED)), period)
        st.recent.append((now, len(readings)))
        if st.outage_since is not None:
            st.link_gap_s = t_init - st.outage_since
            st.outage_total_s += st.link_gap_s
            st.outage_since = None
        self._last_good = now
        block = SampleBlockData(
            t0,
            period,
            self._next_index,
            values,
            None if np.all(flags == FLAG_OK) else flags,
            self.cfg.function,
            UNIT_OF[self.cfg.function],
            self.source,
        )
        self._next_index += points
        events = self.detector.process(values, t0) if self.detector is not None else []
        st.events += len(events)
        self.blocks.put((block, events))

    def _anchor(
        self,
        t_before: float,
        tst_first: float | None,
        tst_last: float | None,
        res: float = 0.0,
    ) -> float:
        """Host time of the first reading of a run.

        ``t_before`` is the host time read just before the :INIT that triggered that reading:
        a lower bound on its host time whatever the load (a late write only loosens it). With
        timestamps that run on across runs (relative to the timestamp reset) the bounds of all
        runs feed one ClockMap (upper envelope with drift); per-run timestamps (first = 0)
        leave only this run's bound.

        A timer period that is a whole number of print digits rounds every timestamp of a run
        alike, so the line through them (``tst_first``) is off the instrument's time by up to
        half a digit, a different amount every run: as a bound it gets that half digit added
        (else the run rounded most the other way sets the offset, and every other run is
        stamped late by up to a digit), and the run's own ``:INIT`` bound is the floor.
        """
        if tst_first is None or tst_last is None:
            return t_before
        if self._tst_last is not None and tst_first <= self._tst_last:
            self.clock_map.reset()  # timestamps restarted (reset, reconnect) or are per-run
        self._tst_last = tst_last
        self.clock_map.add(tst_first + 0.5 * res, t_before)
        return max(t_before, self.clock_map.host(tst_first))

    def _period_host(self, period_inst: float) -> float:
        return period_inst * (1.0 + self.clock_map.drift) if len(self.clock_map) else period_inst

    def _run_file(self) -> None:
        try:
            src = FileSource(self.cfg.resource[5:], self.cfg.points, self.cfg.realtime)
        except InstrumentError as exc:
            self.stats.last_error = f"fatal: {exc}"
            return
        self.stats.connected = True
        t_wall0 = self.clock()
        for blk in src.blocks():
            if self._stop.is_set():
                return
            finite = np.isfinite(blk.values)
            flags = (
                None
                if finite.all()
                else np.where(finite, FLAG_OK, FLAG_INTERPOLATED).astype(np.uint8)
            )
            t0 = t_wall0 + (blk.t0_s - src.t[0]) if self.cfg.realtime else blk.t0_s
            b = SampleBlockData(
                t0,
                blk.period_s,
                blk.first_index,
                blk.values,
                flags,
                self.cfg.function,
                UNIT_OF[self.cfg.function],
                self.source,
            )
            events = self.detector.process(blk.values, t0) if self.detector is not None else []
            self.stats.readings += blk.values.size
            self.stats.events += len(events)
            self.stats.recent.append((self.clock(), blk.values.size))
            self.blocks.put((b, events))
        self.stats.connected = False
        self.stats.last_error = "end of file"


def is_fatal(stats: Stats) -> bool:
    return stats.last_error.startswith("fatal:")
