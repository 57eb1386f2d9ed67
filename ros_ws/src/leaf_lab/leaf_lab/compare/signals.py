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


@lru_cache(maxsize=64)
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


# The fast read of the 8x spectrum (dominant_frequencies): a 2x-padded rfft (every 4th bin of
# the 8x grid), then the 8x bins within one 2x bin of its largest in-band value evaluated
# directly (9 bins, a DFT at those frequencies only). Exact as long as the 8x maximum is in
# that neighbourhood: it is when no other 2x peak, and nothing within one 2x bin of a band edge,
# comes within ZOOM_REL of the largest (a peak keeps >= 96 % of its height half a 2x bin away:
# Hann, 2x padding), and the leakage test is decided unless the peak is within 1 / ZOOM_REL of
# its threshold; otherwise the whole 8x spectrum, as dominant_frequency.
ZOOM_STEP = 4  # 8x bins per 2x bin
ZOOM_REL = 0.9


@lru_cache(maxsize=64)
def _zoom_plan(n: int, dt: float, f_min: float, f_max: float):
    """The 2x grid's bins of each part of the 8x spectrum of n samples, and the tables of the
    direct 8x evaluation (None when the band is too close to the spectrum's ends for it)."""
    _, nfft, _, band = _spectrum_plan(n, dt, f_min, f_max)
    if len(band) < 3:
        return None
    b0, b1 = int(band[0]), int(band[-1])
    k = ZOOM_STEP * np.arange(nfft // ZOOM_STEP // 2 + 1)
    j_in = np.flatnonzero((k >= b0) & (k <= b1))
    j_edge = np.flatnonzero((np.abs(k - b0) <= ZOOM_STEP) | (np.abs(k - b1) <= ZOOM_STEP))
    if len(j_in) < 3:
        return None
    # outside the band: 2x bins 1 .. below, above .. end (slices: a fancy index of the ~1700
    # columns cost more than the transform)
    below, above = slice(1, int(j_in[0]) if len(j_in) else 1), slice(int(j_in[-1]) + 1, None)
    if below.stop <= 1 and above.start >= len(k):
        return None
    band_2x = slice(int(j_in[0]), int(j_in[-1]) + 1)
    twiddle, steps, table = _direct_tables(nfft)
    for a in (j_in, j_edge):
        a.flags.writeable = False
    return j_in, band_2x, below, above, j_edge, twiddle, steps[:n], table[:n]


@lru_cache(maxsize=4)
def _direct_tables(nfft: int):
    """The 8x grid's twiddles W^m = exp(-2 pi i m / nfft) and, for the direct bins, W^(q n) for
    q = 0..8 and every sample n of the longest series this grid serves (nfft / 8 of them; a
    shorter series uses the first rows): per grid, not per series length, since the window's
    length changes from tick to tick (a plan per length was rebuilt at most ticks live)."""
    twiddle = np.exp(-2j * np.pi * np.arange(nfft) / nfft)
    steps = np.arange(nfft // 8)
    # as the right factor of one product (n x 9)
    table = np.ascontiguousarray(
        twiddle[(np.arange(2 * ZOOM_STEP + 1)[:, None] * steps[None, :]) % nfft].T
    )
    for a in (twiddle, steps, table):
        a.flags.writeable = False
    return twiddle, steps, table


def _zoom_peaks(coarse: np.ndarray, yw: np.ndarray, zoom, band: np.ndarray, freqs) -> list:
    """dominant_frequency of each row of yw from its 2x spectrum (the rows of `coarse`) and 9
    direct 8x bins; None for a row that this does not decide (see ZOOM_REL)."""
    j_in, band_2x, below, above, j_edge, twiddle, steps, table = zoom
    b0, b1 = int(band[0]), int(band[-1])
    v = coarse[:, band_2x]
    m = np.argmax(v, axis=1)
    rows = np.arange(len(v))
    top = v[rows, m]
    j = j_in[m]
    # the 9 8x bins read: those within one 2x bin of the maximum; at a band edge the 9 from
    # the edge on (a maximum on the edge is NaN, whatever the rest)
    low, high_edge = ZOOM_STEP * (j - 1) < b0, ZOOM_STEP * (j + 1) > b1
    k0 = np.where(low, b0, np.where(high_edge, b1 - 2 * ZOOM_STEP, ZOOM_STEP * (j - 1)))
    at_edge = low | high_edge
    # away from the edges: nothing near one (or beyond it) about as high as the maximum
    clear = at_edge | (coarse[:, j_edge].max(axis=1) < ZOOM_REL * top)
    high = v >= ZOOM_REL * top[:, None]
    # X[k0 + q] = sum_n yw[n] W^(k0 n) W^(q n), q = 0..8, every row in one product
    u = yw * twiddle[(k0[:, None] * steps[None, :]) % len(twiddle)]
    fine = np.abs(u @ table)
    outside = np.maximum(
        coarse[:, below].max(axis=1, initial=-np.inf),
        coarse[:, above].max(axis=1, initial=-np.inf),
    )
    out: list = [None] * len(v)
    for r in rows.tolist():
        if not clear[r]:
            continue
        # the values about as high as the maximum must be one run next to it, within the 8x
        # bins read (else another peak, or a broad one, might hold the 8x maximum)
        lo = hi = mr = int(m[r])
        row = high[r]
        while lo > 0 and row[lo - 1]:
            lo -= 1
        while hi < len(row) - 1 and row[hi + 1]:
            hi += 1
        if np.count_nonzero(row) != hi - lo + 1 or lo < mr - 1 or hi > mr + 1:
            continue
        f = fine[r]
        q = int(np.argmax(f))
        i = int(k0[r]) + q
        if at_edge[r] and i in (b0, b1):
            out[r] = np.nan  # the maximum on the band's edge, as the whole spectrum's
            continue
        if not 0 < q < len(f) - 1 or (at_edge[r] and hi > lo):
            continue  # the 8x maximum may lie beyond the bins read
        if f[q] < LEAKAGE_FRACTION * outside[r]:
            out[r] = np.nan  # the 8x outside is at least the 2x one
            continue
        if f[q] < LEAKAGE_FRACTION * outside[r] / ZOOM_REL:
            continue  # the 8x outside might still be above the threshold
        la, lb, lc = (np.log(f[k] + 1e-300) for k in (q - 1, q, q + 1))
        den = la - 2 * lb + lc
        frac = 0.5 * (la - lc) / den if den < 0 else 0.0
        out[r] = float(freqs[i] + frac * (freqs[1] - freqs[0]))
    return out


def dominant_frequencies(
    xs: list[np.ndarray], dt: float, f_min: float, f_max: float
) -> list[float]:
    """dominant_frequency of each series in xs; the series of equal length (a window's four y_c
    series, resampled over the span both streams cover) detrended and transformed together,
    each 8x spectrum read from a 2x one and 9 of its own bins where that decides it (ZOOM_REL;
    the four 8x FFTs were a quarter of a window's CPU). The same values as dominant_frequency
    (tests/unit/leaf_lab/compare/test_compare_signals.py, on signals of other kinds)."""
    out = [np.nan] * len(xs)
    by_len: dict[int, list[int]] = {}
    for k, x in enumerate(xs):
        if len(x) >= MIN_SAMPLES:
            by_len.setdefault(len(x), []).append(k)
    for n, rows in by_len.items():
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
        yw = y * hann
        zoom = _zoom_plan(n, float(dt), float(f_min), float(f_max))
        fast = [None] * len(rows)
        if zoom:
            coarse = np.abs(np.fft.rfft(yw, nfft // ZOOM_STEP, axis=1))
            fast = _zoom_peaks(coarse, yw, zoom, band, freqs)
        for r, k in enumerate(rows):
            if flat[r]:
                continue
            f = fast[r]
            out[k] = _peak(np.abs(np.fft.rfft(yw[r], nfft)), freqs, band) if f is None else f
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
