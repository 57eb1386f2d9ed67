"""The virtual instrument's physics: a TENG circuit advanced in real time from a gap source.

A ring buffer keeps the last ``history_s`` of (Q, I, V) at ``dt_s`` so that readings can average
over their NPLC integration window and timer-triggered buffers can be filled after the fact.
Truth events (gap closing/opening, with the charge step Q(t+w) - Q(t-w), the same definition the
detector uses) are reported through ``on_truth`` once their window has passed.

A live gap source (samples of the world sim, stamped with the world's own time) arrives late and
in bursts on a busy machine. Its samples are placed at their stamps, the signal is never
computed beyond the newest one unless a reading forces it, and a reading at t is final once the
source has passed t (a sample stamped >= t came; they come in order), at the latest
``settle_s`` after t (``final_until()``): a stalled or absent source, whose gap is then held
(counted in ``held_s``; samples arriving for time already computed in ``late_samples``). Before,
every reading waited the whole ``settle_s`` (1 s on the rig) whatever the source did. The
buffer shows a reading once it is final, so its delay varies with the source; the newest
reading *taken* (``:FETC?``) does not wait (virtual_6517b), so that the driver's clock bounds
stay right (a delay that followed the samples' lateness in every reply tilted its drift fit by
8 % on the rig). Taking arrival times, as before that, moved contacts by up to 2 s and made the
charge per contact anything from 0.07 to 0.9 nC on the loaded rig.
"""

from __future__ import annotations

import math
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from leaf_common.teng import TengCircuit, TengParams, contact_crossings
from leaf_electrometer.gap_sources import GapFunction

STARTUP_S = 1.0  # a live gap source's first second yields no truth events


@dataclass
class TruthEvent:
    time_s: float  # instrument time of the gap crossing
    kind: str  # "impact" | "separation"
    charge_c: float  # Q(t + window) - Q(t - window) of the load circuit


class VirtualSignal:
    def __init__(
        self,
        gap: GapFunction,
        params: TengParams | None = None,
        *,
        dt_s: float = 20e-6,
        history_s: float = 20.0,
        window_s: float = 0.025,
        on_truth: Callable[[TruthEvent], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        settle_s: float = 0.0,
    ) -> None:
        self.gap = gap
        self.params = params or TengParams()
        self.dt = dt_s
        # compile the integrator now: a first reading must not wait ~1 s for numba
        TengCircuit(self.params, dt_s).step(np.zeros(4))
        self.circuit = TengCircuit(self.params, dt_s)
        self.n_ring = int(history_s / dt_s)
        self.ring = np.zeros((3, self.n_ring))  # Q, I, V
        self.ring_gap = np.zeros(self.n_ring)
        self.n = 0  # samples computed so far (index of next)
        self.window = window_s
        self.on_truth = on_truth
        self._pending: list[tuple[float, str]] = []
        self._last_gap = None
        self._lock = threading.RLock()
        self._clock = clock
        self.t_start = clock()
        # a live gap arrives late (DDS latency, bursts): the background advance stays this far
        # behind now so that late samples still land on their own time
        self.settle_s = settle_s
        self.held_s = 0.0  # signal time computed beyond the live source's newest sample
        self.late_samples = 0  # live samples that arrived for time already computed
        self._restarts: list[float] = []  # instrument times where the source began a new run
        self.restarts = 0

    def now(self) -> float:
        """Instrument time [s since start]."""
        return self._clock() - self.t_start

    def final_until(self) -> float:
        """Instrument time up to which readings are final: as far as a live source's samples
        have come (not beyond now), and at least now - settle_s (a stalled source: its last
        gap is held from there)."""
        now = self.now()
        horizon = getattr(self.gap, "horizon", None)
        if horizon is None:
            return now - self.settle_s
        return max(now - self.settle_s, min(horizon(), now))

    def feed(self, t_s: float, gap_m: float) -> None:
        """A sample of the live source (LiveGap) at instrument time t_s; counted as late when
        that time has already been computed (it can no longer change the signal)."""
        if t_s < self.n * self.dt:
            self.late_samples += 1
        self.gap.push(t_s, gap_m)

    def feed_many(self, t_s: np.ndarray, gap_m: np.ndarray) -> None:
        """A block of live samples (``feed`` for each, in one copy)."""
        t = np.asarray(t_s, dtype=float)
        if t.size:
            # late: new to the source (after its newest sample) but for time already computed;
            # samples the source already covers (the world's states before its first gap
            # block: the same gap) are no loss
            h = self.gap.horizon()
            self.late_samples += int(np.count_nonzero((t > h) & (t < self.n * self.dt)))
            self.gap.push_many(t, gap_m)

    def restart(self, t_s: float) -> None:
        """The live source begins a new run at instrument time t_s: the world sim was reset, its
        leaves put back at their start state. That jump is not a motion of the laminae: the
        old run's last gap is held up to t_s (not interpolated into the new run) and the circuit
        starts the new run settled at its first gap (Q = Q_sc), as a pair set up at rest before
        a wind test is, so the jump makes no current and no truth event. Before this, a reset
        with the laminae apart put them in contact in one step: a full impact spike at the
        reset, an electrical contact episode the model (which starts in contact) does not
        have -- the equal world's 7th episode (issue 14)."""
        with self._lock:
            push, horizon = getattr(self.gap, "push", None), getattr(self.gap, "horizon", None)
            if push is not None and horizon is not None:
                h = horizon()
                if math.isfinite(h) and h < t_s - self.dt:
                    push(t_s - 0.5 * self.dt, float(np.asarray(self.gap(np.array([h])))[0]))
            self._restarts.append(t_s)
            self._restarts.sort()
            self.restarts += 1

    def _settle_if_restarted(self) -> int | None:
        """Re-settle the circuit at a restart that the computation has reached; returns the
        sample index of the next restart ahead (None: none)."""
        while self._restarts:
            k = int(math.ceil(self._restarts[0] / self.dt - 1e-9))
            if k > self.n:
                return k
            self._restarts.pop(0)
            self.circuit.q = math.nan  # TengCircuit starts in equilibrium with its next gap
            self._last_gap = None  # the jump is no crossing
            # a truth window reaching across the restart would measure the jump
            self._pending = [
                (t, kind) for t, kind in self._pending if t + self.window < k * self.dt
            ]
        return None

    def advance(self, t_s: float | None = None) -> None:
        """Compute every sample up to time ``t_s`` (default: ``final_until()``)."""
        horizon = getattr(self.gap, "horizon", None)
        if t_s is None:
            t_end = self.final_until()
            if horizon is not None:  # a live source: wait for its samples (readings force)
                t_end = min(t_end, horizon())
        else:
            t_end = t_s
        if not math.isfinite(t_end):
            return  # a live source with no sample yet
        with self._lock:
            if horizon is not None:
                h = horizon()
                t_held = t_end - max(h, self.n * self.dt) if math.isfinite(h) else 0.0
                self.held_s += max(t_held, 0.0)
            n_end = int(t_end / self.dt)
            while self.n < n_end:
                m = min(n_end - self.n, self.n_ring // 4)
                nxt = self._settle_if_restarted()
                if nxt is not None:
                    m = min(m, nxt - self.n)
                idx = self.n + np.arange(m)
                t = idx * self.dt
                g = np.asarray(self.gap(t), dtype=float)
                q, i, v = self.circuit.step(g)
                pos = idx % self.n_ring
                self.ring[0, pos], self.ring[1, pos], self.ring[2, pos] = q, i, v
                self.ring_gap[pos] = g
                tt, gg = t, g
                if self._last_gap is not None:
                    tt = np.concatenate([[t[0] - self.dt], t])
                    gg = np.concatenate([[self._last_gap], g])
                self._pending.extend(contact_crossings(tt, gg))
                self._last_gap = float(g[-1])
                self.n += m
            self._emit_truth()

    def _emit_truth(self) -> None:
        t_done = self.n * self.dt
        keep = []
        valid_from = getattr(self.gap, "valid_from", -math.inf)  # a live source: 1st sample
        for t_c, kind in self._pending:
            if t_c <= valid_from + STARTUP_S:
                # the jump from the initial guess to the first real states, which a DDS reader
                # that has just matched may deliver with holes: not truth
                continue
            if t_c + self.window >= t_done:
                keep.append((t_c, kind))
                continue
            charge = self.value_at(0, t_c + self.window) - self.value_at(0, t_c - self.window)
            if self.on_truth is not None:
                self.on_truth(TruthEvent(t_c, kind, charge))
        self._pending = keep

    def value_at(self, row: int, t_s: float) -> float:
        k = int(round(t_s / self.dt))
        k = min(max(k, self.n - self.n_ring + 1, 0), self.n - 1)
        return float(self.ring[row, k % self.n_ring])

    def mean(self, row: int, t_from: float, t_to: float, *, force: bool = True) -> float:
        """Mean of Q (row 0), I (1) or V (2) over [t_from, t_to] (an integrating ADC);
        ``force=False``: over the part already computed (a provisional value, nothing
        advanced)."""
        with self._lock:
            k_to = int(t_to / self.dt)
            if not force and self.n == 0:
                return 0.0  # nothing computed yet
            if k_to >= self.n and force:
                # up to and including sample k_to, so that a reading forced here averages the
                # same samples as one taken after the background advance passed it
                self.advance((k_to + 1.5) * self.dt)
            k1 = min(k_to, self.n - 1)
            k0 = max(min(int(t_from / self.dt), k1), self.n - self.n_ring + 1, 0)
            pos = np.arange(k0, k1 + 1) % self.n_ring
            return float(self.ring[row, pos].mean())

    def means(self, row: int, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
        """``mean`` (forced) of many windows at once: one advance to the last and one gather,
        instead of a lock, an advance and a numpy mean per reading (most of the virtual
        6517B's CPU with 50 ms ring reads). The sums run in another order: the same values
        to within a few ulp."""
        t_to = np.asarray(t_to, dtype=float)
        if not t_to.size:
            return np.zeros(0)
        with self._lock:
            k_to = (t_to / self.dt).astype(np.int64)  # t >= 0: int() of each
            top = int(k_to.max())
            if top >= self.n:
                self.advance((top + 1.5) * self.dt)  # as mean() for the last window
            k1 = np.minimum(k_to, self.n - 1)
            k_from = (np.asarray(t_from, dtype=float) / self.dt).astype(np.int64)
            k0 = np.minimum(np.maximum(k_from, max(self.n - self.n_ring + 1, 0)), k1)
            length = k1 - k0 + 1
            starts = np.cumsum(length) - length
            idx = np.repeat(k0 - starts, length) + np.arange(int(length.sum()))
            return np.add.reduceat(self.ring[row, idx % self.n_ring], starts) / length


class StampBase:
    """Instrument time of a live state from its header stamp, never from its arrival.

    A live world stamps its states with wall time: t = stamp - wall0 (wall0 = wall time of
    instrument time 0), however late the state arrives (the arrival time of a state delivered
    in a burst by a starved process says nothing about when it happened). A world on another
    clock (a bag replayed with its old stamps, sim time) is more than ``foreign_s`` from wall
    time: its stamps are moved by the constant (arrival - stamp) of its first state, so that the
    spacing of the states is kept; a jump of its stamps back (a looped bag) re-anchors it.
    """

    def __init__(self, wall0: float, foreign_s: float = 60.0) -> None:
        self.wall0 = wall0
        self.foreign_s = foreign_s
        self.shift: float | None = None  # added to the stamp; 0 for a wall-clock world
        self._last = -math.inf

    def __call__(self, stamp_s: float, arrival_s: float) -> float:
        """Instrument time of a state stamped stamp_s [wall s] that arrived at arrival_s
        [instrument s]."""
        t = stamp_s - self.wall0
        if self.shift is None or (self.shift != 0.0 and stamp_s < self._last - 1.0):
            self.shift = 0.0 if abs(t - arrival_s) < self.foreign_s else arrival_s - t
        self._last = stamp_s
        return t + self.shift


class RunWatch:
    """Tells a reset of the world sim from its messages: its gap blocks count their samples
    from the reset (``first_index`` back to 0) and its states carry the model time since it
    (``t_model_s`` back); a lost block (an index jumping forward) is no reset."""

    def __init__(self) -> None:
        self._index = -1
        self._t_model = -math.inf

    def block(self, first_index: int) -> bool:
        new_run = first_index < self._index
        self._index = first_index
        return new_run

    def state(self, t_model_s: float) -> bool:
        new_run = t_model_s < self._t_model - 0.01
        self._t_model = t_model_s
        return new_run


class SignalThread:
    """Keeps a VirtualSignal advancing (so truth events flow without readings being taken)."""

    def __init__(self, signal: VirtualSignal, period_s: float = 0.01) -> None:
        self.signal = signal
        self.period = period_s
        self.errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="virtual-signal", daemon=True)

    def start(self) -> SignalThread:
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            try:
                self.signal.advance()
            except Exception:  # noqa: BLE001 - report and keep the instrument alive
                self.errors += 1
                traceback.print_exc(file=sys.stderr)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
