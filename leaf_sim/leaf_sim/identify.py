"""Parameter identification from a drop test (paper Fig. 5): frequency, log decrement -> R, and
a least-squares fit of Kt (and R, optionally E or d through the beam solver) to the record.

The record is a time series of the leaf angle phi or of the lamina centre's vertical position
yC (Eq. 5), as the tracker produces it, starting at release (t = 0, at rest).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from leaf_sim.assemble import k_eff, leaf_equilibrium
from leaf_sim.errors import ModelError
from leaf_sim.params import ContactParams, LeafParams, PairParams, ThetaE, WindParams

QUANTITIES = ("phi", "y_c")


@dataclass(frozen=True)
class DropFit:
    kt_nm_per_rad: float
    kt_std: float
    damping_nms_per_rad: float
    damping_std: float
    frequency_hz: float  # damped frequency of the record (zero crossings)
    log_decrement: float
    damping_ratio: float  # from the log decrement
    residual_rms: float  # in the unit of the record (rad or m)
    extra_name: str | None = None  # "e_pa" or "d_m" when fitted
    extra_value: float = float("nan")
    extra_std: float = float("nan")
    offset: float = 0.0  # fitted record offset (fit_offset=True), unit of the record
    offset_std: float = float("nan")
    success: bool = True
    message: str = ""


def _check_record(t_s, x) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t_s, dtype=float).reshape(-1)
    x = np.asarray(x, dtype=float).reshape(-1)
    if t.size < 20 or t.shape != x.shape:
        raise ModelError(
            f"drop record: t_s and values need equal length >= 20, got {t.shape} and {x.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ModelError("drop record: t_s and values must be finite (drop lost samples first)")
    if np.any(np.diff(t) <= 0):
        raise ModelError("drop record: t_s must be strictly increasing")
    return t, x


def _equilibrium_level(x: np.ndarray) -> float:
    """Mean of the last 20 % of the record (the oscillation has decayed there)."""
    return float(np.mean(x[int(0.8 * x.size) :]))


def _smoothed(x: np.ndarray) -> np.ndarray:
    """Savitzky-Golay (cubic, ~1 % of the record): tracker noise must not make extra peaks."""
    from scipy.signal import savgol_filter

    win = max(7, (x.size // 100) | 1)
    return savgol_filter(x, win, 3) if x.size > win else x


def _crossings(z: np.ndarray) -> np.ndarray:
    """Indices i where z crosses 0 between i and i+1, with a hysteresis band of 2 % of max|z|."""
    band = 0.02 * float(np.max(np.abs(z)))
    state = 0
    out = []
    for i in range(z.size):
        if z[i] > band and state <= 0:
            if state < 0:
                j = i
                while j > 0 and z[j - 1] > 0:
                    j -= 1
                out.append(max(j - 1, 0))
            state = 1
        elif z[i] < -band and state >= 0:
            if state > 0:
                j = i
                while j > 0 and z[j - 1] < 0:
                    j -= 1
                out.append(max(j - 1, 0))
            state = -1
    return np.array(out, dtype=int)


def natural_frequency_hz(t_s, x) -> float:
    """Damped frequency from the mean spacing of crossings of the final level."""
    t, x = _check_record(t_s, x)
    xs = _smoothed(x)
    z = xs - _equilibrium_level(xs)
    idx = _crossings(z)
    if idx.size < 3:
        raise ModelError(
            "drop record: fewer than 3 crossings of the rest level; record longer "
            "or less damped needed"
        )
    tc = t[idx] - z[idx] * (t[idx + 1] - t[idx]) / (z[idx + 1] - z[idx])
    return 0.5 / float(np.mean(np.diff(tc)))


def log_decrement(t_s, x) -> tuple[float, float]:
    """(delta, zeta): delta from a fit of ln|extremum| over half cycles, zeta = d/sqrt(4pi^2+d^2).

    Using all extrema (both signs, half-cycle steps) doubles the data over successive maxima."""
    t, x = _check_record(t_s, x)
    xs = _smoothed(x)
    z = xs - _equilibrium_level(xs)
    ext = [
        i
        for i in range(1, z.size - 1)
        if abs(z[i]) >= abs(z[i - 1]) and abs(z[i]) > abs(z[i + 1]) and np.sign(z[i]) != 0
    ]
    # keep one extremum per half cycle: the largest between sign changes
    peaks: list[float] = []
    sign = 0.0
    for i in ext:
        if np.sign(z[i]) != sign:
            peaks.append(abs(z[i]))
            sign = np.sign(z[i])
        else:
            peaks[-1] = max(peaks[-1], abs(z[i]))
    amp = np.array(peaks)
    if amp.size:  # stop at the first peak lost in the noise (below 5 % of the first)
        cut = np.flatnonzero(amp < 0.05 * amp[0])
        amp = amp[: cut[0]] if cut.size else amp
    if amp.size < 3:
        raise ModelError("drop record: fewer than 3 oscillation peaks for the log decrement")
    slope = np.polyfit(np.arange(amp.size), np.log(amp), 1)[0]
    delta = -2.0 * slope  # per full cycle
    return float(delta), float(delta / math.sqrt(4 * math.pi**2 + delta**2))


def drop_pair(leaf: LeafParams, g: float) -> PairParams:
    """The drop test's set-up: the leaf alone (on both sides, contact off), no wind, no load."""
    return PairParams(
        natural=leaf,
        artificial=leaf,
        gravity_mps2=g,
        start="unloaded",
        wind=WindParams(speed_mps=0.0, gust_amplitude=0.0),
        contact=ContactParams(enabled=False),
    )


def simulate_drop(
    leaf: LeafParams,
    t_s,
    *,
    g: float = 9.806,
    quantity: str = "phi",
    phi_start_rad: float | None = None,
) -> np.ndarray:
    """Eq. 1 for one leaf released at rest from phi_start (default phi0: unloaded)."""
    from leaf_sim.solver import simulate

    if quantity not in QUANTITIES:
        raise ModelError(f"quantity = {quantity!r}; allowed {list(QUANTITIES)}")
    t = np.asarray(t_s, dtype=float)
    if leaf.damping_nms_per_rad is None:
        raise ModelError("simulate_drop: leaf.damping_nms_per_rad must be set")
    pair = drop_pair(leaf, g)
    phi_s = leaf.theta_e.phi0_rad if phi_start_rad is None else float(phi_start_rad)
    dt = float(np.min(np.diff(t))) if t.size > 1 else 1e-3
    res = simulate(
        pair,
        float(t[-1]),
        y0=np.array([phi_s, phi_s, 0.0, 0.0]),
        output_dt_s=min(dt, 1e-3),
        rtol=1e-8,
        atol=1e-10,
    )
    if not res.ok:
        raise ModelError(f"drop simulation failed: {res.message}")
    col = res.phi[:, 0] if quantity == "phi" else res.y_c[:, 0]
    return np.interp(t, res.t_s, col)


def fit_drop(
    t_s,
    values,
    leaf: LeafParams,
    *,
    quantity: str = "phi",
    g: float = 9.806,
    phi_start_rad: float | None = None,
    stiffness_model: Callable[[float], tuple[float, ThetaE]] | None = None,
    extra_name: str | None = None,
    extra_guess: float | None = None,
    fit_offset: bool = False,
) -> DropFit:
    """Fit Kt and R (or, with stiffness_model, a material/geometry value such as E or d and R).

    leaf supplies m, l, lP and thetaE(phi); its Kt/R are not used except as fallbacks.
    stiffness_model(x) -> (Kt, thetaE) maps the extra parameter (e.g. E_PET from the NMSA).
    fit_offset: also fit a constant offset of the record (a tracker whose origin is not O).
    Uncertainties are 1-sigma from the Jacobian at the optimum: cov = s^2 (J^T J)^-1.
    """
    t, x = _check_record(t_s, values)
    if quantity not in QUANTITIES:
        raise ModelError(f"quantity = {quantity!r}; allowed {list(QUANTITIES)}")
    if stiffness_model is not None and (extra_name is None or extra_guess is None):
        raise ModelError("fit_drop: stiffness_model needs extra_name and extra_guess")
    f_hz = natural_frequency_hz(t, x)
    delta, zeta = log_decrement(t, x)
    # initial guess: K_eff from the damped frequency, gravity stiffening removed at phi_eq
    jt = leaf.jt_kgm2
    omega_n = 2 * math.pi * f_hz / math.sqrt(max(1e-9, 1 - zeta**2))
    grav = k_eff(leaf, g, leaf_equilibrium(leaf, g)) - leaf.kt_nm_per_rad
    kt0 = max(jt * omega_n**2 - grav, 0.1 * jt * omega_n**2)
    r0 = max(2 * zeta * math.sqrt(jt * omega_n**2 * jt), 1e-9)

    def make(p: np.ndarray) -> LeafParams:
        r = math.exp(p[1])
        if stiffness_model is None:
            return dataclasses.replace(leaf, kt_nm_per_rad=math.exp(p[0]), damping_nms_per_rad=r)
        kt, te = stiffness_model(math.exp(p[0]))
        return dataclasses.replace(leaf, kt_nm_per_rad=kt, theta_e=te, damping_nms_per_rad=r)

    def residual(p: np.ndarray) -> np.ndarray:
        sim = simulate_drop(make(p), t, g=g, quantity=quantity, phi_start_rad=phi_start_rad)
        return sim + (p[2] if fit_offset else 0.0) - x

    p0 = np.array([math.log(kt0 if stiffness_model is None else extra_guess), math.log(r0)])
    # bounded (a factor e^3 either way of the guess): wild trial steps would make Eq. 1 stiff
    lo, hi, scale = p0 - 3.0, p0 + 3.0, np.array([0.1, 0.3])
    if fit_offset:
        span = float(np.ptp(x))
        off0 = float(x[0]) - float(
            simulate_drop(make(p0), t[:2], g=g, quantity=quantity, phi_start_rad=phi_start_rad)[0]
        )
        p0 = np.append(p0, off0)
        lo, hi = np.append(lo, off0 - 10 * span - 1.0), np.append(hi, off0 + 10 * span + 1.0)
        scale = np.append(scale, 0.1 * span)
    sol = least_squares(residual, p0, method="trf", bounds=(lo, hi), x_scale=scale)
    n, k = x.size, p0.size
    s2 = float(sol.fun @ sol.fun) / max(1, n - k)
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
        sd = np.sqrt(np.diag(cov))
    except np.linalg.LinAlgError:
        sd = np.full(k, np.nan)
    best = make(sol.x)
    kt_std = best.kt_nm_per_rad * sd[0] if stiffness_model is None else float("nan")
    extra_val = math.exp(sol.x[0]) if stiffness_model is not None else float("nan")
    extra_sd = extra_val * sd[0] if stiffness_model is not None else float("nan")
    if stiffness_model is not None:
        # Kt uncertainty through the model's local slope
        h = 1e-3
        k_hi = stiffness_model(extra_val * (1 + h))[0]
        k_lo = stiffness_model(extra_val * (1 - h))[0]
        kt_std = abs(k_hi - k_lo) / (2 * h) * sd[0]
    return DropFit(
        kt_nm_per_rad=best.kt_nm_per_rad,
        kt_std=float(kt_std),
        damping_nms_per_rad=float(best.damping_nms_per_rad),
        damping_std=float(best.damping_nms_per_rad * sd[1]),
        frequency_hz=f_hz,
        log_decrement=delta,
        damping_ratio=zeta,
        residual_rms=math.sqrt(float(np.mean(sol.fun**2))),
        extra_name=extra_name,
        extra_value=extra_val,
        extra_std=extra_sd,
        offset=float(sol.x[2]) if fit_offset else 0.0,
        offset_std=float(sd[2]) if fit_offset else float("nan"),
        success=bool(sol.success),
        message=str(sol.message),
    )


def petiole_stiffness_model(leaf: LeafParams, which: str, g: float = 9.806):
    """stiffness_model for fit_drop: 'e_pa' or 'd_m' of this leaf's petiole through the NMSA."""
    from leaf_sim.lumped_stiffness import petiole_lumped

    if which not in ("e_pa", "d_m"):
        raise ModelError(f"which = {which!r}; allowed 'e_pa' or 'd_m'")
    kind = leaf.petiole.get("kind", leaf.name)
    if kind == "artificial" and which == "d_m":
        raise ModelError("the artificial petiole has no diameter d; fit 'e_pa'")

    def model(x: float) -> tuple[float, ThetaE]:
        items = dict(leaf.petiole)
        items[which] = float(x)
        res = petiole_lumped(
            kind, leaf.mass_kg, leaf.lever_m, leaf.petiole_chord_m, tuple(sorted(items.items())), g
        )
        if res is None:
            raise ModelError("fitting E or d needs the beam solver leaf_sim.petiole")
        kt, phi0, coeffs, rng = res
        return kt, ThetaE(phi0, coeffs, rng)

    return model
