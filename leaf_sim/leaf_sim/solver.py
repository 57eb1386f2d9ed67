"""One-shot ``simulate()`` for batch runs and a ``Stepper`` for live use (the sim node).

Both drive the same compiled integrator (leaf_sim.integrator). A numerical failure is reported
in ``status``/``message``; results up to the failure are kept.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from leaf_sim import assemble, validity
from leaf_sim import dynamics as d
from leaf_sim import integrator as integ
from leaf_sim.errors import ModelError
from leaf_sim.params import PairParams, check_range
from leaf_sim.wind import WindSeries

EVENT_BUFFER = 20000


@dataclass(frozen=True)
class ContactEventData:
    t_s: float
    kind: str  # "impact" | "separation"
    rel_velocity_rad_s: float  # d(delta)/dt, delta = gamma_N - gamma_A
    rel_velocity_mps: float  # the same times r_ref (|O C_A|)
    valid: bool = True  # False: outside the model's validity (leaf_sim.validity)


@dataclass
class SimResult:
    """Samples of a run; (N, 2) arrays have column 0 natural, 1 artificial. SI units, rad.

    theta_e apex angle; gamma angle of the lamina centre C seen from O (Eq. 4); y_c, x_c its
    position [m]; psi the angle of attack folded to [-pi/2, pi/2] (> 0: air on the lower face);
    gap_m = (gamma_A - gamma_N) |O C_A| (< 0: penetration); contact_force_n ~ Mc / |O C_A|;
    wind_moment_nm Eq. 2 per leaf.
    """

    t_s: np.ndarray
    phi: np.ndarray  # (N, 2): column 0 natural, 1 artificial
    phi_dot: np.ndarray
    theta_e: np.ndarray
    gamma: np.ndarray
    y_c: np.ndarray
    x_c: np.ndarray
    psi: np.ndarray
    gap_m: np.ndarray
    contact_force_n: np.ndarray
    wind_speed_mps: np.ndarray
    wind_moment_nm: np.ndarray
    events: list[ContactEventData] = field(default_factory=list)
    status: str = "ok"
    message: str = "ok"
    n_steps: int = 0
    valid_until_s: float = math.inf  # first sample outside the model's validity (inf: none)
    invalid_reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _as_series(wind) -> WindSeries | None:
    if wind is None or isinstance(wind, WindSeries):
        return wind
    if isinstance(wind, tuple) and len(wind) == 2:
        return WindSeries(np.asarray(wind[0]), np.asarray(wind[1]))
    raise ModelError(f"wind = {type(wind).__name__}: pass None, a WindSeries or (t_s, speed_mps)")


def _observables(t: np.ndarray, y: np.ndarray, p: np.ndarray, ts, us) -> dict[str, np.ndarray]:
    obs = d.observe_many(t, y, p, ts, us)
    return {
        "theta_e": obs[:, d.O_TH_N : d.O_TH_A + 1],
        "gamma": obs[:, d.O_GAM_N : d.O_GAM_A + 1],
        "y_c": obs[:, d.O_YC_N : d.O_YC_A + 1],
        "x_c": obs[:, d.O_XC_N : d.O_XC_A + 1],
        "psi": obs[:, d.O_PSI_N : d.O_PSI_A + 1],
        "gap_m": obs[:, d.O_GAP],
        "contact_force_n": obs[:, d.O_FORCE],
        "wind_speed_mps": obs[:, d.O_WIND],
        "wind_moment_nm": obs[:, d.O_MW_N : d.O_MW_A + 1],
    }


def _events(ev_t, ev_kind, ev_vel, n: int, r_ref: float) -> list[ContactEventData]:
    n = min(n, ev_t.size)
    return [
        ContactEventData(
            float(ev_t[i]),
            "impact" if ev_kind[i] > 0 else "separation",
            float(ev_vel[i]),
            float(ev_vel[i] * r_ref),
        )
        for i in range(n)
    ]


def _status(code: int) -> tuple[str, str]:
    if code in (integ.STATUS_OK, integ.STATUS_EVENT_OVERFLOW):
        return "ok", integ.STATUS_MESSAGES[code]
    return "failed", integ.STATUS_MESSAGES[code]


def run_settings(pair: PairParams, t_end_s, rtol, atol, max_step, output_dt_s):
    """(t_end, rtol, atol, max_step, output times) of a one-shot run, rigid or flexible: the
    pair's solver settings unless given, each checked against its range."""
    t_end = check_range("t_end_s", t_end_s, 0.0, 1e6, "s")
    s = pair.solver
    rtol = s.rtol if rtol is None else check_range("rtol", rtol, 1e-12, 1e-2)
    atol = s.atol if atol is None else check_range("atol", atol, 1e-15, 1e-2)
    max_step = s.max_step_s if max_step is None else check_range("max_step", max_step, 1e-6, 1.0)
    dt = (
        s.output_dt_s
        if output_dt_s is None
        else check_range("output_dt_s", output_dt_s, 1e-6, 10.0, "s")
    )
    n = int(math.floor(t_end / dt + 1e-9)) + 1
    t_out = np.arange(n) * dt
    if t_out[-1] < t_end - 1e-12:
        t_out = np.append(t_out, t_end)
    return t_end, rtol, atol, max_step, t_out


def simulate(
    pair: PairParams,
    t_end_s: float,
    *,
    wind=None,
    rtol: float | None = None,
    atol: float | None = None,
    max_step: float | None = None,
    output_dt_s: float | None = None,
    y0: np.ndarray | None = None,
    max_steps: int = 5_000_000,
) -> SimResult:
    """Integrate the pair from its start state to t_end_s; samples every output_dt_s.

    wind: None (the pair's wind settings: constant or Eq. 8 gust), a WindSeries or a
    (t_s, speed_mps) tuple of measured samples. y0 overrides the start state
    [phi_N, phi_A, phi'_N, phi'_A].
    """
    _rigid_only(pair)
    t_end, rtol, atol, max_step, t_out = run_settings(
        pair, t_end_s, rtol, atol, max_step, output_dt_s
    )
    series = _as_series(wind)
    p, ts, us, nat, art = assemble.pack(pair, series)
    y = assemble.start_state(pair, p, nat, art) if y0 is None else _check_y0(y0)
    assemble.freeze_wind_direction(p, y)
    y_out = np.full((t_out.size, 4), np.nan)
    ev_t = np.empty(EVENT_BUFFER)
    ev_k = np.empty(EVENT_BUFFER, dtype=np.int64)
    ev_v = np.empty(EVENT_BUFFER)
    rc = np.zeros((5, 4))
    code, t, _, _, n_out, n_ev, n_steps, _, _ = integ.integrate(
        0.0,
        y,
        1e-4,
        t_end,
        t_out,
        y_out,
        p,
        ts,
        us,
        rtol,
        atol,
        max_step,
        max_steps,
        ev_t,
        ev_k,
        ev_v,
        rc,
    )
    status, message = _status(code)
    if status != "ok":
        message = f"{message} at t = {t:.6g} s"
    t_out, y_out = t_out[:n_out], y_out[:n_out]
    obs = _observables(t_out, y_out, p, ts, us)
    events = _events(ev_t, ev_k, ev_v, n_ev, p[d.G_RREF])
    bad, why = validity.first_invalid(y_out[:, :2], validity.ranges(pair))
    t_bad = math.inf
    if bad is not None:
        t_bad = float(t_out[bad])
        t_ok = float(t_out[bad - 1]) if bad > 0 else -math.inf  # the last sample known valid
        events = [dataclasses.replace(e, valid=e.t_s <= t_ok) for e in events]
    return SimResult(
        t_s=t_out,
        phi=y_out[:, :2].copy(),
        phi_dot=y_out[:, 2:].copy(),
        events=events,
        status=status,
        message=message,
        n_steps=int(n_steps),
        valid_until_s=t_bad,
        invalid_reason=why,
        **obs,
    )


def _rigid_only(pair: PairParams) -> None:
    """The rigid solver must not silently run a pair asked to be flexible."""
    if pair.lamina_model != "rigid":
        raise ModelError(
            f"lamina_model = {pair.lamina_model!r}: this solver is the rigid "
            "model; use leaf_sim.flex_solver.simulate_flexible (not yet in "
            "sim_node, sweep, drop_test, reproduce_paper)"
        )


def _check_y0(y0) -> np.ndarray:
    y = np.asarray(y0, dtype=float).reshape(-1)
    if y.size != 4 or not np.all(np.isfinite(y)):
        raise ModelError(f"y0 = {y0!r}: need 4 finite values [phi_N, phi_A, dphi_N, dphi_A]")
    return y


class Stepper:
    """Live integration: advance to 'now', sample, change mu/kappa/wind without restart.

    Parameter changes act from the current time on (the state is kept). Wind direction in the
    fixed convention is frozen at construction/reset unless set explicitly.
    """

    def __init__(self, pair: PairParams, wind=None, y0: np.ndarray | None = None) -> None:
        _rigid_only(pair)
        self._pair0 = pair
        self._series = _as_series(wind)
        self._y0_override = None if y0 is None else _check_y0(y0)
        self._ev = (
            np.empty(EVENT_BUFFER),
            np.empty(EVENT_BUFFER, dtype=np.int64),
            np.empty(EVENT_BUFFER),
        )
        self._no_t, self._no_y = np.empty(0), np.empty((0, 4))
        self.reset()

    # -- state ------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to t = 0 and the start state of the current parameters."""
        self._pair = getattr(self, "_pair", self._pair0)
        self._rebuild(keep_state=False)

    def _rebuild(self, keep_state: bool) -> None:
        p, ts, us, nat, art = assemble.pack(self._pair, self._series)
        if keep_state:
            p[d.L_BETA_FIX] = self._p[d.L_BETA_FIX]
            p[d.LEAF_BLOCK + d.L_BETA_FIX] = self._p[d.LEAF_BLOCK + d.L_BETA_FIX]
            if not math.isnan(p[d.G_DIRFIX]):
                assemble.freeze_wind_direction(p, self._y)
        else:
            y = (
                assemble.start_state(self._pair, p, nat, art)
                if self._y0_override is None
                else self._y0_override.copy()
            )
            assemble.freeze_wind_direction(p, y)
            self._y = y
            self.t = 0.0
            self._h = 1e-4
            self._rc = np.zeros((5, 4))
            self._t_last, self._h_last = 0.0, 0.0
            self.status, self.message = "ok", "ok"
        self._p, self._ts, self._us = p, ts, us

    @property
    def pair(self) -> PairParams:
        return self._pair

    @property
    def y(self) -> np.ndarray:
        return self._y.copy()

    def advance_to(self, t_s: float) -> list[ContactEventData]:
        """Integrate to t_s (>= t); returns the contact events on the way."""
        if self.status != "ok":
            return []
        t_s = float(t_s)
        if not math.isfinite(t_s) or t_s < self.t:
            raise ModelError(f"advance_to({t_s!r}): need a finite time >= t = {self.t!r} s")
        if t_s == self.t:
            return []
        return self._run(t_s, self._no_t, self._no_y)[1]

    def _run(self, t_end: float, t_out: np.ndarray, y_out: np.ndarray):
        """One compiled call to t_end, filling y_out at t_out; (n_out, events)."""
        s = self._pair.solver
        ev_t, ev_k, ev_v = self._ev  # reused: a live node calls this at ~1 kHz
        code, t, y, h, n_out, n_ev, _, t_last, h_last = integ.integrate(
            self.t,
            self._y,
            self._h,
            t_end,
            t_out,
            y_out,
            self._p,
            self._ts,
            self._us,
            s.rtol,
            s.atol,
            s.max_step_s,
            50_000_000,
            ev_t,
            ev_k,
            ev_v,
            self._rc,
        )
        self._y, self.t, self._h = y, t, h
        if h_last > 0:
            self._t_last, self._h_last = t_last, h_last
        self.status, self.message = _status(code)
        if self.status != "ok":
            self.message = f"{self.message} at t = {t:.6g} s"
        return int(n_out), _events(ev_t, ev_k, ev_v, n_ev, self._p[d.G_RREF])

    def sample_many(self, times) -> tuple[dict, list[ContactEventData]]:
        """As sample(), in one compiled call: the states at the increasing times come from the
        integrator's dense output (no step is clipped to a sample time), then one vectorised
        observation. On a solver failure only the times reached are returned."""
        times = np.ascontiguousarray(times, dtype=float).reshape(-1)
        if times.size and (np.any(np.diff(times) < 0) or times[0] < self.t):
            raise ModelError(f"sample_many(): times must be increasing and >= t = {self.t!r} s")
        if not times.size or self.status != "ok":
            return {}, []
        y_out = np.full((times.size, 4), np.nan)
        n, events = self._run(float(times[-1]), times, y_out)
        t_ok, y_ok = times[:n], y_out[:n]
        out = _observables(t_ok, y_ok, self._p, self._ts, self._us)
        out.update(t_s=t_ok, phi=y_ok[:, :2].copy(), phi_dot=y_ok[:, 2:].copy())
        return out, events

    def state_at(self, t_s: float | None = None) -> dict:
        """Quantities at t_s within the last accepted step (default: now)."""
        t_s = self.t if t_s is None else float(t_s)
        if t_s == self.t or self._h_last == 0.0:
            if t_s != self.t:
                raise ModelError(f"state_at({t_s!r}): only t = {self.t!r} s is available")
            y = self._y.copy()
        elif self._t_last - 1e-12 <= t_s <= self.t + 1e-12:
            y = np.empty(4)
            integ.dense_eval(self._rc, self._t_last, self._h_last, t_s, y)
        else:
            raise ModelError(
                f"state_at({t_s!r}): allowed {self._t_last:.6g}..{self.t:.6g} s (the last step);"
                " call advance_to first"
            )
        obs = _observables(np.array([t_s]), y[None, :], self._p, self._ts, self._us)
        out = {k: v[0] for k, v in obs.items()}
        out.update(t_s=t_s, phi=y[:2].copy(), phi_dot=y[2:].copy())
        return out

    def sample(self, times) -> tuple[dict, list[ContactEventData]]:
        """Advance through increasing times; return arrays of the state at each and the events."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if times.size and (np.any(np.diff(times) < 0) or times[0] < self.t):
            raise ModelError(f"sample(): times must be increasing and >= t = {self.t!r} s")
        rows, events = [], []
        for t in times:
            events += self.advance_to(t)
            rows.append(self.state_at(t))
        keys = rows[0].keys() if rows else []
        return {k: np.array([r[k] for r in rows]) for k in keys}, events

    # -- live parameter changes -------------------------------------------------------------
    def set_mu(self, mu: float) -> None:
        self._update({"mu": check_range("mu", mu, 0.05, 20.0)})

    def set_kappa(self, kappa: float) -> None:
        self._update({"kappa": check_range("kappa", kappa, 0.05, 20.0)})

    def set_wind(
        self,
        speed_mps: float | None = None,
        gust_amplitude: float | None = None,
        gust_period_s: float | None = None,
        direction_rad: float | None = None,
    ) -> None:
        """Change the model wind; a measured series, if any, is dropped by setting speed_mps."""
        upd = {}
        if speed_mps is not None:
            upd["wind.speed_mps"] = speed_mps
            self._series = None
        if gust_amplitude is not None:
            upd["wind.gust_amplitude"] = gust_amplitude
        if gust_period_s is not None:
            upd["wind.gust_period_s"] = gust_period_s
        if direction_rad is not None:
            upd["wind.direction_rad"] = direction_rad
        self._update(upd)

    def set_turbulence(
        self,
        intensity: float | None = None,
        length_scale_m: float | None = None,
        spectrum: str | None = None,
        cutoff_hz: float | None = None,
        seed: int | None = None,
    ) -> None:
        """Change the free-stream turbulence (leaf_sim.turbulence) from now on."""
        upd = {
            f"wind.turbulence_{k}": v
            for k, v in (
                ("intensity", intensity),
                ("length_scale_m", length_scale_m),
                ("spectrum", spectrum),
                ("cutoff_hz", cutoff_hz),
                ("seed", seed),
            )
            if v is not None
        }
        self._update(upd)

    def set_measured_wind(self, t_s, speed_mps) -> None:
        """Use measured samples (held at the ends) as U~(t) from now on."""
        self._series = WindSeries(np.asarray(t_s, dtype=float), np.asarray(speed_mps, float))
        self._rebuild(keep_state=True)

    def feed_wind(self, t_s: float, speed_mps: float, keep_s: float = 10.0) -> None:
        """Append one measured sample (live anemometer); keeps the last keep_s seconds."""
        t0 = self._series.t_s if self._series is not None else np.empty(0)
        u0 = self._series.speed_mps if self._series is not None else np.empty(0)
        if t0.size and t_s <= t0[-1]:
            raise ModelError(f"feed_wind: t_s = {t_s!r} not after the last sample {t0[-1]!r}")
        keep = t0 >= t_s - keep_s
        self.set_measured_wind(np.append(t0[keep], t_s), np.append(u0[keep], speed_mps))

    def _update(self, overrides: dict) -> None:
        if overrides:
            self._pair = self._pair.replace(overrides)
        self._rebuild(keep_state=True)
