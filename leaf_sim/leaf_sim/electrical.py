"""The model's predicted electrical output: the one TENG implementation (leaf_common.teng, the
same one the virtual 6517B uses) driven by the model's gap between the laminae.

The gap is the published state's lamina_gap_mean_m (rigid model: gap_m; flexible: the overlap-
area-weighted mean gap), 0 while the laminae touch. Between two published states the gap is
interpolated linearly onto the TENG's own step (default 20 us: at contact the circuit's R C is
~0.9 ms, far below a 2 ms publication period), so charge, current and energy do not depend on
rate_hz. Per published state: Q at its time, the mean current over the period before it
(dQ/dt, charge-conserving) and the voltage I R across the load. Per contact event, as the
virtual electrometer's truth: charge Q(t + w) - Q(t - w), the energy into the load over the
same window and the peak |current| in it (fine step).
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np

from leaf_common.teng import EPS0, TengCircuit, TengParams
from leaf_sim.errors import ModelError

try:  # the uniform grid's fine steps in one compiled loop (the numpy path: ~40 calls a tick)
    from numba import njit
except ImportError:  # pragma: no cover - numba is pinned in requirements.txt

    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


FAST = True  # the compiled path for a uniform grid (tests compare it with the numpy path)


@njit(cache=True, nogil=True)
def _fine_uniform(
    tk, gk, n_sub, dt_s, q0, e0, area, sigma, d0, load, t_f, q_f, e_f, i_f, q_out
):  # pragma: no cover - jitted
    """The numpy path's arithmetic, operation for operation (the same results): each interval
    (tk[j], tk[j + 1]) in n_sub TENG steps of dt_s, the gap linear in between, Leafwind's
    exact step (leaf_common.teng._integrate), the current rescaled to the interval's step."""
    q, e, k = q0, e0, 0
    acc = 0.0
    for j in range(tk.shape[0] - 1):
        dtk = tk[j + 1] - tk[j]
        dg = gk[j + 1] - gk[j]
        dt_rep = dtk / n_sub
        for s in range(1, n_sub + 1):
            frac = s / n_sub
            x = gk[j] + dg * frac
            if x < 0.0 or x != x:
                x = 0.0
            qsc = area * sigma * x / (d0 + x)
            b = (d0 + x) / (area * EPS0 * load)
            qn = qsc + (q - qsc) * math.exp(-b * dt_s)
            i = (qn - q) / dt_s
            i *= dt_s / dt_rep
            q = qn
            acc += i * i * (load * dt_rep)
            t_f[k] = tk[j] + dtk * frac
            q_f[k] = q
            e_f[k] = acc + e
            i_f[k] = abs(i)
            k += 1
        q_out[j] = q
    return q


@dataclass(frozen=True)
class Block:
    """Electrical values at the published states t_s (arrays of equal length)."""

    t_s: np.ndarray
    charge_c: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray


@dataclass(frozen=True)
class EventFigures:
    charge_c: float
    energy_j: float
    peak_current_a: float


class PredictedTeng:
    """Feed (time, gap) of the published states in order; read Q, I, V and per-event figures."""

    def __init__(
        self,
        params: TengParams,
        dt_s: float = 20e-6,
        window_s: float = 0.01,
        history_s: float = 5.0,
    ) -> None:
        if not (math.isfinite(window_s) and 1e-4 <= window_s <= 1.0):
            raise ModelError(f"charge window = {window_s!r} s: allowed 1e-4..1 s")
        if not (math.isfinite(dt_s) and 1e-7 <= dt_s <= min(1e-3, window_s / 5)):
            raise ModelError(
                f"TENG step model_dt_s = {dt_s!r} s: allowed 1e-7..1e-3 s and at "
                f"most a fifth of the charge window ({window_s:g} s)"
            )
        self.params = params
        self.dt_s = float(dt_s)
        self.window_s = float(window_s)
        self.history_s = max(float(history_s), 4.0 * window_s)
        self.reset()

    def reset(self) -> None:
        self._circuit = TengCircuit(self.params, self.dt_s)
        self._t_last: float | None = None
        self._g_last = 0.0
        self._e_cum = 0.0
        # fine history as chunks (time, Q, cumulative energy, |I|), the oldest dropped past
        # history_s: appending never copies what is already stored
        self._chunks: collections.deque = collections.deque()
        self._q_at_last = math.nan

    @property
    def t_fed_s(self) -> float:
        """Model time up to which the circuit has been computed (-inf before the first state)."""
        return -math.inf if self._t_last is None else self._t_last

    def feed(self, t_s, gap_m) -> Block:
        """The next published states: increasing times after the last one, gaps [m] (<= 0 or
        NaN = touching)."""
        t = np.asarray(t_s, dtype=float).reshape(-1)
        g = np.asarray(gap_m, dtype=float).reshape(-1)
        if t.shape != g.shape:
            raise ModelError(f"feed: {t.size} times but {g.size} gaps")
        g = np.where(np.isfinite(g), np.maximum(g, 0.0), 0.0)
        if t.size == 0:
            return Block(t, t.copy(), t.copy(), t.copy())
        if self._t_last is None:
            self._t_last, self._g_last = float(t[0]), float(g[0])
            self._circuit.step(g[:1])  # start in equilibrium with the first gap (Q = Q_sc)
            q0 = self._circuit.q
            self._append(np.array([t[0]]), np.array([q0]), np.array([0.0]), np.array([0.0]))
            t, g = t[1:], g[1:]
            first = (np.array([q0]), np.array([0.0]))
        else:
            first = (np.empty(0), np.empty(0))
        if t.size and (np.any(np.diff(t) <= 0) or t[0] <= self._t_last):
            raise ModelError(f"feed: times must increase after t = {self._t_last!r} s")
        q_out, i_out = np.empty(t.size), np.empty(t.size)
        if t.size:
            # fine steps: each published interval in whole TENG steps (>= 1)
            tk = np.concatenate([[self._t_last], t])
            gk = np.concatenate([[self._g_last], g])
            dtk = np.diff(tk)
            n = np.maximum(np.rint(dtk / self.dt_s).astype(np.int64), 1)
            if FAST and np.all(n == n[0]):
                q_out, i_out = self._feed_uniform(tk, gk, int(n[0]), dtk)
                self._t_last, self._g_last = float(t[-1]), float(g[-1])
                return self._block(t_s, first, q_out, i_out)
            ends = np.cumsum(n)
            if np.all(n == n[0]):  # a uniform grid (the node's): broadcast, no index arrays
                frac = np.arange(1, n[0] + 1) / n[0]
                gap_fine = (gk[:-1, None] + np.diff(gk)[:, None] * frac).reshape(-1)
                dt_fine = dtk / n
                t_fine = (tk[:-1, None] + dtk[:, None] * frac).reshape(-1)
                dt_rep = np.repeat(dt_fine, n)
            else:
                frac = (np.arange(1, ends[-1] + 1) - np.repeat(ends - n, n)) / np.repeat(n, n)
                k = np.repeat(np.arange(t.size), n)
                gap_fine = gk[k] + (gk[k + 1] - gk[k]) * frac
                t_fine = tk[k] + dtk[k] * frac
                dt_rep = np.repeat(dtk / n, n)
            q_before = self._q_at_last
            q, i, _ = self._circuit.step(gap_fine)
            # the circuit steps with dt_s; a rounded interval is rescaled in time only
            i *= self.dt_s / dt_rep
            e = np.cumsum(i * i * (self.params.load_ohm * dt_rep))
            e += self._e_cum
            self._e_cum = float(e[-1])
            self._append(t_fine, q, e, np.abs(i))
            q_out = q[ends - 1]
            q_prev = np.concatenate([[q_before], q_out[:-1]])
            i_out = (q_out - q_prev) / np.diff(tk)
            self._t_last, self._g_last = float(t[-1]), float(g[-1])
        return self._block(t_s, first, q_out, i_out)

    def _block(self, t_s, first, q_out, i_out) -> Block:
        q_all = np.concatenate([first[0], q_out]) if first[0].size else q_out
        i_all = np.concatenate([first[1], i_out]) if first[1].size else i_out
        return Block(
            np.asarray(t_s, dtype=float).reshape(-1), q_all, i_all, i_all * self.params.load_ohm
        )

    def _feed_uniform(self, tk, gk, n_sub: int, dtk):
        """The fine steps of a uniform grid (the node's) in one compiled loop."""
        m = tk.size - 1
        size = m * n_sub
        t_f, q_f, e_f, i_f = (np.empty(size) for _ in range(4))
        q_out = np.empty(m)
        q_before = self._q_at_last
        p = self.params
        c = self._circuit
        c.q = _fine_uniform(
            tk,
            gk,
            n_sub,
            self.dt_s,
            c.q,
            self._e_cum,
            p.area_m2,
            p.sigma_c_m2,
            p.d0_m,
            p.load_ohm,
            t_f,
            q_f,
            e_f,
            i_f,
            q_out,
        )
        self._e_cum = float(e_f[-1])
        self._append(t_f, q_f, e_f, i_f)
        q_prev = np.empty(m)
        q_prev[0] = q_before
        q_prev[1:] = q_out[:-1]
        return q_out, (q_out - q_prev) / dtk

    def _append(self, t, q, e, i) -> None:
        self._chunks.append((t, q, e, i))
        self._q_at_last = float(q[-1])
        while len(self._chunks) > 1 and self._chunks[1][0][0] < t[-1] - self.history_s:
            self._chunks.popleft()

    def _window(self, a: float, b: float):
        """(t, q, e, |i|) of the stored fine samples covering [a, b] (a little beyond)."""
        parts = [c for c in self._chunks if c[0][-1] >= a and c[0][0] <= b]
        if not parts:
            return None
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(4))

    def ready(self, t_event_s: float) -> bool:
        """Whether the window after t_event_s has been computed."""
        return self._t_last is not None and t_event_s + self.window_s <= self._t_last + 1e-12

    def peak_current_a(self, a: float, b: float) -> float:
        """The peak |current| (fine step) over [a, b]; NaN outside what is computed/stored."""
        if not self._chunks or b < a:
            return math.nan
        if a < self._chunks[0][0][0] - 1e-12 or b > self._chunks[-1][0][-1] + 1e-12:
            return math.nan
        win = self._window(a, b)
        if win is None:
            return math.nan
        sel = (win[0] >= a) & (win[0] <= b)
        return float(win[3][sel].max()) if sel.any() else math.nan

    def event(self, t_event_s: float) -> EventFigures:
        """Charge, energy and peak current of the event at t_event_s; NaN where the window
        reaches before the first state or beyond what has been computed (or out of history)."""
        nan = EventFigures(math.nan, math.nan, math.nan)
        if not self._chunks:
            return nan
        a, b = t_event_s - self.window_s, t_event_s + self.window_s
        if a < self._chunks[0][0][0] - 1e-12 or b > self._chunks[-1][0][-1] + 1e-12:
            return nan
        win = self._window(a, b)
        if win is None or win[0].size < 2:
            return nan
        ht, hq, he, hi = win
        q = np.interp([a, b], ht, hq)
        e = np.interp([a, b], ht, he)
        sel = (ht >= a) & (ht <= b)
        peak = float(hi[sel].max()) if sel.any() else math.nan
        return EventFigures(float(q[1] - q[0]), float(e[1] - e[0]), peak)
