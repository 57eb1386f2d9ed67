"""Signal estimators on one window: resampling, lag, dominant frequency, damping (contacts:
leaf_common.contacts)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.signal import find_peaks

from leaf_lab.compare.errors import CompareError

# Below this many samples a spectrum or a correlation says nothing.
MIN_SAMPLES = 16
LEAKAGE_FRACTION = 0.05


def resample(
    t: np.ndarray, x: np.ndarray, t0: float, t1: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of the finite samples of x(t) on a uniform grid in [t0, t1]."""
    if dt <= 0:
        raise CompareError(f"resample step dt={dt} s must be > 0")
    ok = np.isfinite(x) & np.isfinite(t)
    t, x = t[ok], x[ok]
    if len(t) < 2:
        return np.empty(0), np.empty(0)
    lo, hi = max(t0, t[0]), min(t1, t[-1])
    if hi <= lo:
        return np.empty(0), np.empty(0)
    grid = lo + dt * np.arange(int(np.floor((hi - lo) / dt + 1e-9)) + 1)
    return grid, np.interp(grid, t, x)


def _lag_correlations(a: np.ndarray, b: np.ndarray, kmax: int) -> np.ndarray:
    """Normalised correlation of b[j] with a[j - k] over their overlap, for k = -kmax..kmax.

    All lags from one FFT product (the window's 101 lags were 101 dot-product pairs: the
    largest Python cost of a window) and the overlap energies from cumulative sums; the same
    quantity as the lag-by-lag sums to rounding (tests/unit/leaf_lab/compare/
    test_compare_signals.py checks it against numpy's direct correlation)."""
    n = len(a)
    nfft = 1 << int(np.ceil(np.log2(n + kmax)))  # no wrap-around for |k| <= kmax
    cc = np.fft.irfft(np.conj(np.fft.rfft(a, nfft)) * np.fft.rfft(b, nfft), nfft)
    k = np.arange(-kmax, kmax + 1)
    dots = cc[k % nfft]  # sum_j b[j] a[j - k]
    ea = np.concatenate([[0.0], np.cumsum(a * a)])  # ea[m] = sum of a[:m]**2
    eb = np.concatenate([[0.0], np.cumsum(b * b)])
    # k >= 0: a[: n - k] with b[k:];  k < 0: a[-k:] with b[: n + k]
    kp = np.maximum(k, 0)
    km = np.maximum(-k, 0)
    energy_a = ea[n - kp] - ea[km]
    energy_b = eb[n - km] - eb[kp]
    den = np.sqrt(np.maximum(energy_a, 0.0) * np.maximum(energy_b, 0.0))
    out = np.zeros(len(k))
    ok = den > 0
    out[ok] = dots[ok] / den[ok]
    return out


def cross_correlation_lag(
    model: np.ndarray, measured: np.ndarray, dt: float, max_lag_s: float, min_corr: float = 0.3
) -> tuple[float, float]:
    """Lag L [s] such that measured(t) ~ model(t - L) (positive: measured lags), and its
    normalised correlation. Both series are on the same uniform grid. NaN when the best
    correlation is below ``min_corr`` (no trustworthy lag) or the series are flat."""
    n = min(len(model), len(measured))
    if n < MIN_SAMPLES:
        return np.nan, np.nan
    a = model[:n] - np.mean(model[:n])
    b = measured[:n] - np.mean(measured[:n])
    if np.std(a) < 1e-15 or np.std(b) < 1e-15:
        return np.nan, np.nan
    kmax = min(int(round(max_lag_s / dt)), n // 2)
    lags = np.arange(-kmax, kmax + 1)
    # normalised so that the overlap length cancels
    corr = _lag_correlations(a, b, kmax)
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


def _slope(t: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y(t): the closed form of np.polyfit(t, y, 1)[0] (same solution,
    without lstsq's ~150 us of overhead per call)."""
    tc = t - t.mean()
    return float(np.dot(tc, y - y.mean()) / np.dot(tc, tc))


@lru_cache(maxsize=32)
def _spectrum_plan(n: int, dt: float, f_min: float, f_max: float):
    """What a spectrum of n samples reuses (window lengths repeat from tick to tick): the Hann
    window, the padded length, the frequencies and the band's bins."""
    nfft = 8 * (1 << int(np.ceil(np.log2(n))))
    freqs = np.fft.rfftfreq(nfft, dt)
    band = np.flatnonzero((freqs >= f_min) & (freqs <= f_max))
    hann = np.hanning(n)
    hann.flags.writeable = False
    return hann, nfft, freqs, band


def dominant_frequency(x: np.ndarray, dt: float, f_min: float, f_max: float) -> float:
    """Frequency [Hz] of the largest spectral peak of x in [f_min, f_max] (Hann window, 8x zero
    padding, parabolic interpolation on the log magnitude). NaN if x is too short or flat, or if
    the largest value sits on a band edge or is below LEAKAGE_FRACTION of the spectrum outside
    the band: that is the flank or a side lobe of a peak outside the band (e.g. the 0.5 Hz gust
    below f_min), not an oscillation inside it."""
    if len(x) < MIN_SAMPLES:
        return np.nan
    n = len(x)
    tt = np.arange(n, dtype=float)
    # a drift is not an oscillation: the least-squares line (np.polyfit's) removed
    xm = x.mean()
    y = (x - xm) - _slope(tt, x) * (tt - tt.mean())
    if np.std(y) < 1e-12 * max(1.0, np.max(np.abs(x))):
        return np.nan
    hann, nfft, freqs, band = _spectrum_plan(n, float(dt), float(f_min), float(f_max))
    if len(band) < 3:
        return np.nan
    return _peak(np.abs(np.fft.rfft(y * hann, nfft)), freqs, band)


def _peak(spec: np.ndarray, freqs: np.ndarray, band: np.ndarray) -> float:
    """The dominant frequency on one padded spectrum (see dominant_frequency)."""
    i = band[int(np.argmax(spec[band]))]
    if i in (band[0], band[-1]):
        return np.nan
    below, above = spec[1 : band[0]], spec[band[-1] + 1 :]
    outside = max(below.max() if len(below) else -np.inf, above.max() if len(above) else -np.inf)
    # Hann side lobes are -31 dB (2.8 %): an in-band "peak" below 5 % of an out-of-band one is
    # leakage of that one, not an oscillation of its own.
    if np.isfinite(outside) and spec[i] < LEAKAGE_FRACTION * outside:
        return np.nan
    la, lb, lc = (np.log(spec[k] + 1e-300) for k in (i - 1, i, i + 1))
    den = la - 2 * lb + lc
    frac = 0.5 * (la - lc) / den if den < 0 else 0.0
    return float(freqs[i] + frac * (freqs[1] - freqs[0]))


def dominant_frequencies(
    xs: list[np.ndarray], dt: float, f_min: float, f_max: float
) -> list[float]:
    """dominant_frequency of each series in xs; the series of equal length (a window's four y_c
    series, resampled over the span both streams cover) detrended and transformed together:
    one rfft call of a (k, nfft) batch instead of k, and one pass of each step over the batch
    (a window spent more on the calls' overhead than on the transforms). Row by row the same
    arithmetic as dominant_frequency (tests/unit/leaf_lab/compare/test_compare_signals.py)."""
    out = [np.nan] * len(xs)
    by_len: dict[int, list[int]] = {}
    for k, x in enumerate(xs):
        if len(x) >= MIN_SAMPLES:
            by_len.setdefault(len(x), []).append(k)
    for n, rows in by_len.items():
        if len(rows) == 1:
            out[rows[0]] = dominant_frequency(xs[rows[0]], dt, f_min, f_max)
            continue
        hann, nfft, freqs, band = _spectrum_plan(n, float(dt), float(f_min), float(f_max))
        x = np.stack([xs[k] for k in rows])
        tt = np.arange(n, dtype=float)
        tc = tt - tt.mean()
        xc = x - x.mean(axis=1, keepdims=True)
        # np.polyfit's line, as _slope: elementwise, not a BLAS product (its threads spin)
        slope = (tc * xc).sum(axis=1) / np.dot(tc, tc)
        y = xc - slope[:, None] * tc
        flat = np.std(y, axis=1) < 1e-12 * np.maximum(1.0, np.max(np.abs(x), axis=1))
        if len(band) < 3:
            continue
        spec = np.abs(np.fft.rfft(y * hann, nfft, axis=1))
        for r, k in enumerate(rows):
            if not flat[r]:
                out[k] = _peak(spec[r], freqs, band)
    return out


def damping_ratio(x: np.ndarray, dt: float, f_hz: float, min_rel_amplitude: float = 0.02) -> float:
    """Damping ratio from the logarithmic decrement of the half-cycle amplitudes of x.

    Half-cycle amplitude = |extremum_k - extremum_{k-1}| (peak to adjacent trough), so a constant
    offset or a slow equilibrium does not bias it; ln(amplitude) is fitted linearly in time,
    slope -sigma, and zeta = sigma / sqrt(omega_d^2 + sigma^2). A steady oscillation gives ~0, a
    growing one a negative value. NaN with fewer than 3 half cycles above the noise."""
    if not np.isfinite(f_hz) or f_hz <= 0 or len(x) < MIN_SAMPLES:
        return np.nan
    dist = max(1, int(0.6 / (f_hz * dt)))  # extrema at least ~0.6 period apart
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
    sigma = -_slope(tmid[keep], np.log(amp[keep]))
    wd = 2 * np.pi * f_hz
    return float(sigma / np.sqrt(wd * wd + sigma * sigma))
