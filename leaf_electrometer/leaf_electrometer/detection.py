"""Online contact/separation event detection, block by block (no rclpy).

Current and voltage show a spike per event; charge shows a step, turned into a spike by the
difference Q[n] - Q[n-L] over ``diff_s``. On that spike signal a running baseline (EMA, frozen
inside events, so drift goes but spikes stay) and a running noise level (EMA of |deviation|,
also frozen) give a threshold of ``threshold_sigma`` noise sigmas; an event runs from the first
sample beyond the threshold until ``hold`` samples fall below half of it (hysteresis), and its
sign gives the kind (``impact_polarity``). Per event, over +-``window_s`` around the peak:
charge (the step in Q, or the integral of I = V/R or I), peak value, energy into the load
(R int I^2 dt or int V^2/R dt; NaN from charge alone, which says nothing about power).

The baseline time constant is short (50 ms) because its lag behind a drifting offset, times
the window, is a bias in the charge per event: 30 nA of lag over 20 ms is already 0.6 nC.

Current and voltage without a ``window_s``: the event's own extent (``extent_charge``). The
level is the signal's median on the event's contact side (after an impact, before a
separation: while the laminae touch no current flows, so that is the instrument's zero; the
other side carries the TENG's 1/x tail, which the running baseline follows), and the charge is
the integral of the signal minus that level from where it leaves that level (within noise) to
where it is back, bounded by the neighbouring events and ``EXTENT_MAX_S`` on each side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leaf_common.teng import njit
from leaf_electrometer.errors import InstrumentError

QUANTITY_UNIT = {"current": "A", "voltage": "V", "charge": "C"}
# Half window per event when none is given. Charge: Q(t+w) - Q(t-w) of a contact-mode TENG
# keeps rising while the laminae open (Q_sc = S sigma x/(d0 + x)); at 5-7 Hz, 5 mm, sampled
# every 2 ms, 10 ms was 1.4 % (5 Hz) low against the plateau step, 25 ms is within 0.3 %, and
# 4 ms raised-cosine steps are within 0.1 % at either (scan in docs/electrometer.md). Current /
# voltage: the side baselines (2 windows each side) must not reach the next event: 15 ms.
DEFAULT_WINDOW_S = {"charge": 0.025, "current": 0.015, "voltage": 0.015}
# The event's own extent (current/voltage without window_s), measured offline on the virtual
# instrument's TENG, spikes of 1-10 ms, overlapping events and the model's gust contacts
# (docs/electrometer.md "The charge window"):
EXTENT_CONTACT_S = 0.016  # contact side: the extent covers this (a rebound's re-contact, 10-13
#                            ms after the model's impacts), the level starts beyond it
EXTENT_LEVEL_S = 0.04  # the level: the median over this long (2-2.4 mains cycles)
EXTENT_GUARD_S = 0.004  # ... or from this near a peak when a neighbour is closer
EXTENT_MAX_S = 0.04  # the extent's reach beyond that on each side
EXTENT_SMOOTH_S = 0.006  # "back at the level": the mean over this is within one noise sigma
# a same-kind event peaking this soon after one, none of the other kind between: a bounce of it
# (its re-contact), inside the first one's extent. The whole wait after a peak (bounce, contact
# side, level or reach, running mean) stays below the 0.1 s that compare_node allows an event
# (leaf_lab compare/window.py EVENT_LOOKAHEAD_S)
BOUNCE_S = 0.02


@dataclass
class Event:
    time_s: float
    kind: str  # "impact" | "separation"
    index: int  # sample index of the peak in the stream
    charge_c: float
    peak_value: float
    peak_unit: str
    energy_j: float
    load_ohm: float
    measured: bool = True  # False: its window spans unmeasured time (a gap, lost readings):
    #                          the contact is real but its time and charge are not measured


@njit(cache=True, nogil=True)
def _scan(
    y,
    state,
    k_sigma,
    a_base,
    a_noise,
    hold,
    dead,
    fq,
    fe,
    cq,
    ce,
    ev_idx,
    ev_sign,
    ev_peak,
    ev_noise,
):
    # state: baseline, noise(mean |dev|), in_event, sign, peak, peak_idx, below, last_end, n0,
    # and the running integrals of charge (fq * d) and energy (fe * d^2)
    base, noise, inev, sign, peak, pidx, below, last_end, n0 = (
        state[0],
        state[1],
        state[2],
        state[3],
        state[4],
        state[5],
        state[6],
        state[7],
        state[8],
    )
    acc_q, acc_e = state[9], state[10]
    ne = 0
    for j in range(y.shape[0]):
        n = n0 + j
        v = y[j]
        if v != v:
            cq[j] = acc_q
            ce[j] = acc_e
            continue
        d = v - base
        acc_q += fq * d
        acc_e += fe * d * d
        cq[j] = acc_q
        ce[j] = acc_e
        thr = k_sigma * 1.2533 * noise
        if inev == 0.0:
            if abs(d) > thr and n - last_end > dead:
                inev = 1.0
                sign = 1.0 if d > 0 else -1.0
                peak = abs(d)
                pidx = n
                below = 0.0
            else:
                base += a_base * d
                noise += a_noise * (abs(d) - noise)
        else:
            if sign * d > peak:
                peak = sign * d
                pidx = n
            if sign * d < 0.5 * thr:
                below += 1.0
                if below >= hold:
                    if ne < ev_idx.shape[0]:
                        ev_idx[ne] = pidx
                        ev_sign[ne] = sign
                        ev_peak[ne] = sign * peak
                        ev_noise[ne] = noise  # frozen since the event began
                        ne += 1
                    inev = 0.0
                    last_end = n
            else:
                below = 0.0
    state[0], state[1], state[2], state[3], state[4] = base, noise, inev, sign, peak
    state[5], state[6], state[7], state[8] = pidx, below, last_end, n0 + y.shape[0]
    state[9], state[10] = acc_q, acc_e
    return ne


def extent_charge(
    y: np.ndarray,
    peak: int,
    sign: float,
    contact_after: bool,
    sigma: float,
    dt: float,
    lo_bound: int = 0,
    hi_bound: int | None = None,
    through: int | None = None,
) -> tuple[float, float, int, int]:
    """(integral of y - level [y s], integral of (y - level)^2 [y^2 s], first, last index) of
    the spike of sign ``sign`` peaking at ``y[peak]`` (and its bounces up to ``y[through]``).

    The level is the median of y on the contact side (after the peak when ``contact_after``,
    else before), EXTENT_LEVEL_S long, starting EXTENT_CONTACT_S off the peak (or the last
    bounce). The extent covers the contact side up to EXTENT_CONTACT_S (a rebound's re-contact
    moves charge there too) and runs on outwards while the mean of sign * (y - level) over
    EXTENT_SMOOTH_S stays above ``sigma`` / sqrt(its samples): back within noise ends it. It
    reaches at most EXTENT_MAX_S beyond that, and never past the middle to a neighbouring event's
    peak (``lo_bound``, ``hi_bound``). NaN samples are unmeasured and count as the level. NaN
    when neither side has 3 finite samples for the level."""
    n = y.size
    hi_bound = n - 1 if hi_bound is None else min(hi_bound, n - 1)
    through = peak if through is None else max(through, peak)
    off = max(1, int(round(EXTENT_CONTACT_S / dt)))
    span = max(3, int(round(EXTENT_LEVEL_S / dt)))
    reach = max(2, int(round(EXTENT_MAX_S / dt)))
    smooth = max(3, int(round(EXTENT_SMOOTH_S / dt)))
    guard = max(1, int(round(EXTENT_GUARD_S / dt)))
    level = math.nan
    # nearer the peak when a neighbour is close (overlapping events), then the other side
    sides = []
    for g in (off, guard):
        after = (through + g, min(through + g + span, hi_bound - guard + 1))
        before = (max(peak - g - span, lo_bound + guard), peak - g + 1)
        sides.append(after if contact_after else before)
        sides.append(before if contact_after else after)
    for a, b in (sides[0], sides[2], sides[1], sides[3]):
        seg = y[max(a, 0) : max(b, 0)]
        seg = seg[np.isfinite(seg)]
        if seg.size >= 3:
            level = float(np.median(seg))
            break
    if not math.isfinite(level):
        return math.nan, math.nan, peak, peak
    first = max((lo_bound + peak) // 2 + 1 if lo_bound > 0 else 0, 0)
    last = min((through + hi_bound) // 2 if hi_bound < n - 1 else n - 1, n - 1)
    r0 = min(through + (off if contact_after else 0), last)
    l0 = max(peak - (0 if contact_after else off), first)
    first, last = max(first, l0 - reach), min(last, r0 + reach)
    # centred running mean of sign * (y - level) over [first, last]; the extent ends at the
    # first sample (outwards) where it is back within noise
    h = smooth // 2
    z0, z1 = max(first - h, 0), min(last + h + 1, n)
    c = np.concatenate([[0.0], np.cumsum(sign * np.nan_to_num(y[z0:z1] - level, nan=0.0))])
    k = np.arange(first, last + 1)
    a, b = np.maximum(k - h, z0) - z0, np.minimum(k + h + 1, z1) - z0
    inside = (c[b] - c[a]) / (b - a) > sigma / math.sqrt(smooth)
    # the contact side ends where its coverage does (walking on there would only add noise
    # that happens to lie above the level: a bias)
    right = inside[r0 - first + 1 :] if not contact_after else inside[:0]
    hi = r0 + (int(np.argmin(right)) if right.size and not right.all() else right.size)
    left = inside[: l0 - first][::-1] if contact_after else inside[:0]
    lo = l0 - (int(np.argmin(left)) if left.size and not left.all() else left.size)
    d = np.nan_to_num(y[lo : hi + 1] - level, nan=0.0)
    return float(d.sum() * dt), float((d * d).sum() * dt), lo, hi


class EventDetector:
    """Feed blocks with ``process(values, t0_s)``; returns the events whose window is complete."""

    def __init__(
        self,
        quantity: str,
        sample_period_s: float,
        *,
        threshold_sigma: float = 8.0,
        impact_polarity: int = -1,
        window_s: float | None = None,
        dead_time_s: float = 0.01,
        diff_s: float = 0.004,
        baseline_tau_s: float = 0.05,
        load_ohm: float = 10e6,
        hold_s: float = 0.0,
    ) -> None:
        if quantity not in QUANTITY_UNIT:
            raise InstrumentError(
                f"quantity={quantity!r}: events are detected in {sorted(QUANTITY_UNIT)} only"
            )
        if not 1e-9 <= sample_period_s <= 1.0:
            raise InstrumentError(f"sample_period_s={sample_period_s!r} is outside 1e-9..1 s")
        if impact_polarity not in (-1, 1):
            raise InstrumentError(f"impact_polarity={impact_polarity!r} must be -1 or +1")
        if not 2.0 <= threshold_sigma <= 100.0:
            raise InstrumentError(f"threshold_sigma={threshold_sigma!r} is outside 2..100")
        if not 0.0 < load_ohm <= 1e15:
            raise InstrumentError(f"load_ohm={load_ohm!r} is outside (0, 1e15]")
        self.quantity, self.dt = quantity, sample_period_s
        self.unit = QUANTITY_UNIT[quantity]
        self.k, self.polarity, self.load = threshold_sigma, impact_polarity, load_ohm
        # current/voltage without a window: each event's own extent (extent_charge)
        self.extent = window_s is None and quantity != "charge"
        if window_s is None:
            window_s = EXTENT_MAX_S if self.extent else DEFAULT_WINDOW_S[quantity]
        self.window_s = float(window_s)
        self.win = max(1, int(round(window_s / sample_period_s)))
        self.lag = max(1, int(round(diff_s / sample_period_s))) if quantity == "charge" else 0
        # a spike's charge is corrected by the mean level in a window-long segment on each side
        self.side = 0 if quantity == "charge" else 2 * self.win
        if self.extent:
            # the history an extent can need on each side: its reach plus the running mean, or
            # the contact-side level segment
            def samples(x_s: float, least: int) -> int:
                return max(least, int(round(x_s / sample_period_s)))

            self.bounce = samples(BOUNCE_S, 1)
            self.win = samples(EXTENT_CONTACT_S, 1) + max(
                samples(EXTENT_LEVEL_S, 3),
                samples(EXTENT_MAX_S, 2) + samples(EXTENT_SMOOTH_S, 3),
            )
            self.side = self.bounce + 1
        self.dead = int(round(dead_time_s / sample_period_s))
        self.hold = max(1, int(round(hold_s / sample_period_s)))
        self.a_base = min(1.0, sample_period_s / baseline_tau_s)
        self.a_noise = min(1.0, sample_period_s / (4.0 * baseline_tau_s))
        self.reset()

    def warm_up(self) -> None:
        """Compile the numba kernel on a throw-away stream (takes ~1 s once per process)."""
        self.process(np.random.default_rng(0).normal(size=64), 0.0)
        self.reset()

    def reset(self) -> None:
        """Forget the stream (after a gap that breaks continuity)."""
        self._state = np.zeros(11)
        self._started = False
        self._n = 0  # samples seen
        self._hist_q = np.empty(0)  # cumulative charge signal, from index _h0
        self._hist_e = np.empty(0)  # cumulative energy
        self._hist_n = np.empty(0)  # cumulative count of unmeasured (NaN) samples
        self._n_bad = 0.0
        self._h0 = 0
        self._prev_raw = np.empty(0)  # last `lag` raw samples (charge difference)
        self._hist_y = np.empty(0)  # raw current/voltage (the extent's integrand)
        self._prev_peak = -(10**12)  # index of the last emitted event's peak
        self._segments: list[tuple[int, float]] = []  # (first index, t0) of each block
        self._pending: list[tuple[int, float, float, float]] = []  # peak, sign, value, noise
        self.count = 0

    def _time_of(self, idx: int) -> float:
        for first, t0 in reversed(self._segments):
            if idx >= first:
                return t0 + (idx - first) * self.dt
        first, t0 = self._segments[0]
        return t0 + (idx - first) * self.dt

    def process(self, values: np.ndarray, t0_s: float) -> list[Event]:
        x = np.ascontiguousarray(values, dtype=np.float64)
        if x.size == 0:
            return []
        first = self._n
        self._segments.append((first, float(t0_s)))
        if self.quantity == "charge":
            q = _ffill(x, self._prev_raw[-1] if self._prev_raw.size else np.nan)
            ext = np.concatenate([self._prev_raw, q])
            y = np.full(x.size, np.nan)
            y_from = ext[self.lag :] - ext[: -self.lag] if ext.size > self.lag else np.empty(0)
            y[x.size - y_from.size :] = y_from
            self._prev_raw = ext[-self.lag :]
        else:
            y = x
        if not self._started:
            # start level and noise from the first ~0.1 s only: a median over a long block
            # would put the start baseline where the drift is later, biasing early events
            head = y[: max(64, int(round(0.1 / self.dt)))]
            good = head[np.isfinite(head)]
            if good.size < 8:
                self._n += x.size
                level = q if self.quantity == "charge" else np.zeros(x.size)
                self._append_hist(first, level, np.full(x.size, np.nan), x)
                return []
            med = float(np.median(good))
            self._state[0] = med
            self._state[1] = max(float(np.median(np.abs(good - med))) * 1.4826 / 1.2533, 1e-30)
            self._state[7] = -(10**12)
            self._state[8] = first
            self._started = True
        cq, ce = np.empty_like(y), np.empty_like(y)
        cap = x.size // 2 + 4
        idx, sgn, pk, nz = np.empty(cap, np.int64), np.empty(cap), np.empty(cap), np.empty(cap)
        self._state[8] = first
        fq, fe = {
            "charge": (0.0, 0.0),
            "current": (self.dt, self.load * self.dt),
            "voltage": (self.dt / self.load, self.dt / self.load),
        }[self.quantity]
        ne = _scan(
            y,
            self._state,
            self.k,
            self.a_base,
            self.a_noise,
            self.hold,
            self.dead,
            fq,
            fe,
            cq,
            ce,
            idx,
            sgn,
            pk,
            nz,
        )
        self._n += x.size
        for j in range(ne):  # pending first, so that trimming the history keeps their windows
            self._pending.append((int(idx[j]), float(sgn[j]), float(pk[j]), float(nz[j])))
        if self.quantity == "charge":
            self._append_hist(first, q, np.full(x.size, np.nan), x)
        else:
            self._append_hist(first, cq, ce, x)
        return self._emit()

    def _append_hist(
        self, first: int, q_cum: np.ndarray, e_cum: np.ndarray, raw: np.ndarray | None = None
    ) -> None:
        """Keep only the samples that a pending or a future event window can still need."""
        bad = np.zeros(q_cum.size) if raw is None else (~np.isfinite(raw)).astype(float)
        n_cum = self._n_bad + np.cumsum(bad)
        self._n_bad = float(n_cum[-1]) if n_cum.size else self._n_bad
        starts = [p[0] for p in self._pending] + [self._n - 1]
        if self._state[2]:  # an event still running has its peak (so far) here
            starts.append(int(self._state[5]))
        need = min(starts) - self.win - self.side - self.lag - 2
        need = max(need, self._h0)
        old = max(0, need - self._h0)
        new = max(0, need - first)
        self._hist_q = np.concatenate([self._hist_q[old:], q_cum[new:]])
        self._hist_e = np.concatenate([self._hist_e[old:], e_cum[new:]])
        self._hist_n = np.concatenate([self._hist_n[old:], n_cum[new:]])
        if self.extent and raw is not None:
            self._hist_y = np.concatenate([self._hist_y[old:], raw[new:]])
        self._h0 = need
        while len(self._segments) > 1 and self._segments[1][0] <= self._h0:
            self._segments.pop(0)

    def _gap_within(self, lo: int, hi: int) -> bool:
        segs = self._segments
        for k in range(1, len(segs)):
            first, t0 = segs[k]
            if lo < first <= hi:
                prev_first, prev_t0 = segs[k - 1]
                expected = prev_t0 + (first - prev_first) * self.dt
                if abs(t0 - expected) > 0.5 * self.dt:
                    return True
        return False

    def _level(self, arr: np.ndarray, idx: int) -> float:
        return float(arr[min(max(idx - self._h0, 0), arr.size - 1)])

    def _emit(self) -> list[Event]:
        if self.extent:
            return self._emit_extent()
        out, keep = [], []
        for pidx, sign, peak, noise in self._pending:
            if pidx + self.win + self.side >= self._n:
                keep.append((pidx, sign, peak, noise))
                continue
            centre = pidx - self.lag // 2 if self.quantity == "charge" else pidx
            lo, hi = centre - self.win, centre + self.win
            q = self._hist_q
            charge = self._level(q, hi) - self._level(q, lo)
            if self.side:
                # local linear baseline from both sides: removes the EMA's lag behind drift and
                # the hum it froze at the event start (sides of 2 x window = whole mains cycles
                # for the 10 ms default)
                pre = self._level(q, lo) - self._level(q, lo - self.side)
                post = self._level(q, hi + self.side) - self._level(q, hi)
                charge -= 0.5 * (pre + post) * (hi - lo) / self.side
            energy = self._level(self._hist_e, hi) - self._level(self._hist_e, lo)
            unmeasured = self._level(self._hist_n, hi) - self._level(self._hist_n, lo - 1)
            gap = self._gap_within(lo - self.side, hi + self.side)
            measured = not gap and unmeasured == 0 and lo - self.side >= self._h0
            if lo - self.side < self._h0 or gap:
                # the window spans unsampled time (before the first sample, a buffer re-arm, a
                # reconnect): the event is real, but how much charge moved then is unknown
                # (the history is only ever trimmed below what a window can need, so "before
                # the retained history" means before the stream began)
                charge = energy = math.nan
            peak_value = charge if self.quantity == "charge" else peak
            if self.quantity == "charge" and not math.isfinite(charge):
                peak_value = math.nan
            kind = "impact" if int(sign) == self.polarity else "separation"
            out.append(
                Event(
                    self._time_of(centre),
                    kind,
                    centre,
                    charge,
                    peak_value,
                    self.unit,
                    energy,
                    self.load,
                    measured,
                )
            )
            self.count += 1
        self._pending = keep
        return out

    def _emit_extent(self) -> list[Event]:
        out = []
        while self._pending:
            pidx, sign, peak, noise = self._pending[0]
            # its bounces: the same kind peaking within BOUNCE_S, none of the other kind between
            cluster = 1
            while (
                cluster < len(self._pending)
                and self._pending[cluster][1] == sign
                and self._pending[cluster][0] - pidx <= self.bounce
            ):
                cluster += 1
            through = self._pending[cluster - 1][0]
            horizon = pidx + self.win + self.side
            if horizon >= self._n:
                break  # its extent and contact-side level may still be arriving
            # a neighbour bounds the extent only when it peaks within the horizon, so that the
            # result does not depend on how the stream is cut into blocks: a running event
            # there is waited for (its peak may still move)
            nxt = self._pending[cluster][0] if len(self._pending) > cluster else None
            running = self._state[2] and self._state[5] <= horizon
            if nxt is None and running and self._n <= horizon + self.win:
                break  # (not for ever: an event that does not end, e.g. an offset step)
            if nxt is not None and nxt > horizon:
                nxt = None
            h0 = self._h0
            impact = int(sign) == self.polarity
            dq, de, lo, hi = extent_charge(
                self._hist_y,
                pidx - h0,
                sign,
                impact,  # impact: the laminae touch after it; separation: before
                1.2533 * noise,  # the noise level when the event began
                self.dt,
                max(self._prev_peak - h0, 0),
                None if nxt is None else nxt - h0,
                through - h0,
            )
            lo, hi = lo + h0, hi + h0
            # the history is only ever trimmed below what an extent can need, so an extent that
            # reaches its first sample reached the start of the stream
            clipped = lo <= h0
            unmeasured = self._level(self._hist_n, hi) - self._level(self._hist_n, lo - 1)
            gap = self._gap_within(max(pidx - self.win, h0), horizon)
            charge, energy = {
                "current": (dq, self.load * de),
                "voltage": (dq / self.load, de / self.load),
            }[self.quantity]
            if clipped or gap or not math.isfinite(charge):
                # before the stream began, across a re-arm/reconnect gap, or no level: the
                # event is real, but how much charge moved then is unknown
                charge = energy = math.nan
            measured = not gap and unmeasured == 0 and math.isfinite(charge)
            kind = "impact" if impact else "separation"
            for k in range(cluster):
                # a bounce is its own event (its time), its charge is in the first one's
                idx, _, value, _ = self._pending.pop(0)
                first = k == 0
                out.append(
                    Event(
                        self._time_of(idx),
                        kind,
                        idx,
                        charge if first else 0.0,
                        value,
                        self.unit,
                        energy if first else 0.0,
                        self.load,
                        measured,
                    )
                )
                self.count += 1
            self._prev_peak = through
        return out


def _ffill(x: np.ndarray, before: float) -> np.ndarray:
    """Forward-fill NaN (flagged readings) so that a charge step is measured across them."""
    bad = ~np.isfinite(x)
    if not bad.any():
        return x
    idx = np.where(~bad, np.arange(x.size), -1)
    np.maximum.accumulate(idx, out=idx)
    out = np.where(idx >= 0, x[np.maximum(idx, 0)], before)
    return out
