"""Issue 16's central question as a parameter scan: where, if anywhere, does the flexible model
give the experiment's lamina contact-separation at 5-7 Hz with the petioles in contact and
0.5-0.9 nC per contact (Fig. 4B/C: the prototype, mu = kappa = 1, at ~4 m/s)?

Every run is the flexible model (leaf_sim.flex_solver) at mu = kappa = 1 with the pair's own
parameters; only physically meaningful inputs are varied, each within its documented range:
the natural lamina's bending stiffness EI_N (not measured: from a blade-only lamina to a stiff
midrib), the artificial laminate's EI_A (its layer stack's range), the free-stream turbulence
(intensity and integral length scale: the paper gives none), the wind speed around 4 m/s, the
turbulence seed, and the hinge count (convergence). Nothing is fitted to the target.

Per run, over the valid part after settle_s (leaf_sim.validity):

* contact-separation rate: contact episodes (leaf_common.contacts: onset at gap <= 0.5 mm,
  release above 1 mm -- the Fig. 6 classes' criteria -- bounces < 30 ms merged) on the gap of
  each station along the laminae; the rate is that of the station with the most episodes (the
  terminal parts may clap while the middle stays down), the min-gap rate (the whole laminae
  apart) is recorded too;
* petiole contact fraction (the flexible model's Eq. 3-4 contact of the petioles);
* charge per contact: the rig's TENG (leaf_common.teng defaults, leaf_sim.electrical) driven by
  the stations' gaps as parallel plates (local_gap), |Q(t + 10 ms) - Q(t - 10 ms)| at each
  episode's onset (the virtual electrometer's definition; median), and the swing max Q - min Q
  per cycle; the same driven by the blade-area-weighted mean gap as sim_node does (*_mean_gap);
* peak current and voltage into the load (10 MOhm) around each onset and release (median over
  the episodes, and the largest).

No rclpy (core module); the command is leaf_sim.experiment_scan_cli.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass

import numpy as np

from leaf_common.contacts import episodes, gap_transitions
from leaf_common.teng import TengParams
from leaf_sim import validity
from leaf_sim.electrical import PredictedTeng
from leaf_sim.errors import ModelError
from leaf_sim.experiment import CHARGE_WINDOW_S, KAPPA, MU, model_pair
from leaf_sim.laminate import MAX_SEGMENTS, MIN_SEGMENTS, blade
from leaf_sim.outcome import DEFAULT_CONTACT_GAP_M
from leaf_sim.params import PairParams
from leaf_sim.reproduce import EXPERIMENT_CHARGE_C, EXPERIMENT_RATE_HZ, PETIOLE_SHARE

SETTLE_S = 2.0  # the start transient from the static rest is discarded
DURATION_S = 20.0
HYSTERESIS_M = DEFAULT_CONTACT_GAP_M  # release above 1 mm, as outcome.classify's default

# The natural lamina's EI: no thickness or modulus in the paper. Blade only: 0.3-0.5 mm thick,
# E 50-300 MPa (model_notes sect. 6; issue 16), width 20 mm: EI = E w t^3 / 12.
BLADE_ONLY_EI = (50e6 * 0.020 * 0.3e-3**3 / 12, 300e6 * 0.020 * 0.5e-3**3 / 12)  # 2.3e-6..6.3e-5
MIDRIB_INFERRED_EI = 2.5e-4  # issue 16: the midrib carries the blade, f1 ~ 5.5 Hz (inferred)
# The artificial laminate (200 um PET 3.5-4.5 GPa + ITO + silicone): issue 16's range.
ARTIFICIAL_EI_RANGE = (8.1e-5, 1.0e-4)

# The full plan (docs/experiment_scan.md): the map EI_N x turbulence at U = 4 m/s, and slices.
MAP_EI_N = (1e-5, 2e-5, 5e-5, 1e-4, 1.5e-4, 2.5e-4, 5e-4, 1e-3)
MAP_TURBULENCE = (0.0, 0.05, 0.1, 0.2, 0.3)
MAP_LENGTH_SCALE_M = 0.2  # model_defaults.yaml's L
MAP_SEEDS = (0, 1, 2)
SLICE_EI_N = (5e-5, 1e-4, 2.5e-4)
SLICE_LENGTH_SCALES_M = (0.02, 0.05)
SLICE_U_MPS = (3.5, 4.5)
HINGE_CHECK = 5
GROUPS = ("map", "length_scale", "wind_speed", "artificial_ei", "hinges", "wind_from")


@dataclass(frozen=True)
class ScanPoint:
    """One run's inputs. ei_artificial None: the laminate's EI from its layers (YAML)."""

    group: str  # map | length_scale | wind_speed | artificial_ei | hinges
    ei_natural: float
    ei_artificial: float | None
    turbulence: float
    length_scale_m: float
    u_mps: float
    seed: int
    segments: int
    duration_s: float = DURATION_S
    wind_from: str = "tip"  # model_defaults.yaml's; "stem": the hinge upstream

    def overrides(self) -> dict:
        over = {
            "wind.wind_from": self.wind_from,
            "lamina_model": "flexible",
            "mu": MU,
            "kappa": KAPPA,
            "lamina_segments": self.segments,
            "wind.speed_mps": self.u_mps,
            "wind.turbulence_intensity": self.turbulence,
            "wind.turbulence_length_scale_m": self.length_scale_m,
            "wind.turbulence_seed": self.seed,
            "natural.lamina.ei_nm2": self.ei_natural,
        }
        if self.ei_artificial is not None:
            over["artificial.lamina.ei_nm2"] = self.ei_artificial
        return over


@dataclass(frozen=True)
class ScanRow:
    """One run's figures (NaN where there is nothing to measure; status/message say why)."""

    group: str
    ei_natural: float
    ei_artificial: float
    turbulence: float
    length_scale_m: float
    u_mps: float
    seed: int
    segments: int
    duration_s: float
    wind_from: str
    rate_hz: float  # episodes per second on the busiest station
    rate_station_m: float  # that station's arc position on the artificial lamina
    min_gap_rate_hz: float  # episodes per second of the whole laminae (smallest gap)
    episodes: int  # on the busiest station
    lamina_contact_fraction: float  # smallest gap <= 0.5 mm
    petiole_contact_fraction: float
    mean_gap_mm: float  # blade-area-weighted lamina gap (the TENG's), time mean
    # the TENG on the stations as parallel plates (local_gap; the target is judged on it)
    charge_nc: float  # median |Q(t+w) - Q(t-w)| at the onsets
    swing_nc: float  # median max Q - min Q per cycle
    peak_current_ua: float  # median over episodes of the peak |I| at onset/release
    peak_voltage_v: float  # the same times the load
    # the same driven by the blade-area-weighted mean gap (sim_node's /model/electrical)
    charge_nc_mean_gap: float
    swing_nc_mean_gap: float
    peak_current_ua_mean_gap: float
    peak_voltage_v_mean_gap: float
    max_current_ua: float
    max_voltage_v: float
    # the same run including its part beyond the beam tables (a diagnostic, not physics)
    rate_hz_all: float
    petiole_contact_fraction_all: float
    charge_nc_all: float
    outside_fraction: float  # time share after settle with a chord angle outside its table
    phi_natural_min_deg: float  # lowest natural chord angle after settle
    natural_f1_hz: float  # the natural lamina's first clamped-free mode (uniform estimate)
    natural_sag: float  # w L^3 / EI of the natural lamina under its own weight
    valid: bool
    valid_until_s: float
    invalid_reason: str
    status: str
    message: str
    n_steps: int
    cpu_s: float

    def to_row(self) -> dict:
        return asdict(self)

    @property
    def meets_target(self) -> bool:
        """All three of the experiment's figures, on a run valid and ok throughout."""
        return bool(
            self.valid
            and self.status == "ok"
            and meets_rate(self.rate_hz)
            and self.petiole_contact_fraction >= PETIOLE_SHARE
            and meets_charge(self.charge_nc)
        )


CSV_FIELDS = tuple(f.name for f in dataclasses.fields(ScanRow))


def without_calibration(pair: PairParams) -> PairParams:
    """The pair with the leaf YAMLs' flexible_calibration dropped: the flexible model on the
    rigid model's (packaged) petioles and laminate."""
    return dataclasses.replace(
        pair,
        natural=dataclasses.replace(pair.natural, flexible_calibration={}),
        artificial=dataclasses.replace(pair.artificial, flexible_calibration={}),
    )


def meets_rate(rate_hz: float) -> bool:
    return EXPERIMENT_RATE_HZ[0] <= rate_hz <= EXPERIMENT_RATE_HZ[1]


def meets_charge(charge_nc: float) -> bool:
    return EXPERIMENT_CHARGE_C[0] * 1e9 <= charge_nc <= EXPERIMENT_CHARGE_C[1] * 1e9


def natural_ei_meaning(ei: float) -> str:
    """What a natural-lamina EI means physically (for the tables; all inferred, none measured)."""
    lo, hi = BLADE_ONLY_EI
    if ei <= hi:
        e_mpa = ei * 12 / (0.020 * 0.45e-3**3) / 1e6
        return f"blade only (E {e_mpa:.0f} MPa at 0.45 mm)"
    d_mm = (64 * ei / 1e9 / math.pi) ** 0.25 * 1e3
    tag = " (issue 16's inferred midrib, default)" if ei == MIDRIB_INFERRED_EI else ""
    return f"midrib-carried (solid {d_mm:.1f} mm midrib at 1 GPa){tag}"


def plan(
    ei_natural: Sequence[float] = MAP_EI_N,
    turbulence: Sequence[float] = MAP_TURBULENCE,
    seeds: Sequence[int] = MAP_SEEDS,
    *,
    length_scale_m: float = MAP_LENGTH_SCALE_M,
    duration_s: float = DURATION_S,
    segments: int = 3,
    groups: Sequence[str] = GROUPS,
    slice_ei_natural: Sequence[float] = SLICE_EI_N,
) -> list[ScanPoint]:
    """The map (EI_N x turbulence x seeds at U = 4 m/s; one run without turbulence: the seed
    does not matter there) and one-factor slices around it: length scale, wind speed, the
    artificial laminate's EI range, a HINGE_CHECK-hinge repeat of map points, and the wind
    from the stem side (model_defaults.yaml: from the tip; the paper does not say). groups:
    which of GROUPS to run."""
    unknown = sorted(set(groups) - set(GROUPS))
    if unknown or not groups:
        raise ModelError(f"scan groups {list(groups)!r}: allowed a non-empty subset of {GROUPS}")
    _check_values("ei_natural", ei_natural, 1e-7, 1e-1)
    _check_values("turbulence", turbulence, 0.0, 1.0)
    _check_values("seeds", seeds, 0, 2**31)
    _check_values("length_scale_m", [length_scale_m], 1e-3, 1e3)
    if not (math.isfinite(duration_s) and SETTLE_S < duration_s <= 600):
        raise ModelError(f"duration = {duration_s!r} s: allowed {SETTLE_S:g} < d <= 600 s")
    if not (isinstance(segments, int) and MIN_SEGMENTS <= segments <= MAX_SEGMENTS):
        raise ModelError(f"lamina segments = {segments!r}: allowed {MIN_SEGMENTS}..{MAX_SEGMENTS}")

    def pt(group, ei_n, ti, seed, *, ei_a=None, ls=length_scale_m, u=4.0, n=segments, wf="tip"):
        return ScanPoint(
            group, float(ei_n), ei_a, float(ti), float(ls), u, int(seed), n, duration_s, wf
        )

    def seeded(ti):
        return [seeds[0]] if ti == 0 else list(seeds)

    out = []
    if "map" in groups:
        out += [pt("map", e, ti, s) for e in ei_natural for ti in turbulence for s in seeded(ti)]
    ti_hi = max(turbulence)
    two = sorted({0.0, ti_hi})
    for e in slice_ei_natural:
        if "length_scale" in groups:
            for ls in SLICE_LENGTH_SCALES_M:
                for ti in sorted({0.1, ti_hi}):
                    out += [pt("length_scale", e, ti, s, ls=ls) for s in seeds[:2]]
        if "wind_speed" in groups:
            for u in SLICE_U_MPS:
                out += [pt("wind_speed", e, ti, seeds[0], u=u) for ti in two]
        if "artificial_ei" in groups:
            for ea in ARTIFICIAL_EI_RANGE:
                out += [pt("artificial_ei", e, ti, seeds[0], ei_a=ea) for ti in two]
        if "wind_from" in groups:
            out += [pt("wind_from", e, ti, seeds[0], wf="stem") for ti in two]
    if "hinges" in groups:
        for e in (1e-4, MIDRIB_INFERRED_EI):
            out += [pt("hinges", e, ti, seeds[0], n=HINGE_CHECK) for ti in two]
    return out


def _check_values(name: str, values: Sequence[float], lo: float, hi: float) -> None:
    vals = list(values)
    if not vals:
        raise ModelError(f"{name}: give at least one value")
    for v in vals:
        if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
            raise ModelError(f"{name} = {v!r}: allowed {lo:g}..{hi:g}")


def measure_run(
    res, pair: PairParams, settle_s: float = SETTLE_S, include_invalid: bool = False
) -> dict:
    """The figures of one flexible run (a flex_solver.FlexResult or anything with its fields:
    t_s, phi, station_gap_m, lamina_gap_min_m, lamina_gap_mean_m, petioles_in_contact, status;
    optionally model.station_s_a). Only the valid part after settle_s counts, unless
    include_invalid (a diagnostic: what the run does beyond the beam tables, not physics)."""
    nan = math.nan
    t = np.asarray(res.t_s, dtype=float)
    bad, why = validity.first_invalid(res.phi, validity.ranges(model_pair(pair)))
    n = t.size if bad is None or include_invalid else int(bad)
    fig = dict(
        rate_hz=nan,
        rate_station_m=nan,
        min_gap_rate_hz=nan,
        episodes=0,
        lamina_contact_fraction=nan,
        petiole_contact_fraction=nan,
        mean_gap_mm=nan,
        charge_nc=nan,
        swing_nc=nan,
        peak_current_ua=nan,
        peak_voltage_v=nan,
        charge_nc_mean_gap=nan,
        swing_nc_mean_gap=nan,
        peak_current_ua_mean_gap=nan,
        peak_voltage_v_mean_gap=nan,
        max_current_ua=nan,
        max_voltage_v=nan,
        valid=bad is None and res.status == "ok",
        valid_until_s=(float(t[-1] if bad is None else t[max(int(bad) - 1, 0)]) if n else nan),
        invalid_reason=why,
    )
    if n < 2 or t[n - 1] - t[0] <= settle_s + 0.1:
        return fig
    tv = t[:n]
    keep = tv >= t[0] + settle_s
    span = float(tv[keep][-1] - tv[keep][0])
    w = np.gradient(tv[keep])
    stations = np.asarray(res.station_gap_m, dtype=float)[:n][keep]

    def onsets(gap) -> list:
        eps = episodes(gap_transitions(tv[keep], gap, DEFAULT_CONTACT_GAP_M, HYSTERESIS_M))
        return [e for e in eps if math.isfinite(e.onset_s)]

    per_station = [onsets(stations[:, j]) for j in range(stations.shape[1])]
    best = int(np.argmax([len(e) for e in per_station]))  # first (innermost) of equal counts
    eps = per_station[best]
    s_a = getattr(getattr(res, "model", None), "station_s_a", None)
    gmin = np.asarray(res.lamina_gap_min_m, dtype=float)[:n][keep]
    gmean = np.asarray(res.lamina_gap_mean_m, dtype=float)[:n]
    fig.update(
        rate_hz=len(eps) / span,
        rate_station_m=float(s_a[best]) if s_a is not None else nan,
        min_gap_rate_hz=len(onsets(gmin)) / span,
        episodes=len(eps),
        lamina_contact_fraction=float(np.sum(w * (gmin <= DEFAULT_CONTACT_GAP_M)) / np.sum(w)),
        petiole_contact_fraction=float(
            np.sum(w * np.asarray(res.petioles_in_contact[:n])[keep]) / np.sum(w)
        ),
        mean_gap_mm=float(np.sum(w * np.maximum(gmean[keep], 0.0)) / np.sum(w)) * 1e3,
    )
    teng = TengParams()
    st_w = getattr(getattr(res, "model", None), "station_w", None)
    drives = {"_mean_gap": gmean}
    if st_w is not None:
        drives[""] = local_gap(np.asarray(res.station_gap_m, dtype=float)[:n], st_w, teng)
    for suffix, gap in drives.items():
        q, swing, peak, peak_max = _electrical(tv, gap, eps, teng)
        fig["charge_nc" + suffix] = q * 1e9
        fig["swing_nc" + suffix] = swing * 1e9
        fig["peak_current_ua" + suffix] = peak * 1e6
        fig["peak_voltage_v" + suffix] = peak * teng.load_ohm
        if suffix == "":
            fig["max_current_ua"] = peak_max * 1e6
            fig["max_voltage_v"] = peak_max * teng.load_ohm
    return fig


def local_gap(station_gap_m: np.ndarray, weights: np.ndarray, teng: TengParams) -> np.ndarray:
    """The gap that gives the uniform TENG the short-circuit charge of the stations as
    parallel plates: sum_i S_i sigma x_i / (d0 + x_i) = S sigma x / (d0 + x), S_i the blade
    area of station i (the capacitance then agrees to first order while most of the area
    touches). The blade-area-weighted mean gap (sim_node's drive) overstates the charge of a
    partly open pair: Q_sc is concave in x (a third of the blade 3 mm apart: 0.30 nC as
    plates, 0.86 nC from the 1 mm mean gap)."""
    x = np.maximum(np.nan_to_num(np.asarray(station_gap_m, dtype=float), nan=0.0), 0.0)
    w = np.asarray(weights, dtype=float) / float(np.sum(weights))
    r = (x / (teng.d0_m + x)) @ w
    return teng.d0_m * r / np.maximum(1.0 - r, 1e-12)


def _electrical(tv, gap, eps, teng: TengParams) -> tuple[float, float, float, float]:
    """(median |Q| at the onsets, median swing per cycle, median and largest peak |I| at
    onset/release) of the TENG driven by gap [C, C, A, A]; NaN where nothing to measure."""
    model = PredictedTeng(teng, window_s=CHARGE_WINDOW_S, history_s=float(tv[-1] - tv[0]) + 1.0)
    q_states = model.feed(tv, gap).charge_c
    charges, peaks, swings = [], [], []
    onset_t = [e.onset_s for e in eps]
    for k, e in enumerate(eps):
        ev = model.event(e.onset_s)
        if math.isfinite(ev.charge_c):
            charges.append(abs(ev.charge_c))
        pk = [ev.peak_current_a]
        if math.isfinite(e.release_s):
            pk.append(model.event(e.release_s).peak_current_a)
        pk = [p for p in pk if math.isfinite(p)]
        if pk:
            peaks.append(max(pk))
        if k + 1 < len(onset_t):
            sel = (tv >= onset_t[k]) & (tv <= onset_t[k + 1])
            if sel.sum() >= 2:
                swings.append(float(np.ptp(q_states[sel])))

    def med(v):
        return float(np.median(v)) if v else math.nan

    return med(charges), med(swings), med(peaks), float(np.max(peaks)) if peaks else math.nan


def _outside(res, pair: PairParams, settle_s: float = SETTLE_S) -> tuple[float, float]:
    t = np.asarray(res.t_s, dtype=float)
    phi = np.asarray(res.phi, dtype=float)
    keep = t >= t[0] + settle_s if t.size else t.astype(bool)
    if keep.sum() < 2:
        return math.nan, math.nan
    out = np.zeros(int(keep.sum()), dtype=bool)
    for j, (lo, hi) in enumerate(validity.ranges(model_pair(pair))):
        out |= ~((phi[keep, j] >= lo) & (phi[keep, j] <= hi))
    w = np.gradient(t[keep])
    return float(np.sum(w * out) / np.sum(w)), float(np.degrees(np.nanmin(phi[keep, 0])))


def _natural_figures(pair: PairParams) -> tuple[float, float]:
    b = blade(pair.natural)
    w = b.mass_kg * pair.gravity_mps2 / b.length_m
    return b.first_mode_hz(), w * b.length_m**3 / b.ei_nm2


def run_point(base: PairParams, point: ScanPoint) -> ScanRow:
    """One run; never raises for a bad point (status setup_failed / failed, message why)."""
    import time

    from leaf_sim.flex_solver import simulate_flexible
    from leaf_sim.laminate import lamina_ei

    c0 = time.process_time()
    ids = dict(
        group=point.group,
        ei_natural=point.ei_natural,
        turbulence=point.turbulence,
        length_scale_m=point.length_scale_m,
        u_mps=point.u_mps,
        seed=point.seed,
        segments=point.segments,
        duration_s=point.duration_s,
        wind_from=point.wind_from,
    )
    try:
        pair = base.replace(point.overrides())
        eff = model_pair(pair)
        ids["ei_artificial"] = lamina_ei(eff.artificial)
        f1, sag = _natural_figures(eff)
        res = simulate_flexible(pair, point.duration_s)
    except ModelError as exc:
        return _no_run(ids, "setup_failed", str(exc), time.process_time() - c0)
    fig = measure_run(res, pair)
    whole = measure_run(res, pair, include_invalid=True)
    outside, phi_n_min = _outside(res, pair)
    return ScanRow(
        **ids,
        **fig,
        rate_hz_all=whole["rate_hz"],
        petiole_contact_fraction_all=whole["petiole_contact_fraction"],
        charge_nc_all=whole["charge_nc"],
        outside_fraction=outside,
        phi_natural_min_deg=phi_n_min,
        natural_f1_hz=f1,
        natural_sag=sag,
        status=res.status,
        message=res.message,
        n_steps=res.n_steps,
        cpu_s=time.process_time() - c0,
    )


def _no_run(ids: dict, status: str, message: str, cpu_s: float) -> ScanRow:
    nan = math.nan
    vals = {f: nan for f in CSV_FIELDS}
    vals.update(ids, episodes=0, valid=False, invalid_reason="", n_steps=0)
    vals.setdefault("ei_artificial", nan)
    vals.update(status=status, message=message, cpu_s=cpu_s)
    return ScanRow(**vals)


def run_scan(
    base: PairParams,
    points: Sequence[ScanPoint],
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[ScanRow]:
    """All points, in plan order. workers > 1: that many processes (the machine is shared:
    the default is one)."""
    if not (isinstance(workers, int) and 1 <= workers <= (os.cpu_count() or 1)):
        raise ModelError(f"workers = {workers!r}: allowed 1..{os.cpu_count() or 1}")
    rows: list[ScanRow | None] = [None] * len(points)
    done = 0
    if workers == 1:
        for i, p in enumerate(points):
            rows[i] = _safe(base, p)
            done += 1
            if progress is not None:
                progress(done, len(points))
        return rows  # type: ignore[return-value]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        futures = {ex.submit(_safe, base, p): i for i, p in enumerate(points)}
        for f in as_completed(futures):
            i = futures[f]
            try:
                rows[i] = f.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker must not lose the others
                rows[i] = _crashed(points[i], exc)
            done += 1
            if progress is not None:
                progress(done, len(points))
    return rows  # type: ignore[return-value]


def _safe(base: PairParams, point: ScanPoint) -> ScanRow:
    try:
        return run_point(base, point)
    except Exception as exc:  # noqa: BLE001 - the row says what went wrong
        return _crashed(point, exc)


def _crashed(point: ScanPoint, exc: BaseException) -> ScanRow:
    ids = {k: getattr(point, k) for k in ("group", "ei_natural", "turbulence", "length_scale_m")}
    ids.update(
        wind_from=point.wind_from,
        u_mps=point.u_mps,
        seed=point.seed,
        segments=point.segments,
        duration_s=point.duration_s,
        ei_artificial=point.ei_artificial if point.ei_artificial is not None else math.nan,
    )
    return _no_run(ids, "crashed", f"{type(exc).__name__}: {exc}", math.nan)


# ---------------------------------------------------------------------------------------------
# summaries: the map's cells, the markdown tables, the verdict


@dataclass(frozen=True)
class Cell:
    """The runs of one (EI_N, turbulence) map cell over their seeds."""

    ei_natural: float
    turbulence: float
    runs: int
    valid_runs: int
    rate_hz: float  # mean over the valid runs (NaN: none valid)
    rate_hz_all: float  # mean over all runs, invalid parts included (diagnostic)
    petiole_contact_fraction: float
    lamina_contact_fraction: float
    charge_nc: float
    outside_fraction: float
    meeting: int  # runs meeting all three targets


def _mean(vals) -> float:
    v = [x for x in vals if math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def map_cells(rows: Sequence[ScanRow]) -> list[Cell]:
    keys = sorted({(r.ei_natural, r.turbulence) for r in rows if r.group == "map"})
    out = []
    for ei, ti in keys:
        rs = [r for r in rows if r.group == "map" and (r.ei_natural, r.turbulence) == (ei, ti)]
        ok = [r for r in rs if r.valid and r.status == "ok"]
        out.append(
            Cell(
                ei,
                ti,
                len(rs),
                len(ok),
                _mean(r.rate_hz for r in ok),
                _mean(r.rate_hz_all for r in rs),
                _mean(r.petiole_contact_fraction for r in ok),
                _mean(r.lamina_contact_fraction for r in ok),
                _mean(r.charge_nc for r in ok),
                _mean(r.outside_fraction for r in rs),
                sum(r.meets_target for r in rs),
            )
        )
    return out


def _f(x: float, fmt: str = ".2f", unit: str = "") -> str:
    return f"{x:{fmt}}{unit}" if math.isfinite(x) else "–"


def _pct(x: float) -> str:
    return f"{x:.0%}" if math.isfinite(x) else "–"


def _row_line(r: ScanRow, first: str) -> str:
    state = "valid" if r.valid and r.status == "ok" else f"invalid from {r.valid_until_s:.2f} s"
    if r.status != "ok":
        state = f"{r.status}: {r.message}"
    return (
        f"| {first} | {_f(r.rate_hz)} | {_pct(r.petiole_contact_fraction)} | "
        f"{_f(r.charge_nc, '.3f')} | {_f(r.charge_nc_mean_gap, '.3f')} | "
        f"{_f(r.peak_voltage_v, '.1f')} | "
        f"{_f(r.peak_current_ua, '.2f')} | {state} | {_f(r.rate_hz_all)} | "
        f"{_f(r.phi_natural_min_deg, '.1f')} | {'**yes**' if r.meets_target else 'no'} |"
    )


ROW_HEADER = (
    "| {0} | rate [Hz] | petioles in contact | charge/contact [nC] | (mean-gap drive) | "
    "peak V | peak I [µA] | validity | rate incl. invalid part [Hz] | min φN [°] | "
    "meets target |\n|---|---|---|---|---|---|---|---|---|---|---|"
)


def markdown(rows: Sequence[ScanRow], title: str = "Experiment scan") -> str:
    """The scan as markdown: the map's cells, each slice's runs, the hinge check, the verdict."""
    lines = [f"# {title}", ""]
    n_ok = sum(r.valid and r.status == "ok" for r in rows)
    lines += [
        f"{len(rows)} runs of the flexible model at mu = kappa = 1, {rows[0].duration_s:g} s "
        f"each (first {SETTLE_S:g} s discarded); {n_ok} valid throughout. Figures from the "
        "valid part only; 'incl. invalid part' is a diagnostic beyond the beam tables.",
        "",
        "## Map: natural-lamina EI x turbulence intensity (U = 4 m/s, L = "
        f"{_first(rows, 'map', 'length_scale_m')} m, mean over seeds)",
        "",
        "| EI_N [N m²] | meaning | f1_N [Hz] | wL³/EI | turbulence | valid runs | rate [Hz] | "
        "petioles in contact | charge/contact [nC] | rate incl. invalid part [Hz] | "
        "time outside tables | runs meeting target |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    f1 = {r.ei_natural: (r.natural_f1_hz, r.natural_sag) for r in rows}
    for c in map_cells(rows):
        fr, sag = f1.get(c.ei_natural, (math.nan, math.nan))
        lines.append(
            f"| {c.ei_natural:.2g} | {natural_ei_meaning(c.ei_natural)} | {_f(fr)} | "
            f"{_f(sag, '.1f')} | {c.turbulence:g} | {c.valid_runs}/{c.runs} | {_f(c.rate_hz)} | "
            f"{_pct(c.petiole_contact_fraction)} | {_f(c.charge_nc, '.3f')} | "
            f"{_f(c.rate_hz_all)} | {_pct(c.outside_fraction)} | {c.meeting} |"
        )
    for group, label, key in (
        ("length_scale", "Slice: turbulence length scale", "length_scale_m"),
        ("wind_speed", "Slice: wind speed", "u_mps"),
        ("artificial_ei", "Slice: the artificial laminate's EI", "ei_artificial"),
        ("hinges", f"Convergence: {HINGE_CHECK} hinges (3-hinge partners in the map)", "segments"),
        ("wind_from", "Slice: the wind from the stem side (default: from the tip)", "wind_from"),
    ):
        rs = [r for r in rows if r.group == group]
        if not rs:
            continue
        lines += ["", f"## {label}", "", ROW_HEADER.format("EI_N, turbulence, seed, " + key)]
        for r in rs:
            lines.append(
                _row_line(
                    r, f"{r.ei_natural:.2g}, {r.turbulence:g}, {r.seed}, {_v(getattr(r, key))}"
                )
            )
    lines += ["", "## Verdict", ""] + [f"- {v}" for v in verdict(rows)]
    return "\n".join(lines) + "\n"


def _v(x) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _first(rows, group, key):
    for r in rows:
        if r.group == group:
            return f"{getattr(r, key):g}"
    return "–"


def verdict(rows: Sequence[ScanRow]) -> list[str]:
    """Plain statements computed from the rows (no judgement added here)."""
    out = []
    hits = [r for r in rows if r.meets_target]
    valid = [r for r in rows if r.valid and r.status == "ok"]
    out.append(
        f"{len(hits)} of {len(rows)} runs meet all three targets (5-7 Hz, petioles >= "
        f"{PETIOLE_SHARE:.0%}, 0.5-0.9 nC) inside the model's validity"
        + (
            ": "
            + "; ".join(
                f"EI_N {r.ei_natural:.2g}, turbulence {r.turbulence:g}, L {r.length_scale_m:g}, "
                f"U {r.u_mps:g}, seed {r.seed}"
                for r in hits[:8]
            )
            if hits
            else "."
        )
    )
    clap = [r for r in valid if r.episodes >= 2]
    if clap:
        best = max(clap, key=lambda r: r.rate_hz)
        out.append(
            f"valid runs with repeated contact-separation (>= 2 episodes): {len(clap)} of "
            f"{len(valid)}; fastest {best.rate_hz:.2f} Hz (EI_N {best.ei_natural:.2g}, "
            f"turbulence {best.turbulence:g}, L {best.length_scale_m:g}, U {best.u_mps:g}), "
            f"petioles in contact {_pct(best.petiole_contact_fraction)}, "
            f"{_f(best.charge_nc, '.3f')} nC per contact"
        )
    else:
        out.append(f"no valid run ({len(valid)} valid) shows repeated lamina contact-separation")
    inval = [r for r in rows if not r.valid and r.status == "ok"]
    if inval:
        fast = max(inval, key=lambda r: r.rate_hz_all if math.isfinite(r.rate_hz_all) else -1)
        out.append(
            f"{len(inval)} runs leave the beam tables (lowest natural chord angle "
            f"{min(r.phi_natural_min_deg for r in inval):.1f} deg); including their invalid "
            f"part the fastest is {_f(fast.rate_hz_all)} Hz (EI_N {fast.ei_natural:.2g}, "
            f"turbulence {fast.turbulence:g}) -- not a model result"
        )
    default = [
        r
        for r in rows
        if r.group == "map" and r.ei_natural == MIDRIB_INFERRED_EI and r.segments == 3
    ]
    if default:
        out.append(
            f"default EI_N {MIDRIB_INFERRED_EI:g} (map, {len(default)} runs): "
            f"{sum(r.meets_target for r in default)} meet the target; rates "
            + ", ".join(sorted({_f(r.rate_hz) for r in default}))
            + " Hz; laminae in contact "
            + ", ".join(sorted({_pct(r.lamina_contact_fraction) for r in default}))
        )
    bad = [r for r in rows if r.status not in ("ok",)]
    if bad:
        out.append(f"{len(bad)} runs did not complete: " + "; ".join(r.message for r in bad[:5]))
    return out


def rows_from_csv(records: Sequence[dict]) -> list[ScanRow]:
    """ScanRows from csv.DictReader records of experiment_scan.csv (columns added later take
    their defaults: wind_from 'tip'). ModelError for a record that is not a scan row."""
    defaults = {"wind_from": "tip"}
    out = []
    for k, rec in enumerate(records):
        vals = {}
        for f in dataclasses.fields(ScanRow):
            raw = rec.get(f.name, defaults.get(f.name))
            if raw is None:
                raise ModelError(f"scan CSV row {k + 1}: column {f.name!r} is missing")
            try:
                if f.type == "bool":
                    vals[f.name] = str(raw).strip() == "True"
                elif f.type == "int":
                    vals[f.name] = int(float(raw))
                elif f.type == "float":
                    vals[f.name] = float(raw) if raw != "" else math.nan
                else:
                    vals[f.name] = str(raw)
            except ValueError:
                raise ModelError(
                    f"scan CSV row {k + 1}: {f.name} = {raw!r} is not a {f.type}"
                ) from None
        out.append(ScanRow(**vals))
    return out
