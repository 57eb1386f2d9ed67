"""Free-stream turbulence u'(t) with a stated spectrum, as a smooth sum of sinusoids.

The one-sided longitudinal spectra (Taylor's frozen turbulence, n = f L / U, L the integral
length scale, sigma = intensity * U; both integrate to sigma^2 over 0..inf and have S(0) =
4 sigma^2 L / U, i.e. integral time scale L / U):

    von Karman:  S(f) = 4 sigma^2 (L/U) / (1 + 70.8 n^2)^(5/6)
    Kaimal:      S(f) = 4 sigma^2 (L/U) / (1 + 6 n)^(5/3)          (IEC 61400-1 form, L = L_k)

Synthesis (Shinozuka's spectral representation): the band [f_lo, f_hi] is cut into n_modes
log-spaced bins; bin k gets one cosine at a frequency drawn uniformly inside the bin, amplitude
sqrt(2 * integral of S over the bin) and a uniform random phase. The signal is analytic and
C-infinity in t (no interpolation kinks for the integrator: a gust table interpolated at 500 Hz
made an implicit solver crawl), costs n_modes cosines per right-hand-side call, and its variance
over a long record is exactly the integral of S over the band. The part of the spectrum above
f_hi (eddies much smaller than the lamina, which it averages out) is not resolved:
`resolved_fraction` says how much of sigma^2 the band holds; the signal's std is
sigma * sqrt(resolved_fraction), never scaled up to pretend otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leaf_sim.errors import ModelError

SPECTRA = ("von_karman", "kaimal")
F_LO_HZ = 1e-3  # below: a drift slower than any run (< 0.05 % of sigma^2 for L/U < 0.1 s)


def spectrum_psd(
    f_hz, spectrum: str, sigma_mps: float, length_m: float, mean_speed_mps: float
) -> np.ndarray:
    """One-sided PSD S(f) [m^2/s^2/Hz] of the longitudinal velocity fluctuation."""
    f = np.asarray(f_hz, dtype=float)
    tau = length_m / mean_speed_mps  # integral time scale [s]
    n = f * tau
    if spectrum == "von_karman":
        shape = 1.0 / (1.0 + 70.8 * n * n) ** (5.0 / 6.0)
    elif spectrum == "kaimal":
        shape = 1.0 / (1.0 + 6.0 * n) ** (5.0 / 3.0)
    else:
        raise ModelError(f"turbulence spectrum {spectrum!r}: allowed {', '.join(SPECTRA)}")
    return 4.0 * sigma_mps**2 * tau * shape


def _band_integral(spectrum: str, tau: float, f0: float, f1: float) -> float:
    """Integral of S/sigma^2 over [f0, f1], in the substitution x = ln f (smooth integrand)."""
    x = np.linspace(math.log(f0), math.log(f1), 65)
    f = np.exp(x)
    y = spectrum_psd(f, spectrum, 1.0, tau, 1.0) * f  # L = tau, U = 1: same n = f tau
    return float(np.trapezoid(y, x))


@dataclass(frozen=True)
class TurbulenceModes:
    """omega [rad/s], amplitude [m/s], phase [rad] per cosine: u(t) = sum a cos(w t + p)."""

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    sigma_mps: float  # intensity * U, the std of the full spectrum
    resolved_fraction: float  # integral of S over the band / sigma^2

    @property
    def std_mps(self) -> float:
        """The signal's std over a long record: sqrt(sum a^2 / 2)."""
        return float(math.sqrt(np.sum(self.amplitude**2) / 2.0))

    def __call__(self, t_s) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        return np.cos(np.outer(t, self.omega) + self.phase) @ self.amplitude


def modes(
    intensity: float,
    length_scale_m: float,
    mean_speed_mps: float,
    *,
    spectrum: str = "von_karman",
    seed: int = 0,
    cutoff_hz: float = 50.0,
    n_modes: int = 64,
) -> TurbulenceModes:
    """The seeded modes of u'(t) for turbulence intensity sigma/U at mean speed U."""
    checks = (
        ("turbulence intensity", intensity, 0.0, 1.0, ""),
        ("turbulence length scale", length_scale_m, 1e-3, 1e3, "m"),
        ("turbulence cutoff", cutoff_hz, 0.1, 1e3, "Hz"),
        ("mean wind speed", mean_speed_mps, 0.0, 60.0, "m/s"),
    )
    for name, val, lo, hi, unit in checks:
        if not (isinstance(val, (int, float)) and math.isfinite(val) and lo <= val <= hi):
            raise ModelError(f"{name} = {val!r} {unit}: allowed {lo:g}..{hi:g} {unit}")
    if spectrum not in SPECTRA:
        raise ModelError(f"turbulence spectrum {spectrum!r}: allowed {', '.join(SPECTRA)}")
    if not (isinstance(n_modes, (int, np.integer)) and 4 <= n_modes <= 4096):
        raise ModelError(f"turbulence modes = {n_modes!r}: allowed an integer 4..4096")
    if not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2**63):
        raise ModelError(f"turbulence seed = {seed!r}: allowed an integer >= 0")
    sigma = intensity * mean_speed_mps
    empty = np.zeros(0)
    if sigma == 0.0:
        return TurbulenceModes(empty, empty, empty, 0.0, 1.0)
    tau = length_scale_m / mean_speed_mps
    edges = np.geomspace(F_LO_HZ, cutoff_hz, n_modes + 1)
    var = np.array([_band_integral(spectrum, tau, a, b) for a, b in zip(edges[:-1], edges[1:])])
    rng = np.random.default_rng(int(seed))
    f = edges[:-1] + rng.random(n_modes) * np.diff(edges)
    phase = rng.random(n_modes) * 2.0 * math.pi
    amp = sigma * np.sqrt(2.0 * var)
    return TurbulenceModes(2.0 * math.pi * f, amp, phase, sigma, float(var.sum()))
