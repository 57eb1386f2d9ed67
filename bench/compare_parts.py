"""compare_node's per-tick and per-message costs, old way against new way in one process (no ROS
graph): bench/compare.py prints these before its rig runs, bench/e2e_parts.py the tick.

* compare tick, 30 s and 300 s into a run (500 Hz model, 100 fps measurement, 20 Hz ticks).
  Old: the estimators as they were (a 101-lag correlation loop of dot products, np.polyfit
  detrends and fits, the Hann window and frequency grid rebuilt per spectrum) and the contact
  transitions recomputed over the whole run; new: the estimators of compare/signals.py (all
  lags from one FFT product, closed-form fits, cached spectrum plans) and compare/incremental.py
  (transitions and episodes extended, the TENG's Q(t) and the kept charges per contact:
  compare/episodes.py). The same window code otherwise (the TENG's incremental Q(t) too:
  its old form is not kept, so the ratio leaves that gain out); the metrics of both are
  checked equal at every timed tick.
* model-state intake: rclpy's deserialization of each /model/state + ingest (old) against the
  fields read from the CDR bytes (compare/raw_state.py), per message, on the states leaf_sim
  publishes (rigid) and a flexible state (lamina shapes of 6 points).
"""

from __future__ import annotations

import contextlib
import math
import time

import numpy as np
from scipy.signal import find_peaks


def _best(fn, repeat: int = 5, number: int = 20) -> float:
    """CPU seconds per call, the best of `repeat` rounds (the least disturbed on a busy
    machine)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(number):
            fn()
        best = min(best, (time.process_time() - t0) / number)
    return best


# --- the estimators as they were before issue 15's rewrite (the baseline) -----------------


def _old_lag(model, measured, dt, max_lag_s, min_corr=0.3):
    n = min(len(model), len(measured))
    if n < 16:
        return np.nan, np.nan
    a = model[:n] - np.mean(model[:n])
    b = measured[:n] - np.mean(measured[:n])
    if np.std(a) < 1e-15 or np.std(b) < 1e-15:
        return np.nan, np.nan
    kmax = min(int(round(max_lag_s / dt)), n // 2)
    lags = np.arange(-kmax, kmax + 1)
    corr = np.empty(len(lags))
    for i, k in enumerate(lags):
        x, y = (a[: n - k], b[k:]) if k >= 0 else (a[-k:], b[: n + k])
        den = np.sqrt(np.dot(x, x) * np.dot(y, y))
        corr[i] = np.dot(x, y) / den if den > 0 else 0.0
    i = int(np.argmax(corr))
    best = corr[i]
    if best < min_corr:
        return np.nan, float(best)
    frac = 0.0
    if 0 < i < len(lags) - 1:
        c0, c1, c2 = corr[i - 1], corr[i], corr[i + 1]
        den = c0 - 2 * c1 + c2
        if den < 0:
            frac = 0.5 * (c0 - c2) / den
    return float((lags[i] + frac) * dt), float(best)


def _old_frequency(x, dt, f_min, f_max):
    if len(x) < 16:
        return np.nan
    n = len(x)
    tt = np.arange(n)
    y = x - np.polyval(np.polyfit(tt, x, 1), tt)
    if np.std(y) < 1e-12 * max(1.0, np.max(np.abs(x))):
        return np.nan
    nfft = 8 * (1 << int(np.ceil(np.log2(n))))
    spec = np.abs(np.fft.rfft(y * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    band = np.flatnonzero((freqs >= f_min) & (freqs <= f_max))
    if len(band) < 3:
        return np.nan
    i = band[int(np.argmax(spec[band]))]
    if i in (band[0], band[-1]):
        return np.nan
    outside = np.concatenate([spec[1 : band[0]], spec[band[-1] + 1 :]])
    if len(outside) and spec[i] < 0.05 * outside.max():
        return np.nan
    la, lb, lc = (np.log(spec[k] + 1e-300) for k in (i - 1, i, i + 1))
    den = la - 2 * lb + lc
    frac = 0.5 * (la - lc) / den if den < 0 else 0.0
    return float(freqs[i] + frac * (freqs[1] - freqs[0]))


def _old_damping(x, dt, f_hz, min_rel_amplitude=0.02):
    if not np.isfinite(f_hz) or f_hz <= 0 or len(x) < 16:
        return np.nan
    dist = max(1, int(0.6 / (f_hz * dt)))
    span = np.max(x) - np.min(x)
    if span <= 0:
        return np.nan
    prom = min_rel_amplitude * span
    peaks, _ = find_peaks(x, distance=dist, prominence=prom)
    troughs, _ = find_peaks(-x, distance=dist, prominence=prom)
    ext = np.sort(np.concatenate([peaks, troughs]))
    if len(ext) < 4:
        return np.nan
    amp = np.abs(np.diff(x[ext]))
    tmid = 0.5 * (ext[1:] + ext[:-1]) * dt
    keep = amp > 0
    if np.count_nonzero(keep) < 3:
        return np.nan
    sigma = -np.polyfit(tmid[keep], np.log(amp[keep]), 1)[0]
    wd = 2 * np.pi * f_hz
    return float(sigma / np.sqrt(wd * wd + sigma * sigma))


@contextlib.contextmanager
def old_estimators():
    """compare/signals.py's estimators swapped for the baseline's while inside."""
    from leaf_lab.compare import signals

    saved = (signals.cross_correlation_lag, signals.dominant_frequency, signals.damping_ratio)
    signals.cross_correlation_lag = _old_lag
    signals.dominant_frequency = _old_frequency
    signals.damping_ratio = _old_damping
    try:
        yield
    finally:
        signals.cross_correlation_lag, signals.dominant_frequency, signals.damping_ratio = saved


def _same(a, b) -> bool:
    for name, x in a.as_dict().items():
        y = getattr(b, name)
        if isinstance(x, float):
            if not ((math.isnan(x) and math.isnan(y)) or abs(x - y) <= 1e-9 * max(1, abs(x))):
                return False
        elif name != "score_terms" and x != y:
            return False
    return True


def compare_tick(run_s: float = 30.0) -> tuple[float, float]:
    """(old, new) seconds per tick over the last 2 s of a run_s run."""
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData
    from leaf_lab.compare.window import compute_window, context, window_end

    cfg = CompareConfig(offset_mode="estimate")  # the launch's setting: the lag is used

    def fill(data, t0, t1, rng):
        for series, rate, noise in ((data.model, 500, 0.0), (data.measured, 100, 5e-5)):
            t = np.arange(np.ceil(t0 * rate), np.ceil(t1 * rate)) / rate
            y = -0.02 + 0.01 * np.cos(2 * np.pi * 5.5 * t) * (1 + 0.3 * np.cos(np.pi * t))
            gap = np.maximum(0.0, 3e-3 * np.sin(2 * np.pi * 0.5 * t))  # a contact per 2 s
            gap = gap + rng.normal(0, noise, len(t))
            ang = y / 0.06
            for row in zip(t, ang, ang, y, y, gap, ang, np.maximum(gap, 0.0)):
                series.append(*row)

    # old and new on the same data at each of the last 40 ticks, alternating which goes first,
    # medians of the per-tick CPU times (process_time: on a loaded machine the wall time of a
    # tick is mostly waiting for a core), so the pair sees the same machine
    data, rng = CompareData(), np.random.default_rng(1)
    n_ticks = int(run_s * 20)
    times = {True: [], False: []}
    m_old = m_new = None
    for k in range(n_ticks):
        fill(data, k / 20, (k + 1) / 20, rng)
        end = window_end(data, cfg)
        if not np.isfinite(end):
            continue
        if k < n_ticks - 40:
            compute_window(data, end, cfg, ctx=context(data, cfg))  # the run so far, new way
            continue
        for old in (k % 2 == 0, k % 2 == 1):
            if old:  # the old tick: the old estimators, episodes and charges over the run
                series = (data.model, data.measured, data.model_events, data.electrical_events)
                kept = [s.derived for s in series], data.charge_cache
                for s in series:
                    s.derived = {}
                data.charge_cache = {}
                with old_estimators():
                    t0 = time.process_time()
                    m_old = compute_window(data, end, cfg, ctx=context(data, cfg))
                    times[True].append(time.process_time() - t0)
                for s, d in zip(series, kept[0]):
                    s.derived = d
                data.charge_cache = kept[1]
            else:
                t0 = time.process_time()
                m_new = compute_window(data, end, cfg, ctx=context(data, cfg))
                times[False].append(time.process_time() - t0)
        if not _same(m_old, m_new):
            raise SystemExit(f"compare_tick: old and new ticks differ at tick {k}")
    return float(np.median(times[True])), float(np.median(times[False]))


def model_intake() -> tuple[float, float]:
    """(old, new) seconds per /model/state message (rigid and flexible states alternating)."""
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_lab.compare import ingest
    from leaf_lab.compare.data import CompareData

    raws = []
    for k in range(100):
        m = HybridState()
        m.header.stamp.sec, m.header.stamp.nanosec = 100, k * 2_000_000
        m.header.frame_id, m.t_model_s = "leaf_pair", k * 0.002
        if k % 2:  # flexible: lamina shapes
            for leaf in (m.natural, m.artificial):
                leaf.lamina_x_m = leaf.lamina_y_m = [0.01 * i for i in range(6)]
        raws.append(serialize_message(m))

    def old():
        d = CompareData()
        for r in raws:
            ingest.add_model_state(d, deserialize_message(r, HybridState))

    def new():
        d = CompareData()
        for r in raws:
            ingest.add_model_raw(d, r)

    return _best(old, number=5) / len(raws), _best(new, number=5) / len(raws)


def run() -> dict[str, float]:
    out = {}
    for key, fn, unit in (
        ("compare_tick", compare_tick, "per tick, 30 s into a run"),
        # the parts that grow with the run (episodes, TENG, charges): 300 s in
        ("compare_tick_300s", lambda: compare_tick(300.0), "per tick, 300 s into a run"),
        ("model_intake", model_intake, "per /model/state"),
    ):
        old, new = fn()
        out[key] = old / new
        print(
            f"{key}: old {old * 1e6:.0f} us, new {new * 1e6:.1f} us {unit}: "
            f"ratio {old / new:.1f}x",
            flush=True,
        )
    return out


if __name__ == "__main__":
    run()
