"""Estimators of leaf_lab.compare.signals / events / outcome / series against known answers."""

import numpy as np
import pytest
from synth import leaf_motion

from leaf_lab.compare import signals
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.outcome import classify_window
from leaf_lab.compare.series import Series

DT = 0.002


@pytest.mark.parametrize("f", [1.3, 3.5, 4.0, 12.0])
def test_dominant_frequency(f):
    t = np.arange(0, 4, DT)
    # Tolerance 0.02 Hz: 4 s Hann window, 8x padding, parabolic peak interpolation.
    assert signals.dominant_frequency(
        np.sin(2 * np.pi * f * t) + 0.3 * t, DT, 0.5, 40
    ) == pytest.approx(f, abs=0.02)


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.12])
def test_damping_ratio_of_a_free_decay(zeta):
    t = np.arange(0, 4, DT)
    x = leaf_motion(t, 4.0, zeta, 0.01, -0.02)
    # Tolerance 10 %: discrete extrema at 2 ms and the amplitude proxy (peak-to-trough).
    assert signals.damping_ratio(x, DT, 4.0) == pytest.approx(zeta, rel=0.1)


def test_peak_outside_the_band_gives_no_frequency():
    t = np.arange(0, 8, DT)
    gust = np.sin(2 * np.pi * 0.5 * t)  # the Eq. 8 gust, below f_min = 1 Hz
    assert np.isnan(signals.dominant_frequency(gust, DT, 1.0, 40))
    assert signals.dominant_frequency(
        gust + 0.3 * np.sin(2 * np.pi * 4 * t), DT, 1.0, 40
    ) == pytest.approx(4.0, abs=0.02)


def test_damping_of_steady_oscillation_is_zero_and_flat_is_nan():
    t = np.arange(0, 4, DT)
    assert abs(signals.damping_ratio(np.cos(2 * np.pi * 4 * t), DT, 4.0)) < 1e-3
    assert np.isnan(signals.damping_ratio(np.zeros_like(t), DT, 4.0))
    assert np.isnan(signals.dominant_frequency(np.ones_like(t), DT, 0.5, 40))


@pytest.mark.parametrize("lag", [-0.042, 0.0, 0.0173, 0.06])
def test_cross_correlation_lag(lag):
    t = np.arange(0, 4, DT)
    model = np.sin(2 * np.pi * 4 * t) + 0.5 * np.sin(2 * np.pi * 5.3 * t)
    measured = np.sin(2 * np.pi * 4 * (t - lag)) + 0.5 * np.sin(2 * np.pi * 5.3 * (t - lag))
    est, corr = signals.cross_correlation_lag(model, measured, DT, 0.1)
    assert est == pytest.approx(lag, abs=0.001) and corr > 0.95


def test_uncorrelated_signals_give_no_lag():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=2000), rng.normal(size=2000)
    est, corr = signals.cross_correlation_lag(a, b, DT, 0.1)
    assert np.isnan(est) and corr < 0.3


def test_window_outcome_is_leaf_sims_classifier():
    # one classifier for model and measurement: the window adapter answers as
    # leaf_sim.outcome.classify, including for a repeated stamp (a duplicated frame) and NaN gaps
    from leaf_sim.outcome import classify

    t = np.arange(0, 2, 0.002)
    kw = dict(contact_gap_m=1e-3, flip_angle_rad=np.pi / 2)
    phi = np.full_like(t, -0.3)
    gap = np.maximum(0, 3e-3 * np.sin(2 * np.pi * 5 * t))
    cases = [
        (np.zeros_like(t), phi, "constant_contact"),
        (np.full_like(t, 5e-3), phi, "separated"),
        (gap, phi, "multiple_impacts"),
        (gap, np.linspace(-0.3, 2.0, len(t)), "flip"),
    ]
    for g, p, name in cases:
        assert classify_window(t, g, p, **kw) == (name, "leaf_sim")
        assert classify(t, g, p, **kw).name == name
    t2 = np.concatenate([t[:10], t[9:]])  # stamp 9 repeated
    g2 = np.concatenate([gap[:10], gap[9:]])
    g2[50] = np.nan
    assert classify_window(t2, g2, np.full_like(t2, -0.3), **kw) == (
        "multiple_impacts",
        "leaf_sim",
    )
    assert classify_window(t[:1], gap[:1], phi[:1], **kw) == ("", "none")


def test_series_sorts_late_rows_and_selects_windows():
    s = Series(("x",))
    for ti in (0.0, 0.1, 0.3):
        s.append(ti, ti * 10)
    s.all()
    s.append(0.2, 2.0)  # late message
    s.extend(np.array([0.4, 0.5]), np.array([4.0, 5.0]))
    got = s.between(0.15, 0.45)
    assert list(got["t"]) == [0.2, 0.3, 0.4] and list(got["x"]) == [2.0, 3.0, 4.0]
    with pytest.raises(CompareError, match="expected 1"):
        s.append(0.6, 1.0, 2.0)


def test_config_rejects_bad_values_with_the_bound():
    with pytest.raises(CompareError, match=r"window_s=0.1 is outside 0.5..600"):
        CompareConfig(window_s=0.1)
    with pytest.raises(CompareError, match="offset_mode='guess' is not one of fixed, estimate"):
        CompareConfig().replace(offset_mode="guess")
    with pytest.raises(CompareError, match="freq_min_hz"):
        CompareConfig(freq_min_hz=20.0, freq_max_hz=10.0)
    with pytest.raises(CompareError, match="unknown"):
        CompareConfig().replace(nope=1)


def _correlations_brute(a, b, kmax):
    """The normalised overlap correlation lag by lag, with numpy's direct np.correlate."""
    n = len(a)
    full = np.correlate(b, a, mode="full")  # full[n - 1 + k] = sum_j b[j + k] a[j]
    out = []
    for k in range(-kmax, kmax + 1):
        x, y = (a[: n - k], b[k:]) if k >= 0 else (a[-k:], b[: n + k])
        out.append(full[n - 1 + k] / np.sqrt(np.dot(x, x) * np.dot(y, y)))
    return np.array(out)


@pytest.mark.parametrize("n, kmax", [(2001, 50), (333, 166), (64, 7)])
def test_lag_correlations_equal_the_direct_sums(n, kmax):
    # a signal shape unlike the leaves': a chirp with a step and noise, odd lengths, the widest
    # lag range allowed (n // 2)
    rng = np.random.default_rng(n)
    t = np.arange(n) * DT
    a = np.sin(2 * np.pi * (2 + 3 * t) * t) + (t > t[n // 3]) + 0.2 * rng.normal(size=n)
    b = np.roll(a, 9) + 0.3 * rng.normal(size=n)
    a, b = a - a.mean(), b - b.mean()
    got = signals._lag_correlations(a, b, kmax)
    np.testing.assert_allclose(got, _correlations_brute(a, b, kmax), rtol=0, atol=1e-12)


def _frequency_reference(x, dt, f_min, f_max):
    """dominant_frequency as first written: np.polyfit detrend, the full spectrum's outside."""
    n = len(x)
    tt = np.arange(n)
    y = x - np.polyval(np.polyfit(tt, x, 1), tt)
    nfft = 8 * (1 << int(np.ceil(np.log2(n))))
    spec = np.abs(np.fft.rfft(y * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    band = np.flatnonzero((freqs >= f_min) & (freqs <= f_max))
    i = band[int(np.argmax(spec[band]))]
    if i in (band[0], band[-1]):
        return np.nan
    outside = np.concatenate([spec[1 : band[0]], spec[band[-1] + 1 :]])
    if spec[i] < signals.LEAKAGE_FRACTION * outside.max():
        return np.nan
    la, lb, lc = (np.log(spec[k] + 1e-300) for k in (i - 1, i, i + 1))
    den = la - 2 * lb + lc
    return freqs[i] + (0.5 * (la - lc) / den if den < 0 else 0.0) * (freqs[1] - freqs[0])


def test_frequency_and_damping_equal_the_polyfit_forms():
    rng = np.random.default_rng(3)
    for n in (1999, 2000, 517):
        t = np.arange(n) * DT
        # steep drift, two tones, noise: the detrend matters and the peak is not on a bin
        x = 0.4 * t + np.sin(2 * np.pi * 6.37 * t) + 0.4 * np.sin(2 * np.pi * 17.1 * t)
        x = x + 0.05 * rng.normal(size=n)
        got = signals.dominant_frequency(x, DT, 1.0, 40.0)
        assert got == pytest.approx(_frequency_reference(x, DT, 1.0, 40.0), rel=1e-12)
    t = np.arange(0, 4, DT)
    x = leaf_motion(t, 5.5, 0.07, 0.01, -0.02) + 1e-3 * t
    tm = np.sort(rng.uniform(0, 4, 9))
    amp = np.exp(-0.9 * tm) * (1 + 0.1 * rng.normal(size=9))
    assert signals._slope(tm, np.log(amp)) == pytest.approx(
        np.polyfit(tm, np.log(amp), 1)[0], rel=1e-12
    )
    assert signals.damping_ratio(x, DT, 5.5) == pytest.approx(0.07, rel=0.1)


def _other_signals(rng, n_series):
    """Series of kinds the comparison's own fixtures are not: damped tones with noise, two tones
    of about equal height, a 0.5 Hz gust with a small tone (leakage), white and brown noise,
    clipped impacts with a drift, a tracking gap bridged linearly with a restart jump, the
    rig's gust-modulated flapping; lengths 16-2600, other bands now and then."""
    for k in range(n_series):
        n = int(rng.integers(16, 2600))
        t = np.arange(n) * DT
        f = rng.uniform(0.3, 60)
        kind = k % 7
        if kind == 0:
            x = np.exp(-rng.uniform(0, 3) * t) * np.cos(2 * np.pi * f * t + rng.uniform(0, 6))
            x = x + rng.normal(0, rng.uniform(0, 0.5), n)
        elif kind == 1:
            x = np.cos(2 * np.pi * f * t)
            x = x + rng.uniform(0.8, 1.2) * np.cos(2 * np.pi * f * rng.uniform(0.8, 1.25) * t + 1)
        elif kind == 2:
            x = np.sin(2 * np.pi * 0.5 * t) + rng.uniform(0, 0.1) * np.cos(2 * np.pi * f * t)
        elif kind == 3:
            x = rng.normal(size=n) if k % 2 else np.cumsum(rng.normal(size=n))
        elif kind == 4:
            x = np.maximum(0, np.sin(2 * np.pi * f * t)) + 0.3 * t + rng.normal(0, 0.05, n)
        elif kind == 5:
            x = np.cos(2 * np.pi * f * t)
            i0 = int(rng.integers(0, n))
            i1 = min(n, i0 + int(rng.integers(0, n // 3 + 1)))
            if i1 > i0 + 1:
                x[i0:i1] = np.linspace(x[i0], x[i1 - 1], i1 - i0)
            x[int(rng.integers(0, n)) :] += rng.uniform(-1, 1)
        else:
            f = rng.uniform(4, 8)
            x = -0.02 + 0.01 * np.cos(2 * np.pi * f * t) * (1 + 0.3 * np.cos(np.pi * t))
            x = x + rng.normal(0, 3e-5, n)
        band = (1.0, 40.0) if k % 5 else (rng.uniform(0.05, 5), rng.uniform(6, 249))
        yield x, band


def test_batched_spectra_equal_the_whole_8x_spectrum():
    """dominant_frequencies (a window's series in one batch, each 8x spectrum read from a 2x one
    and 9 direct bins where that decides it) gives dominant_frequency's value (the whole 8x
    spectrum) on signals of other kinds, in batches of two of equal length."""
    rng = np.random.default_rng(21)
    nan = 0
    for x, (lo, hi) in _other_signals(rng, 280):
        xs = [x, x + rng.normal(0, 1e-3 * np.std(x) + 1e-12, len(x))]
        got = signals.dominant_frequencies(xs, DT, lo, hi)
        want = [signals.dominant_frequency(v, DT, lo, hi) for v in xs]
        nan += int(np.isnan(want[0]))
        np.testing.assert_allclose(got, want, rtol=1e-9, equal_nan=True)
    assert 40 < nan < 240  # NaN cases (leakage, edges, short, flat) and values both tested


def test_batched_spectra_take_the_2x_path_and_are_as_accurate(monkeypatch):
    """On the rig's kind of series the whole 8x spectrum is not computed at all, and the value
    is the known frequency as closely as the 8x spectrum's: tones of known frequency, damped,
    with noise."""
    full = []
    peak = signals._peak
    monkeypatch.setattr(signals, "_peak", lambda *a: full.append(1) or peak(*a))
    rng = np.random.default_rng(2)
    t = np.arange(2000) * DT
    for f in np.linspace(2.0, 35.0, 23):
        xs = [
            np.exp(-0.3 * t) * np.cos(2 * np.pi * f * t + p) + rng.normal(0, 0.05, len(t))
            for p in (0.0, 1.0, 2.0, 3.0)
        ]
        got = signals.dominant_frequencies(xs, DT, 1.0, 40.0)
        assert not full, f"{f} Hz: the whole 8x spectrum was computed"
        want = [signals.dominant_frequency(x, DT, 1.0, 40.0) for x in xs]
        full.clear()
        np.testing.assert_allclose(got, want, rtol=1e-9)
        assert np.max(np.abs(np.array(got) - f)) < 0.02  # 4 s of samples: bins of 0.03 Hz


def test_batched_spectra_equal_one_by_one():
    """dominant_frequencies (a window's four series in one batch) gives each series' own
    dominant_frequency: other lengths, noise, a gust, flat and short series in one call."""
    rng = np.random.default_rng(7)
    t = np.arange(0, 4.0, DT)
    xs = [
        np.cos(2 * np.pi * 5.3 * t) + rng.normal(0, 0.3, len(t)),
        np.exp(-0.8 * t) * np.sin(2 * np.pi * 17.1 * t + 1) + 0.4 * t,
        np.sin(2 * np.pi * 0.5 * t) + 0.01 * np.cos(2 * np.pi * 6 * t),  # leakage: NaN
        np.full(len(t), 0.3),  # flat: NaN
        np.cos(2 * np.pi * 6.2 * t[:900]),  # another length
        np.cos(2 * np.pi * 9.0 * t[:10]),  # too short: NaN
        rng.normal(0, 1, len(t)),
    ]
    got = signals.dominant_frequencies(xs, DT, 1.0, 40.0)
    want = [signals.dominant_frequency(x, DT, 1.0, 40.0) for x in xs]
    assert np.isnan(want[2]) and np.isnan(want[3]) and np.isnan(want[5])
    np.testing.assert_allclose(got, want, rtol=1e-9, equal_nan=True)


def test_batched_spectra_equal_the_whole_8x_spectrum_on_leaf_sims_motion():
    """The same on leaf_sim's own y_c (repeated impacts at 6 m/s: the maximum often sits on the
    band's low edge, next to the gust) in 4 s windows every 0.25 s."""
    from leaf_sim.params import load_pair
    from leaf_sim.solver import simulate

    res = simulate(
        load_pair().replace({"wind.speed_mps": 6.0, "mu": 0.6, "kappa": 1.0}), 6.5, output_dt_s=DT
    )
    for t0 in np.arange(1.0, 2.5, 0.25):
        k = (res.t_s >= t0) & (res.t_s <= t0 + 4.0)
        xs = [res.y_c[k, 0], res.y_c[k, 1], res.theta_e[k, 0], res.theta_e[k, 1]]
        got = signals.dominant_frequencies(xs, DT, 1.0, 40.0)
        want = [signals.dominant_frequency(x, DT, 1.0, 40.0) for x in xs]
        np.testing.assert_allclose(got, want, rtol=1e-9, equal_nan=True)
