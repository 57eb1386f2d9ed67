"""Live stepping of the flexible-lamina model (leaf_sim.flex_solver) for sim_node and LiveSim.

FlexStepper has the rigid Stepper's interface (advance in chunks, sample on a grid, change mu,
kappa and the wind from now on without a restart) on leaf_sim.flexible's equations, through
flex_solver's public API (build, start_state, observe) and flex_integrator's compiled loop.

Besides the flexible observables (gaps along the laminae, contact flags, the laminae's shape)
every sample carries the rigid model's quantities (theta_e, gamma, y_c, psi, Eq. 2 moment,
gap_m, contact force) evaluated on the *rigid reference* of each leaf -- the straight line from
the petiole apex at theta_E(phi) -- which is what the flexible model's petiole contact uses:
gap_m is then the petioles' Eq. 3-4 gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leaf_sim import dynamics as d
from leaf_sim import flex_integrator as fi
from leaf_sim import flex_solver as fs
from leaf_sim.errors import ModelError
from leaf_sim.params import PairParams
from leaf_sim.solver import ContactEventData, Stepper, _as_series, _status

LOCATION_NAMES = {fi.LOC_PETIOLE: "petiole", fi.LOC_LAMINA: "lamina", fi.LOC_TIP: "tip"}


@dataclass(frozen=True)
class LocatedEvent(ContactEventData):
    """A contact event of the flexible model: where it happened (petiole | lamina | tip) and,
    along the laminae, the arc position on the artificial lamina from its base [m]."""

    location: str = "unknown"
    position_along_m: float = math.nan


class FlexStepper(Stepper):
    """Stepper on the flexible model (pair.lamina_model = 'flexible')."""

    def __init__(self, pair: PairParams, wind=None, y0: np.ndarray | None = None) -> None:
        if pair.lamina_model != "flexible":
            raise ModelError(f"lamina_model = {pair.lamina_model!r}: FlexStepper is flexible")
        self._pair0 = pair
        self._series = _as_series(wind)
        self._y0_override = None if y0 is None else np.asarray(y0, dtype=float).copy()
        self._ev = np.zeros((fs.EVENT_BUFFER, fi.EVENT_COLUMNS))
        self.reset()

    def _rebuild(self, keep_state: bool) -> None:
        m = fs.build(self._pair, self._series)
        if keep_state:
            old = self._m.p
            for o in (0, d.LEAF_BLOCK):
                m.p[o + d.L_BETA_FIX] = old[o + d.L_BETA_FIX]
            if not math.isnan(m.p[d.G_DIRFIX]):
                fs.freeze_wind_direction(m, self._y)
        else:
            if self._y0_override is None:
                y = fs.start_state(self._pair, m)
            else:
                y = self._y0_override.copy()
                if y.size != m.ny or not np.all(np.isfinite(y)):
                    raise ModelError(f"y0: need {m.ny} finite values (positions, then rates)")
            fs.freeze_wind_direction(m, y)
            self._y = y
            self.t = 0.0
            self._h = 1e-4
            self._rc = np.zeros((5, m.ny))
            self._t_last, self._h_last = 0.0, 0.0
            self.status, self.message = "ok", "ok"
        self._m = m
        # the rigid observables read the same packed parameters (layout of leaf_sim.dynamics)
        self._p, self._ts, self._us = m.p, m.ts, m.us

    @property
    def model(self) -> fs.FlexModel:
        return self._m

    @property
    def n_points(self) -> int:
        """Points per lamina in the shape (base, hinges, tip)."""
        return self._m.n + 2

    def _run(self, t_end: float, t_out: np.ndarray, y_out: np.ndarray):
        s, m = self._pair.solver, self._m
        code, t, y, h, n_out, n_ev, _, t_last, h_last = fi.integrate(
            self.t,
            self._y,
            self._h,
            t_end,
            t_out,
            y_out,
            m.p,
            m.ch,
            m.fp,
            m.ts,
            m.us,
            s.rtol,
            s.atol,
            s.max_step_s,
            50_000_000,
            self._ev,
            self._rc,
        )
        self._y, self.t, self._h = y, t, h
        if h_last > 0:
            self._t_last, self._h_last = t_last, h_last
        self.status, self.message = _status(code)
        if self.status != "ok":
            self.message = f"{self.message} at t = {t:.6g} s"
        return int(n_out), self._events(int(n_ev))

    def _events(self, n: int) -> list[LocatedEvent]:
        out = []
        s_a = self._m.station_s_a
        for row in self._ev[: min(n, self._ev.shape[0])]:
            loc, st = int(row[2]), int(row[3])
            along = float(s_a[st]) if loc != fi.LOC_PETIOLE and 0 <= st < s_a.size else math.nan
            out.append(
                LocatedEvent(
                    float(row[0]),
                    "impact" if row[1] > 0 else "separation",
                    float(row[5]),  # relative normal velocity at the contact point
                    float(row[6]),
                    location=LOCATION_NAMES.get(loc, "unknown"),
                    position_along_m=along,
                )
            )
        return out

    def sample_many(self, times) -> tuple[dict, list[ContactEventData]]:
        times = np.ascontiguousarray(times, dtype=float).reshape(-1)
        if times.size and (np.any(np.diff(times) < 0) or times[0] < self.t):
            raise ModelError(f"sample_many(): times must be increasing and >= t = {self.t!r} s")
        if not times.size or self.status != "ok":
            return {}, []
        y_out = np.full((times.size, self._m.ny), np.nan)
        n, events = self._run(float(times[-1]), times, y_out)
        return self.observe(times[:n], y_out[:n]), events

    def observe(self, t: np.ndarray, y: np.ndarray) -> dict:
        """Rigid-reference observables (LiveSim's columns) plus the flexible ones."""
        m = self._m
        flex = fs.observe(m, t, y)
        y4 = np.column_stack([flex["phi"], flex["phi_dot"]])
        obs = d.observe_many(t, y4, m.p, m.ts, m.us)
        return {
            "t_s": t,
            "phi": flex["phi"],
            "phi_dot": flex["phi_dot"],
            "theta_e": obs[:, d.O_TH_N : d.O_TH_A + 1],
            "gamma": obs[:, d.O_GAM_N : d.O_GAM_A + 1],
            "y_c": obs[:, d.O_YC_N : d.O_YC_A + 1],
            "x_c": obs[:, d.O_XC_N : d.O_XC_A + 1],
            "psi": obs[:, d.O_PSI_N : d.O_PSI_A + 1],
            "gap_m": obs[:, d.O_GAP],
            "contact_force_n": obs[:, d.O_FORCE],
            "wind_speed_mps": obs[:, d.O_WIND],
            "wind_moment_nm": obs[:, d.O_MW_N : d.O_MW_A + 1],
            "lamina_gap_min_m": flex["lamina_gap_min_m"],
            "lamina_gap_mean_m": flex["lamina_gap_mean_m"],
            "laminae_in_contact": flex["laminae_in_contact"],
            "petioles_in_contact": flex["petioles_in_contact"],
            "lamina_shape": flex["shape"],
        }

    def state_at(self, t_s: float | None = None) -> dict:
        t_s = self.t if t_s is None else float(t_s)
        if t_s == self.t or self._h_last == 0.0:
            if t_s != self.t:
                raise ModelError(f"state_at({t_s!r}): only t = {self.t!r} s is available")
            y = self._y.copy()
        elif self._t_last - 1e-12 <= t_s <= self.t + 1e-12:
            y = np.empty(self._m.ny)
            fi.dense_eval(self._rc, self._t_last, self._h_last, t_s, y)
        else:
            raise ModelError(
                f"state_at({t_s!r}): allowed {self._t_last:.6g}..{self.t:.6g} s (the last step);"
                " call advance_to first"
            )
        obs = self.observe(np.array([t_s]), y[None, :])
        return {k: v[0] for k, v in obs.items()}


def make_stepper(pair: PairParams, wind=None) -> Stepper:
    """The stepper of pair.lamina_model: the rigid Eq. 1-4 Stepper or FlexStepper."""
    return FlexStepper(pair, wind=wind) if pair.lamina_model == "flexible" else Stepper(pair, wind)
