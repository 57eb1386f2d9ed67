"""One sliding-window comparison: the single computation used live (compare_node) and offline
(analyze), so that both give the same numbers on the same samples."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from leaf_lab.compare import episodes as ep
from leaf_lab.compare import signals
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.outcome import classify_window
from leaf_lab.compare.score import agreement_score

NAN = float("nan")


@dataclass
class WindowMetrics:
    """Field names equal leaf_interfaces/ComparisonMetrics (plus extras after `t_end_s`)."""

    window_s: float = NAN
    time_offset_s: float = NAN
    samples_model: int = 0
    samples_measured: int = 0
    rms_phi_natural_rad: float = NAN  # lamina angle theta_E vs tracked lamina angle
    rms_phi_artificial_rad: float = NAN
    rms_yc_natural_m: float = NAN
    rms_yc_artificial_m: float = NAN
    freq_natural_model_hz: float = NAN
    freq_natural_measured_hz: float = NAN
    freq_artificial_model_hz: float = NAN
    freq_artificial_measured_hz: float = NAN
    damping_natural_model: float = NAN
    damping_natural_measured: float = NAN
    damping_artificial_model: float = NAN
    damping_artificial_measured: float = NAN
    impact_rate_model_hz: float = NAN
    impact_rate_tracked_hz: float = NAN
    impact_rate_electrical_hz: float = NAN
    event_match_tolerance_s: float = NAN
    event_precision: float = NAN
    event_recall: float = NAN
    phase_lag_s: float = NAN
    outcome_model: str = ""
    outcome_measured: str = ""
    episodes_model: int = 0
    episodes_measured: int = 0
    event_f1: float = NAN
    charge_per_contact_model_c: float = NAN
    charge_per_contact_measured_c: float = NAN
    energy_model_j: float = NAN
    energy_measured_j: float = NAN
    power_model_w: float = NAN
    power_measured_w: float = NAN
    load_ohm: float = NAN
    lag_s: float = NAN  # live only: newest measurement stamp - window end when computed
    # T - T_e: the electrical terms' window ends this much earlier (0: the same window; NaN:
    # no electrical window, the electrometer stale or not yet vouching)
    electrical_lag_s: float = NAN
    match_source: str = ""  # the measured episodes matched: electrical | tracked
    model_episode_source: str = ""  # the model's episodes from its events | its gap
    agreement_score: float = NAN
    # extras (not in the message)
    t_end_s: float = NAN  # end of the window, measurement time
    t_end_electrical_s: float = NAN  # T_e, end of the electrical terms' window
    event_onset_offset_s: float = NAN  # measured source's median onset delay (matching)
    event_release_offset_s: float = NAN
    lag_correlation: float = NAN
    outcome_source: str = ""
    score_terms: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


EXTRA_FIELDS = (
    "t_end_s",
    "t_end_electrical_s",
    "lag_correlation",
    "outcome_source",
    "score_terms",
    "event_onset_offset_s",
    "event_release_offset_s",
)
# Fields that depend on when the live node computed the window, not on the samples.
LIVE_ONLY_FIELDS = ("lag_s",)
# The fields that map 1:1 onto leaf_interfaces/ComparisonMetrics.
MESSAGE_FIELDS = tuple(
    f.name for f in dataclasses.fields(WindowMetrics) if f.name not in EXTRA_FIELDS
)


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if len(x) else NAN


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _rate(times: np.ndarray, t0: float, t1: float, span: float) -> float:
    if not span > 0:
        return NAN
    return float(np.count_nonzero((times >= t0) & (times <= t1)) / span)


def _covered(t: np.ndarray, t0: float, t1: float) -> float:
    """Duration of [t0, t1] a stream actually covers (a rate over a half-filled window would be
    biased low otherwise)."""
    if len(t) < 2:
        return NAN
    return float(min(t1, t[-1]) - max(t0, t[0]))


def _detector_hold_s() -> float:
    """Longest time leaf_electrometer's detector can hold an event back after its peak before
    it publishes it (its extent mode, the default for voltage and current: the extent and the
    contact-side level, the bounces, and the wait for a neighbouring event still running; the
    fixed-window modes hold 3 windows, <= 75 ms). From the detector's own constants, so that it
    follows them."""
    from leaf_electrometer import detection as d

    win = d.EXTENT_CONTACT_S + max(d.EXTENT_LEVEL_S, d.EXTENT_MAX_S + d.EXTENT_SMOOTH_S)
    return max(2 * win + d.BOUNCE_S, 3 * max(d.DEFAULT_WINDOW_S.values()))


# The electrometer's events lag its samples: every event peaking more than this before the last
# sample of a block whose events have all arrived has arrived (the detector's hold plus 10 ms
# for its sample grid and the end of a spike; compare/data.py electrometer_complete_s)
EVENT_LOOKAHEAD_S = round(_detector_hold_s() + 0.01, 3)
# an electrometer whose events are complete only this far behind the window end has stopped (a
# lost link): the electrical terms are NaN (stale) until it is back, and /diagnostics says so
ELECTROMETER_STALE_S = 5.0


def window_end(data: CompareData, cfg: CompareConfig) -> float:
    """Newest window end T the data allow: the older of the two streams' newest stamps (in
    measurement time), minus settle_s. NaN before both streams have data. The electrometer does
    not hold it back: the terms that need its events end at electrical_end instead."""
    m0, m1 = data.model.span()
    s0, s1 = data.measured.span()
    if not (math.isfinite(m1) and math.isfinite(s1)):
        return NAN
    end = min(m1 - cfg.time_offset_s, s1) - cfg.settle_s
    # a window that ends before both streams have begun holds nothing of one of them (seen
    # when one subscription's queue was taken before the other's on a loaded machine)
    return end if end > max(m0 - cfg.time_offset_s, s0) else NAN


def electrical_end(
    data: CompareData, t_end: float, stale_s: float = ELECTROMETER_STALE_S
) -> float:
    """T_e: the newest end <= t_end for which the electrometer's events are complete (its newest
    vouched sample less EVENT_LOOKAHEAD_S). t_end itself while no electrometer publishes (its
    terms are NaN then); NaN while it cannot vouch for anything (events but no block yet) or is
    stale (stale_s behind t_end; the whole run passes inf: an electrometer that stopped before
    the others still gives the whole run its complete part): never a window its events did not
    complete."""
    if not math.isfinite(t_end):
        return NAN
    if not (data.electrometer_blocks or data.electrical_event_messages):
        return t_end
    e1 = data.electrometer_complete_s - EVENT_LOOKAHEAD_S
    if e1 >= t_end:
        return t_end
    return e1 if t_end - e1 <= stale_s else NAN


def electrometer_state(data: CompareData, t_end: float) -> str:
    """'none' (no electrometer publishes), 'waiting' (it has not vouched for any events yet),
    'stale' (ELECTROMETER_STALE_S behind), 'ok': for /diagnostics."""
    if not (data.electrometer_blocks or data.electrical_event_messages):
        return "none"
    if not math.isfinite(data.electrometer_complete_s):
        return "waiting"
    return "ok" if math.isfinite(electrical_end(data, t_end)) else "stale"


@dataclass
class Context:
    """What every window of one computation shares: the episodes of the three sources (built
    over the whole run, see compare/episodes.py), the TENG prediction and the quantity of the
    electrometer samples. Built once per tick (live) or once per bag (analyze)."""

    teng: ep.TengPrediction | None
    model: ep.SourceEpisodes
    tracked: ep.SourceEpisodes
    electrical: ep.SourceEpisodes
    quantity: str = "voltage"


def context(data: CompareData, cfg: CompareConfig, quantity: str = "voltage") -> Context:
    teng = ep.teng_prediction(data, cfg)
    return Context(
        teng,
        ep.model_episodes(data, cfg, teng, quantity),
        ep.tracked_episodes(data, cfg),
        ep.electrical_episodes(data, cfg),
        quantity,
    )


def cfg_quantity(ctx: Context | None) -> str:
    return ctx.quantity if ctx is not None else "voltage"


@dataclass
class _Span:
    """A window [a, b] of model time with the stamps of the model and measured rows in it."""

    a: float
    b: float
    t_mod: np.ndarray
    t_mea: np.ndarray

    @property
    def cov_mod(self) -> float:
        return _covered(self.t_mod, self.a, self.b)

    @property
    def cov_mea(self) -> float:
        return _covered(self.t_mea, self.a, self.b)

    def rate_args(self) -> tuple[float, float, float]:
        return self.a, self.b, self.cov_mea

    def overlap(self) -> tuple[float, float]:
        """The part both streams cover (NaN, NaN without rows of one of them)."""
        if not (len(self.t_mod) and len(self.t_mea)):
            return NAN, NAN
        return (
            max(self.a, self.t_mod[0], self.t_mea[0]),
            min(self.b, self.t_mod[-1], self.t_mea[-1]),
        )


def _shifted(data: CompareData, a: float, b: float, offset: float) -> np.ndarray:
    """Stamps of the measured rows in the model-time window [a, b], shifted into model time."""
    return data.measured.between(a - offset, b - offset)["t"] + offset


def compute_window(
    data: CompareData,
    t_end: float,
    cfg: CompareConfig,
    window_s: float | None = None,
    ctx: Context | None = None,
    t_end_electrical: float | None = None,
    match_source: str | None = None,
    model_episode_source: str | None = None,
) -> WindowMetrics:
    """Metrics of the window (t_end - window_s, t_end] of measurement time. The terms that need
    the electrometer (its impact rate, the matching against its episodes with the charge per
    contact of both sides and the model's impact rate they are compared with, energy and power
    of both sides) cover (T_e - window_s, T_e] instead, T_e = t_end_electrical (None: t_end;
    NaN: those terms NaN; window.electrical_end gives it). match_source: electrical or tracked
    instead of cfg.match_source (analyze: the live window's, which "auto" decided from what had
    arrived then); model_episode_source likewise ("events" | "gap": the model's episodes from
    its contact events, or from its gap while none had arrived). ctx: the shared episodes
    (built from `data` when not given)."""
    w = cfg.window_s if window_s is None else window_s
    dt = 1.0 / cfg.resample_hz
    out = WindowMetrics(window_s=w, t_end_s=t_end, event_match_tolerance_s=cfg.event_tolerance_s)
    offset = cfg.time_offset_s

    def select(off: float):
        # model-time window [a, b]; measurement rows shifted by off into model time
        a, b = t_end - w + off, t_end + off
        mod = data.model.between(a, b)
        mea = data.measured.between(a - off, b - off)
        mea = dict(mea, t=mea["t"] + off)
        return a, b, mod, mea

    a, b, mod, mea = select(offset)
    # Phase lag on the artificial leaf's y_c (the paper's Fig. 5 quantity); natural as fallback.
    lag, corr = NAN, NAN
    for col in ("yc_a", "yc_n"):
        g1, x1 = signals.resample(mod["t"], mod[col], a, b, dt)
        g2, x2 = signals.resample(mea["t"], mea[col], a, b, dt)
        if len(g1) and len(g2):
            lo, hi = max(g1[0], g2[0]), min(g1[-1], g2[-1])
            x1 = np.interp(np.arange(lo, hi + dt / 2, dt), g1, x1)
            x2 = np.interp(np.arange(lo, hi + dt / 2, dt), g2, x2)
            lag, corr = signals.cross_correlation_lag(x1, x2, dt, cfg.max_lag_s)
            if math.isfinite(lag):
                break
    out.phase_lag_s, out.lag_correlation = lag, corr
    if cfg.offset_mode == "estimate" and math.isfinite(lag):
        # measured(t) ~ model(t - lag): shifting the measurement by -lag aligns it.
        offset = cfg.time_offset_s - lag
        a, b, mod, mea = select(offset)
    out.time_offset_s = offset
    out.samples_model = len(mod["t"])
    out.samples_measured = len(mea["t"])

    # RMS errors: model interpolated at the (aligned) measurement stamps inside the model span.
    if len(mod["t"]) >= 2 and len(mea["t"]):
        inside = (mea["t"] >= mod["t"][0]) & (mea["t"] <= mod["t"][-1])
        tm = mea["t"][inside]
        for col, name, is_angle in (
            ("theta_n", "rms_phi_natural_rad", True),
            ("theta_a", "rms_phi_artificial_rad", True),
            ("yc_n", "rms_yc_natural_m", False),
            ("yc_a", "rms_yc_artificial_m", False),
        ):
            ok = np.isfinite(mod[col])
            if np.count_nonzero(ok) < 2:
                continue
            ref = np.interp(tm, mod["t"][ok], mod[col][ok])
            diff = mea[col][inside] - ref
            setattr(out, name, _rms(_wrap(diff) if is_angle else diff))

    # Dominant frequency and damping of each leaf's y_c, model and measurement, over the span
    # both cover: a model that ran (or restarted) before the measurement began would otherwise
    # be analysed over a different stretch of time (the virtual rig's start-up, a late camera).
    s0, s1 = a, b
    if len(mod["t"]) and len(mea["t"]):
        s0, s1 = max(a, mod["t"][0], mea["t"][0]), min(b, mod["t"][-1], mea["t"][-1])
    names, xs = [], []
    for src, rows in (("model", mod), ("measured", mea)):
        for col, leaf in (("yc_n", "natural"), ("yc_a", "artificial")):
            names.append(f"{leaf}_{src}")
            xs.append(signals.resample(rows["t"], rows[col], s0, s1, dt)[1])
    # the four spectra in one batch (equal lengths: the same span and grid)
    freqs = signals.dominant_frequencies(xs, dt, cfg.freq_min_hz, cfg.freq_max_hz)
    for name, x, f in zip(names, xs, freqs):
        setattr(out, f"freq_{name}_hz", f)
        setattr(out, f"damping_{name}", signals.damping_ratio(x, dt, f))

    # Contacts: episodes of each source (leaf_common.contacts), built over the whole run and
    # counted/matched inside the window; the electrical events shifted by the offset.
    teng = ep.teng_prediction(data, cfg) if ctx is None else ctx.teng
    model_src = model_episode_source or ep.model_source(data)
    if ctx is None or model_src != ep.model_source(data):
        model_eps = ep.model_episodes(data, cfg, teng, cfg_quantity(ctx), model_src)
    else:
        model_eps = ctx.model
    out.model_episode_source = model_src
    tracked_eps = ep.tracked_episodes(data, cfg) if ctx is None else ctx.tracked
    elec_eps = ep.electrical_episodes(data, cfg) if ctx is None else ctx.electrical
    mech = _Span(a, b, mod["t"], mea["t"])
    # the electrical terms' window: (T_e - w, T_e], the same offset (the newest estimate)
    te = t_end if t_end_electrical is None else t_end_electrical
    out.t_end_electrical_s = te
    out.electrical_lag_s = t_end - te
    elec = None
    if te == t_end:
        elec = mech
    elif math.isfinite(te):
        ae, be = te - w + offset, te + offset
        elec = _Span(ae, be, data.model.between(ae, be)["t"], _shifted(data, ae, be, offset))
    out.impact_rate_tracked_hz = _rate(tracked_eps.onsets + offset, a, b, mech.cov_mea)
    if data.electrical_event_messages and elec is not None:
        out.impact_rate_electrical_hz = _rate(elec_eps.onsets + offset, *elec.rate_args())
    src = match_source or cfg.match_source
    if src == "auto":
        src = "electrical" if data.electrical_event_messages else "tracked"
    out.match_source = src
    measured_eps = elec_eps if src == "electrical" else tracked_eps
    out.load_ohm = cfg.load_ohm
    # the matching and the model's rate go with the measured side they are compared with
    match = elec if src == "electrical" else mech
    if match is not None:
        out.impact_rate_model_hz = _rate(model_eps.onsets, match.a, match.b, match.cov_mod)
        lo, hi = match.overlap()
        if hi > lo:
            c = ep.compare_contacts(model_eps, measured_eps, offset, lo, hi, cfg)
            out.event_precision, out.event_recall = c.precision, c.recall
            p, r = c.precision, c.recall
            if math.isfinite(p) and math.isfinite(r):
                out.event_f1 = 2 * p * r / (p + r) if p + r > 0 else 0.0
            elif math.isfinite(p) or math.isfinite(r):
                out.event_f1 = 0.0  # events on one side only: none of them matched
            out.episodes_model, out.episodes_measured = c.episodes_model, c.episodes_measured
            out.event_onset_offset_s, out.event_release_offset_s = (
                c.onset_offset_s,
                c.release_offset_s,
            )
            out.charge_per_contact_model_c = c.charge_model_c
            if src == "electrical":
                out.charge_per_contact_measured_c = c.charge_measured_c
    if elec is not None:
        lo, hi = elec.overlap()
        if hi > lo:
            out.energy_model_j = ep.energy_model(teng, lo, hi)
            out.power_model_w = out.energy_model_j / (hi - lo)
            out.energy_measured_j = ep.energy_measured(
                data, cfg_quantity(ctx), cfg.load_ohm, lo - offset, hi - offset
            )
            out.power_measured_w = out.energy_measured_j / (hi - lo)

    # Outcome class of both sides by the same criteria.
    release = cfg.contact_gap_m + cfg.hysteresis_m
    out.outcome_model, out.outcome_source = classify_window(
        mod["t"],
        mod["gap"],
        mod["phi_a"],
        contact_gap_m=cfg.contact_gap_m,
        flip_angle_rad=cfg.flip_angle_rad,
        release_gap_m=release,
    )
    out.outcome_measured, _ = classify_window(
        mea["t"],
        mea["sep"],
        mea["phi_a"],
        contact_gap_m=cfg.contact_gap_m,
        flip_angle_rad=cfg.flip_angle_rad,
        release_gap_m=release,
    )

    out.agreement_score, out.score_terms = agreement_score(out, cfg)
    return out
