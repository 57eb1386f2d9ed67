"""The flexible-lamina model (leaf_sim.flexible) as a library: build, start state, simulate.

``simulate_flexible(pair, t_end)`` mirrors leaf_sim.solver.simulate for ``lamina_model:
flexible``: the same parameters (Eq. 1 petioles, Eq. 2 aerodynamics, Eq. 3-4 penalty, wind
settings), plus each leaf's ``lamina`` data (bending stiffness, width, tip, damping) and
``pair.lamina_segments`` hinges per lamina.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import fsolve

from leaf_sim import assemble
from leaf_sim import dynamics as d
from leaf_sim import flex_integrator as fi
from leaf_sim import flexible as fx
from leaf_sim.contact import contact_damping
from leaf_sim.errors import ModelError
from leaf_sim.laminate import Chain, blade, discretise, with_distributed_inertia
from leaf_sim.params import LeafParams, PairParams
from leaf_sim.wind import MODE_CONSTANT, WindSeries

EVENT_BUFFER = 20000
LOCATIONS = {fi.LOC_PETIOLE: "petiole", fi.LOC_LAMINA: "lamina", fi.LOC_TIP: "tip"}
WIND_LOADS = ("strip", "centre")
CONTACT_INERTIA = ("local", "leaf")


@dataclass
class FlexModel:
    p: np.ndarray
    ch: np.ndarray
    fp: np.ndarray
    ts: np.ndarray
    us: np.ndarray
    nat: LeafParams
    art: LeafParams
    chains: tuple[Chain, Chain]
    n: int
    station_s_a: np.ndarray  # arc position of each station on A [m]
    station_w: np.ndarray  # A's blade area per station (TENG weighting) [m^2]

    @property
    def ny(self) -> int:
        return fx.state_size(self.n)


def _locate(chain: Chain, s: float) -> tuple[int, float]:
    k = int(np.searchsorted(chain.start_m, s, side="right") - 1)
    k = min(max(k, 0), chain.start_m.size - 1)
    return k, s - chain.start_m[k]


def _root_inertia(c: Chain) -> float:
    """1 / (H^-1)_00 of the straight chain: the inertia a moment on phi meets at impact time
    scales (the root piece, with the outer pieces free to turn about their hinges)."""
    n1 = c.mass.size
    after = np.concatenate((np.cumsum(c.mass[::-1])[::-1][1:], [0.0]))
    g = c.mass * c.com + c.seg_len * after
    H = np.empty((n1, n1))
    for i in range(n1):
        H[i, i] = c.inertia[i] + c.mass[i] * c.com[i] ** 2 + c.seg_len[i] ** 2 * after[i]
        for k in range(i + 1, n1):
            H[i, k] = H[k, i] = c.seg_len[i] * g[k]
    return 1.0 / np.linalg.inv(H)[0, 0]


def _station_inertia(c: Chain, k: int, off: float, r: float) -> float:
    """Polar inertia r^2 m_eff of a station: m_eff = J_hinge / arm^2 of its piece turning about
    its proximal hinge (a station at a hinge: a quarter piece out)."""
    j_hinge = c.inertia[k] + c.mass[k] * c.com[k] ** 2
    arm = max(off, 0.25 * c.seg_len[k])
    return j_hinge / arm**2 * r**2


def build(
    pair: PairParams,
    series: WindSeries | None = None,
    wind_load: str = "strip",
    lamina_contact: bool = True,
    contact_inertia: str = "local",
) -> FlexModel:
    """contact_inertia: the inertia the penalty damping cc of the petiole contact is designed on
    (damping ratio contact.damping_ratio): 'local' -- what the contact moves at the impact
    time scale, the first piece with the chain's mass at hinge 1 (H_00); 'leaf' -- the whole
    rigid leaf J_P, as the rigid model (used by the rigid-limit test)."""
    if wind_load not in WIND_LOADS:
        raise ModelError(f"wind_load = {wind_load!r}; allowed {list(WIND_LOADS)}")
    if contact_inertia not in CONTACT_INERTIA:
        raise ModelError(f"contact_inertia = {contact_inertia!r}; allowed {list(CONTACT_INERTIA)}")
    n = pair.lamina_segments
    base = dataclasses.replace(
        pair,
        natural=with_distributed_inertia(pair.natural),
        artificial=with_distributed_inertia(pair.artificial),
    )
    p, ts, us, nat, art = assemble.pack(base, series)
    chains = []
    for leaf in (nat, art):
        zeta = float(leaf.lamina.get("damping_ratio", 0.05))
        chains.append(discretise(blade(leaf), n, zeta))
    n1 = n + 1
    ch = np.zeros((2, n1, fx.N_CF))
    for j, c in enumerate(chains):
        ch[j, :, fx.C_SEG] = c.seg_len
        ch[j, :, fx.C_MASS] = c.mass
        ch[j, :, fx.C_COM] = c.com
        ch[j, :, fx.C_INER] = c.inertia
        ch[j, :, fx.C_AREA] = c.area
        ch[j, :, fx.C_START] = c.start_m
        ch[j, 1:, fx.C_KH] = c.k_hinge
        ch[j, 1:, fx.C_CH] = c.c_hinge
    if contact_inertia == "local":
        j_loc = [_root_inertia(c) for c in chains]
        p[d.G_CC] = contact_damping(
            pair.contact.kc_nm_per_rad, j_loc[1], j_loc[0], pair.contact.damping_ratio
        )
    # stations: from the centre (the Eq. 3 point) to the tip, matched by fraction of length
    frac_c = max(nat.lever_m / nat.lamina_length_m, art.lever_m / art.lamina_length_m)
    # at the middle of each piece beyond the centre (not at a hinge, where a point load would
    # act on a massless joint), the outer half of the last piece, and the tip
    sig = [k / n for k in range(1, n) if k / n > frac_c + 1e-9] + [(n - 0.25) / n, 1.0]
    sig = np.array(sig)
    nst = sig.size
    fp = np.zeros(fx.F_ST0 + nst * fx.N_STF)
    fp[fx.F_N] = n
    fp[fx.F_WLOAD] = fx.WLOAD_STRIP if wind_load == "strip" else fx.WLOAD_CENTRE
    fp[fx.F_LCONTACT] = 1.0 if lamina_contact else 0.0
    fp[fx.F_NST] = nst
    for j, (leaf, c) in enumerate(zip((nat, art), chains)):
        k, off = _locate(c, leaf.lever_m)
        fp[fx.F_CPIECE_N + 2 * j], fp[fx.F_COFF_N + 2 * j] = k, off
    s_a = sig * art.lamina_length_m
    widths = blade(art).width_at(s_a)
    ds = np.diff(np.concatenate(([frac_c * art.lamina_length_m], s_a)))
    kc, zc = pair.contact.kc_nm_per_rad, pair.contact.damping_ratio
    j_red_leaf = art.jt_kgm2 * nat.jt_kgm2 / (art.jt_kgm2 + nat.jt_kgm2)
    for i, sg in enumerate(sig):
        b = fx.F_ST0 + i * fx.N_STF
        kn, on = _locate(chains[0], sg * nat.lamina_length_m)
        ka, oa = _locate(chains[1], sg * art.lamina_length_m)
        # the penalty damping is designed on what a station moves at impact time scales:
        # its piece turning about its proximal hinge (effective mass J_hinge / offset^2)
        jn = _station_inertia(chains[0], kn, on, nat.petiole_chord_m + sg * nat.lamina_length_m)
        ja = _station_inertia(chains[1], ka, oa, art.petiole_chord_m + sg * art.lamina_length_m)
        fp[b + fx.ST_PN], fp[b + fx.ST_ON] = kn, on
        fp[b + fx.ST_PA], fp[b + fx.ST_OA] = ka, oa
        # the leaf-level penalty's frequency sqrt(kc / J_red) kept on the station's inertia
        j_red = ja * jn / (ja + jn)
        k_s = kc * j_red / j_red_leaf
        fp[b + fx.ST_K] = k_s
        fp[b + fx.ST_CC] = contact_damping(k_s, ja, jn, zc)
        fp[b + fx.ST_W] = widths[i] * ds[i]
        fp[b + fx.ST_S] = s_a[i]
    return FlexModel(p, ch, fp, ts, us, nat, art, (chains[0], chains[1]), n, s_a, widths * ds)


def _residual_fn(m: FlexModel):
    q = m.p.copy()
    q[d.G_U] = 0.0
    q[d.G_WMODE] = MODE_CONSTANT
    zero = np.zeros(1)
    n1 = m.n + 1

    def residual(x: np.ndarray) -> np.ndarray:
        y = np.zeros(m.ny)
        y[: 2 * n1] = x
        return fx.forces(y, q, m.ch, m.fp, zero, zero) * 1e3  # N m -> mN m

    return residual


def start_state(pair: PairParams, m: FlexModel) -> np.ndarray:
    """'unloaded': straight laminae at phi0; 'equilibrium': static rest of the pair (no wind)."""
    n1 = m.n + 1
    y = np.zeros(m.ny)
    if pair.start == "unloaded":
        y[0] = m.nat.theta_e.phi0_rad
        y[n1] = m.art.theta_e.phi0_rad
        return y
    p_r, ts, us, nat, art = assemble.pack(pair)
    y_r = assemble.start_state(pair, p_r, nat, art)
    x0 = np.zeros(2 * n1)
    x0[0], x0[n1] = y_r[0], y_r[1]
    res = _residual_fn(m)
    sol, info, ier, msg = fsolve(res, x0, full_output=True, xtol=1e-13)
    if np.max(np.abs(res(sol))) > 1e-6:
        # the penalty's kinks can stall Newton: let the pair settle (no wind), then polish
        sol = _settle(pair, m, x0)
        sol, info, ier, msg = fsolve(res, sol, full_output=True, xtol=1e-13)
    if np.max(np.abs(res(sol))) > 1e-6:
        raise ModelError(f"flexible model: no static equilibrium of the pair found ({msg})")
    y[: 2 * n1] = sol
    return y


def _settle(pair: PairParams, m: FlexModel, x0: np.ndarray) -> np.ndarray:
    n1 = m.n + 1
    q = m.p.copy()
    q[d.G_U] = 0.0
    q[d.G_WMODE] = MODE_CONSTANT
    zero = np.zeros(1)
    y = np.zeros(m.ny)
    y[: 2 * n1] = x0
    ev = np.zeros((EVENT_BUFFER, fi.EVENT_COLUMNS))
    rc = np.zeros((5, m.ny))
    for _ in range(6):  # up to 12 s of model time, 2 s at a time, until at rest
        y = fi.integrate(
            0.0,
            y,
            1e-4,
            2.0,
            np.empty(0),
            np.empty((0, m.ny)),
            q,
            m.ch,
            m.fp,
            zero,
            zero,
            1e-6,
            1e-9,
            5e-3,
            10_000_000,
            ev,
            rc,
        )[2]
        if np.max(np.abs(y[2 * n1 :])) < 1e-6:
            break
    return y[: 2 * n1].copy()


def freeze_wind_direction(m: FlexModel, y: np.ndarray) -> None:
    n1 = m.n + 1
    assemble.freeze_wind_direction(m.p, np.array([y[0], y[n1], 0.0, 0.0]))


@dataclass(frozen=True)
class FlexEvent:
    t_s: float
    kind: str  # impact | separation
    location: str  # petiole | lamina | tip
    position_along_m: float  # arc position on the artificial lamina (nan: petiole)
    # relative normal velocity at the contact point, > 0 approaching: d(gamma_N - gamma_A)/dt
    # and that times the point's distance from O (the rigid model's rel_velocity_*)
    rel_velocity_rad_s: float = math.nan
    rel_velocity_mps: float = math.nan


@dataclass
class FlexResult:
    """Samples; (N, 2) arrays column 0 natural, 1 artificial.

    phi chord angles; q (N, 2, n) hinge angles; shape (N, 2, n+2, 2) points P..tip in the joint
    frame; gap_petiole_m the Eq. 3-4 gap of the rigid references ((gamma_A - gamma_N) |OC_A|);
    station_gap_m (N, n_st) along the laminae; lamina_gap_min_m / lamina_gap_mean_m (A's blade
    area-weighted mean of max(gap, 0) over the stations); tip_y_m (N, 2)."""

    t_s: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    q: np.ndarray
    shape: np.ndarray
    gap_petiole_m: np.ndarray
    station_gap_m: np.ndarray
    lamina_gap_min_m: np.ndarray
    lamina_gap_mean_m: np.ndarray
    petioles_in_contact: np.ndarray
    laminae_in_contact: np.ndarray
    wind_speed_mps: np.ndarray
    events: list[FlexEvent] = field(default_factory=list)
    status: str = "ok"
    message: str = "ok"
    n_steps: int = 0
    model: FlexModel | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def tip_y_m(self) -> np.ndarray:
        return self.shape[:, :, -1, 1]


def observe(m: FlexModel, t: np.ndarray, y: np.ndarray) -> dict:
    n1 = m.n + 1
    nst = int(m.fp[fx.F_NST])
    N = t.size
    shape = np.empty((N, 2, m.n + 2, 2))
    gaps = np.empty((N, nst))
    gpet = np.empty(N)
    fl = np.empty(N, dtype=np.int64)
    wind = np.empty(N)
    t = np.ascontiguousarray(t, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    fx.observe_all(t, y, m.p, m.ch, m.fp, m.ts, m.us, shape, gaps, gpet, fl, wind)
    w = m.station_w
    pos = np.maximum(gaps, 0.0)
    return dict(
        phi=np.stack([y[:, 0], y[:, n1]], axis=1),
        phi_dot=np.stack([y[:, 2 * n1], y[:, 3 * n1]], axis=1),
        q=np.stack([y[:, 1:n1], y[:, n1 + 1 : 2 * n1]], axis=1),
        shape=shape,
        gap_petiole_m=gpet,
        station_gap_m=gaps,
        lamina_gap_min_m=gaps.min(axis=1),
        lamina_gap_mean_m=pos @ w / w.sum(),
        petioles_in_contact=(fl & fx.FLAG_PETIOLE) != 0,
        laminae_in_contact=(fl & fx.FLAG_LAMINA) != 0,
        wind_speed_mps=wind,
    )


def _events(m: FlexModel, ev: np.ndarray, n: int) -> list[FlexEvent]:
    out = []
    for i in range(min(n, ev.shape[0])):
        loc = int(ev[i, 2])
        st = int(ev[i, 3])
        pos = float(m.station_s_a[st]) if loc != fi.LOC_PETIOLE and st >= 0 else math.nan
        out.append(
            FlexEvent(
                float(ev[i, 0]),
                "impact" if ev[i, 1] > 0 else "separation",
                LOCATIONS[loc],
                pos,
                float(ev[i, 5]),
                float(ev[i, 6]),
            )
        )
    return out


def simulate_flexible(
    pair: PairParams,
    t_end_s: float,
    *,
    wind=None,
    rtol: float | None = None,
    atol: float | None = None,
    max_step: float | None = None,
    output_dt_s: float | None = None,
    y0: np.ndarray | None = None,
    wind_load: str = "strip",
    lamina_contact: bool = True,
    contact_inertia: str = "local",
    max_steps: int = 20_000_000,
) -> FlexResult:
    """Integrate the flexible pair from its start state; samples every output_dt_s."""
    from leaf_sim.solver import _as_series, _status, run_settings

    t_end, rtol, atol, max_step, t_out = run_settings(
        pair, t_end_s, rtol, atol, max_step, output_dt_s
    )
    m = build(pair, _as_series(wind), wind_load, lamina_contact, contact_inertia)
    if y0 is None:
        y = start_state(pair, m)
    else:
        y = np.asarray(y0, dtype=float).reshape(-1)
        if y.size != m.ny or not np.all(np.isfinite(y)):
            raise ModelError(f"y0: need {m.ny} finite values (positions, then rates)")
    freeze_wind_direction(m, y)
    y_out = np.full((t_out.size, m.ny), np.nan)
    ev = np.zeros((EVENT_BUFFER, fi.EVENT_COLUMNS))
    rc = np.zeros((5, m.ny))
    code, t, _, _, n_out, n_ev, n_steps, _, _ = fi.integrate(
        0.0,
        y,
        1e-4,
        t_end,
        t_out,
        y_out,
        m.p,
        m.ch,
        m.fp,
        m.ts,
        m.us,
        rtol,
        atol,
        max_step,
        max_steps,
        ev,
        rc,
    )
    status, message = _status(code)
    if status != "ok":
        message = f"{message} at t = {t:.6g} s"
    t_out, y_out = t_out[:n_out], y_out[:n_out]
    return FlexResult(
        t_s=t_out,
        events=_events(m, ev, n_ev),
        status=status,
        message=message,
        n_steps=int(n_steps),
        model=m,
        **observe(m, t_out, y_out),
    )
