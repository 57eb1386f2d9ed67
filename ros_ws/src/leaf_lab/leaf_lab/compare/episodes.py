"""Contact episodes of the three sources, their matching, and charge/energy per contact.

The episode rule is leaf_common.contacts (one definition for the model's events, the tracked gap
and the electrical events). Episodes are built over the whole recorded run (so a window sees the
same episodes as the whole run does), then counted and matched inside a window.

Predicted charge and energy: from the model's ContactEvent.charge_c where the model provides it;
otherwise from the same TENG relations the virtual electrometer integrates
(leaf_common.teng.TengCircuit), driven by the model's gap (0 in contact) with the configured
TENG parameters and load. The charge of a contact is Q(onset - w) - Q(onset + w), w =
charge_window_s: the definition of the virtual electrometer's truth and the detector's window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from leaf_common.contacts import (
    IMPACT,
    SEPARATION,
    Episode,
    episodes,
    gap_transitions,
    match_episode_times,
)
from leaf_common.teng import TengCircuit, TengParams
from leaf_lab.compare import incremental
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData

NAN = float("nan")
SUBSTEPS = 20  # TENG steps per model sample in the fallback prediction (100 us at 500 Hz)
# a predicted charge per contact whose reach ends this long before the newest Q(t) sample is
# final (the Q(t) samples around it no longer change: the TENG is extended, the model's blocks
# arrive in order) and is kept instead of being recomputed at every tick of the whole run
CHARGE_FINAL_S = 1.0
KINDS = (IMPACT, SEPARATION)


@dataclass
class SourceEpisodes:
    """One source's episodes with, per episode, the charge/energy of its onset event."""

    episodes: list[Episode]
    onset_charge_c: np.ndarray  # |charge| moved at the onset (NaN unknown)

    # built once per SourceEpisodes (read by every window of a tick, every window of analyze)
    @cached_property
    def onsets(self) -> np.ndarray:
        return np.array([e.onset_s for e in self.episodes], float)

    @cached_property
    def releases(self) -> np.ndarray:
        return np.array([e.release_s for e in self.episodes], float)


def _event_transitions(rows: dict[str, np.ndarray], cache: dict) -> tuple[list, int]:
    """(time, kind) of every event row, extended by the new rows while the rows before them
    are unchanged; with the generation of that list (a new one when it was rebuilt)."""
    t_all, kinds = rows["t"], rows["kind"]
    n, n0 = len(t_all), cache.get("n", 0)
    if not (
        0 < n0 <= n
        and t_all[n0 - 1] == cache["t_last"]
        # a late row sorted in before the cached end shifts the rows (rebuilt)
        and int(np.searchsorted(t_all, cache["t_last"], side="right")) == cache["n_le"]
    ):
        cache.update(trans=[], n=0, gen=cache.get("gen", 0) + 1)
        n0 = 0
    trans = cache["trans"] + [(float(t), KINDS[int(k)]) for t, k in zip(t_all[n0:], kinds[n0:])]
    if n:
        last = t_all[n - 1]
        n_le = int(np.searchsorted(t_all, last, side="right"))
        cache.update(trans=trans, n=n, t_last=last, n_le=n_le)
    return trans, cache["gen"]


def _from_events(
    rows: dict[str, np.ndarray], merge_gap_s: float, cache: dict | None = None
) -> SourceEpisodes:
    """cache: per event series (its `derived`), to extend transitions and episodes by the new
    events only (live ticks; compare/incremental.py episodes_of)."""
    if cache is None:
        trans = [(float(t), KINDS[int(k)]) for t, k in zip(rows["t"], rows["kind"])]
        eps = episodes(trans, merge_gap_s)
    else:
        trans, gen = _event_transitions(rows, cache.setdefault("transitions", {}))
        eps = incremental.episodes_of(cache.setdefault("episodes", {}), trans, merge_gap_s, gen)
    charge = np.array(
        [abs(rows["charge"][e.onset_index]) if e.onset_index >= 0 else NAN for e in eps], float
    )
    return SourceEpisodes(eps, charge)


def _from_gap(
    t: np.ndarray, gap: np.ndarray, cfg: CompareConfig, cache: dict | None = None
) -> SourceEpisodes:
    """cache: per series, to extend the transitions and episodes by the new rows only (live
    ticks)."""
    if cache is None:
        trans = gap_transitions(t, gap, cfg.episode_gap_m, cfg.hysteresis_m)
        eps = episodes(trans, cfg.merge_gap_s)
    else:
        trans = incremental.transitions(cache, t, gap, cfg.episode_gap_m, cfg.hysteresis_m)
        eps = incremental.episodes_of(
            cache.setdefault("episodes", {}), trans, cfg.merge_gap_s, cache.get("gen", 0)
        )
    return SourceEpisodes(eps, np.full(len(eps), NAN))


@dataclass
class TengPrediction:
    t: np.ndarray
    q: np.ndarray  # transferred charge [C]
    p: np.ndarray  # power into the load I^2 R [W], held over the step after each sample
    load_ohm: float
    source: tuple = ()  # what Q(t) was computed from (the model's blocks, or the TENG's key)
    # np.median(np.diff(t)), kept from the counts of the step values as t grows (NaN: compute)
    dt_median: float = NAN


class _StepMedian:
    """np.median of a growing array of steps, exactly, from the counts of its values: the
    stamps' steps take a handful of distinct values (0.002 s with its float jitter), so the
    median of the whole run costs O(distinct values) per tick instead of O(run)."""

    def __init__(self) -> None:
        self.counts: dict[float, int] = {}
        self.n = 0

    def add(self, steps: np.ndarray) -> None:
        values, counts = np.unique(steps, return_counts=True)
        for v, c in zip(values.tolist(), counts.tolist()):
            self.counts[v] = self.counts.get(v, 0) + c
        self.n += len(steps)

    def median(self) -> float:
        if not self.n or len(self.counts) > 1000 or any(math.isnan(v) for v in self.counts):
            # none, steps of every size (no gain over np.median), or NaN steps (np.median
            # gives NaN): left to np.median
            return NAN
        lo, hi = (self.n - 1) // 2, self.n // 2  # the middle element(s) in sorted order
        seen, a = 0, None
        for v in sorted(self.counts):
            seen += self.counts[v]
            if a is None and seen > lo:
                a = v
            if seen > hi:
                return a if lo == hi else float(np.mean([a, v]))
        return NAN


class _Grow:
    """An append-only float64 array with spare capacity (doubled when full): the predictions'
    whole-run arrays, extended at every tick by the new samples without copying the run (the
    joined arrays were ~2.7 MB copied per tick after 3 minutes at 500 Hz). Values once written
    never change, so a view handed out stays valid."""

    def __init__(self, values: np.ndarray | None = None) -> None:
        self._buf = np.empty(1024)
        self.n = 0
        if values is not None:
            self.extend(values)

    def extend(self, values: np.ndarray) -> None:
        k = len(values)
        if self.n + k > len(self._buf):
            buf = np.empty(max(2 * (self.n + k), 1024))
            buf[: self.n] = self._buf[: self.n]
            self._buf = buf
        self._buf[self.n : self.n + k] = values
        self.n += k

    def view(self) -> np.ndarray:
        return self._buf[: self.n]


def _blocks_prediction(data: CompareData, cfg: CompareConfig) -> TengPrediction | None:
    """Q(t) from the model's /model/electrical charge blocks, extended by the new rows (the
    same samples and arithmetic as one pass: finite values, one sample per stamp)."""
    mc = data.model_charge.all()
    raw_t, raw_q = mc["t"], mc["q"]
    c = data.model_charge.derived.get("prediction")
    if not (
        c
        and c["load"] == cfg.load_ohm
        and 0 < c["rows"] <= len(raw_t)
        and raw_t[0] == c["raw_first"]
        and raw_t[c["rows"] - 1] == c["raw_last"]
    ):
        if not len(raw_t):
            return None
        c = data.model_charge.derived["prediction"] = {
            "load": cfg.load_ohm,
            "rows": 0,
            "raw_first": raw_t[0],
            "finite": 0,
            "t": _Grow(),
            "q": _Grow(),
            "p": _Grow(),
            "steps": _StepMedian(),
        }
    r0 = c["rows"]
    if len(raw_t) > r0:
        t_new, q_new = raw_t[r0:], raw_q[r0:]
        ok = np.isfinite(q_new)
        t_new, q_new = t_new[ok], q_new[ok]
        c["finite"] += len(t_new)
        c["rows"], c["raw_last"] = len(raw_t), raw_t[-1]
        # one sample per stamp: the blocks' stamps (header + i * period) repeat where blocks
        # overlap (seen: 3287 of 13310 in a rig run), and dQ over dt = 0 made the energy 1e15x
        prev_t = c["t"].view()[-1:]
        keep = np.diff(np.concatenate([prev_t, t_new]), prepend=-np.inf)[len(prev_t) :] > 0
        t_new, q_new = t_new[keep], q_new[keep]
        if len(t_new):
            dt = np.diff(np.concatenate([prev_t, t_new]))
            dq = np.diff(np.concatenate([c["q"].view()[-1:], q_new]))
            i = dq / dt
            if not len(prev_t):
                i = np.concatenate([[0.0], i])  # the first sample: no current before it
            c["steps"].add(dt)
            c["t"].extend(t_new)
            c["q"].extend(q_new)
            c["p"].extend(i * i * cfg.load_ohm)
    if c["finite"] < 3 or c["t"].n < 3:
        return None
    return TengPrediction(
        c["t"].view(),
        c["q"].view(),
        c["p"].view(),
        cfg.load_ohm,
        ("blocks",),
        c["steps"].median(),
    )


def teng_prediction(data: CompareData, cfg: CompareConfig) -> TengPrediction | None:
    """The model's predicted Q(t): its own /model/electrical charge where it publishes one
    (leaf_sim.electrical, the same TENG), else the TENG driven by the model's gap over the whole
    run (NaN-free samples only). Power into the load: (dQ/dt)^2 R per step. Both are extended
    by the new rows at each live tick (bit-identical to analyze's single pass)."""
    # The rig's energies from these blocks were once 400x too high: the world sim published its
    # own TENG blocks on /model/electrical too (not remapped), so Q(t) jumped between two runs;
    # ingest now keeps only the blocks in the model states' frame.
    blocks = _blocks_prediction(data, cfg)
    if blocks is not None:
        return blocks
    mod = data.model.all()
    key = (cfg.teng_area_m2, cfg.teng_sigma_c_m2, cfg.teng_d0_m, cfg.load_ohm)
    c = data.teng_cache
    raw_t = mod["t"]
    if not (
        c
        and c["key"] == key
        and 0 < c["rows"] <= len(raw_t)
        and raw_t[0] == c["raw_first"]
        and raw_t[c["rows"] - 1] == c["raw_last"]
    ):
        # new run, other parameters, or rows inserted before the cached end (a re-sorted
        # series): from the start
        c = _teng_start(mod, key)
        if c is None:
            return None
        data.teng_cache = c
    if len(raw_t) > c["rows"]:
        _teng_extend(c, mod)
    if c["t"].n < 3:
        return None
    return TengPrediction(
        c["t"].view(),
        c["q"].view(),
        c["p"].view(),
        cfg.load_ohm,
        ("teng", *key),
        c["steps"].median(),
    )


def _teng_start(mod: dict, key: tuple) -> dict | None:
    """A new TENG prediction: the circuit and its first sample."""
    t, g = mod["t"], mod["teng_gap"]
    ok = np.isfinite(g)
    t, g = t[ok], g[ok]
    if len(t) < 3:
        return None
    # The step is the model's sample period rounded to 10 us (stamps of ~1.8e9 s carry 0.2 us
    # of float jitter), so the live chunks and analyze's single pass agree
    dt = round(float(np.median(np.diff(t))), 5)
    if not 1e-5 <= dt <= 1e-2:
        return None
    circuit = TengCircuit(TengParams(*key), dt / SUBSTEPS)
    q_first, _, _ = circuit.step(g[:1])
    first = int(np.flatnonzero(ok)[0])
    return {
        "key": key,
        "circuit": circuit,
        # the NaN-free samples so far, their Q and power; rows = raw rows taken
        "t": _Grow(t[:1]),
        "g": _Grow(g[:1]),
        "q": _Grow(q_first[-1:]),
        "p": _Grow(np.zeros(1)),
        "steps": _StepMedian(),
        "rows": first + 1,
        "raw_first": mod["t"][0],
        "raw_last": mod["t"][first],
    }


def _teng_extend(c: dict, mod: dict) -> None:
    """Extend the prediction by the raw rows after c["rows"] (their NaN-free samples): the
    same arithmetic per sample as one pass over the whole run, O(new rows) per tick."""
    r0, n = c["rows"], len(mod["t"])
    t_new, g_new = mod["t"][r0:], mod["teng_gap"][r0:]
    ok = np.isfinite(g_new)
    t_new, g_new = t_new[ok], g_new[ok]
    c["rows"], c["raw_last"] = n, mod["t"][n - 1]
    if not len(t_new):
        return
    # SUBSTEPS per model interval, the gap interpolated linearly (leaf_sim.electrical and the
    # virtual 6517B do the same at 20 us): holding the gap over a whole 2 ms sample makes the
    # current spikier and the energy ~20 % larger. Anchored on the model's samples, so the
    # result does not depend on how the run is cut into chunks.
    g0 = np.concatenate([c["g"].view()[-1:], g_new[:-1]])
    frac = np.arange(1, SUBSTEPS + 1) / SUBSTEPS
    gf = (g0[:, None] + (g_new - g0)[:, None] * frac[None, :]).ravel()
    qf, _, _ = c["circuit"].step(gf)
    q_new = qf[SUBSTEPS - 1 :: SUBSTEPS]
    # Q read at the model's stamps; power (dQ/dt)^2 R of each sample period, as the 6517B's
    # readings average over theirs
    dq = np.diff(np.concatenate([c["q"].view()[-1:], q_new]))
    dt = np.diff(np.concatenate([c["t"].view()[-1:], t_new]))
    c["steps"].add(dt)
    i = dq / np.maximum(dt, 1e-12)
    load = c["key"][3]
    c["t"].extend(t_new)
    c["g"].extend(g_new)
    c["q"].extend(q_new)
    c["p"].extend(i * i * load)


def predicted_charge(teng: TengPrediction, t: float, w: float, estimator: str) -> float:
    """|charge| moved at a contact at time t, from the TENG's Q(t).

    "step": Q(t - w) - Q(t + w), the physical charge step (the virtual 6517B's truth).
    "detector": what leaf_electrometer's detector reports for a spike at t, the same estimator
    applied to the prediction: the integral of I over t +- w minus a linear baseline, the mean
    current over the 2w-long segments on both sides (detection.py _emit). The current before a
    contact (the gap closing) and after it is part of that baseline, so this is smaller than the
    step (0.55 vs 0.65 nC per contact at mu = 0.6, 6 m/s).
    "extent": the detector's default for current/voltage (detection.extent_charge, the event's
    own extent against its contact-side level) on the prediction's current, noise-free."""
    if estimator == "extent":
        return _extent_prediction(teng, t)
    if estimator == "step":
        q0, q1 = np.interp([t - w, t + w], teng.t, teng.q)
        return float(abs(q0 - q1))
    side = 2 * w
    qa, q0, q1, qb = np.interp([t - w - side, t - w, t + w, t + w + side], teng.t, teng.q)
    # transferred charge Q falls at an impact: the current into the load is -dQ/dt
    inside = q0 - q1
    pre, post = qa - q0, q1 - qb
    return float(abs(inside - 0.5 * (pre + post) * (2 * w) / side))


def _extent_prediction(teng: TengPrediction, t: float) -> float:
    from leaf_electrometer.detection import extent_charge

    # the whole-run median step (kept by the prediction as the run grows)
    dt = teng.dt_median if math.isfinite(teng.dt_median) else float(np.median(np.diff(teng.t)))
    # Only the samples around t: extent_charge reads at most EXTENT_CONTACT_S + EXTENT_LEVEL_S
    # (+ its guard and smoothing) beyond the peak, itself within 5 ms of t; a slice of 0.25 s
    # (or 150 steps) on each side holds every sample it reads, so the result is the one over
    # the whole run's current (was: the current of the whole run computed for every contact).
    half = max(0.25, 150 * dt)
    j0, j1 = np.searchsorted(teng.t, [t - half, t + half])
    tq, qq = teng.t[j0 : j1 + 1], teng.q[j0 : j1 + 1]
    # the current of each model sample period (as a whole-period reading averages it)
    i = np.diff(qq) / np.maximum(np.diff(tq), 1e-12)
    ti = tq[1:]
    near = np.flatnonzero(np.abs(ti - t) <= 0.005)
    if not near.size:
        return NAN
    peak = int(near[np.argmax(np.abs(i[near]))])
    # an onset: Q falls (the current's sign at the peak), the laminae touch after it
    dq, _, _, _ = extent_charge(i, peak, float(np.sign(i[peak])), True, 0.0, dt)
    return float(abs(dq))


def charge_reading(cfg: CompareConfig, quantity: str) -> tuple[float, str]:
    """(half window w, estimator) of the predicted charge: what the electrometer's detector
    does for this quantity (its window default unless charge_window_s is set; the step for
    charge readings, which the detector takes without side baselines)."""
    from leaf_electrometer.detection import DEFAULT_WINDOW_S

    w = cfg.charge_window_s or DEFAULT_WINDOW_S.get(quantity, DEFAULT_WINDOW_S["voltage"])
    estimator = cfg.charge_estimator
    if estimator == "detector" and quantity == "charge":
        estimator = "step"
    elif estimator == "detector" and not cfg.charge_window_s:
        estimator = "extent"  # the detector's default for current/voltage: no fixed window
    return w, estimator


def model_source(data: CompareData) -> str:
    """'events' once the model has sent a contact event, else 'gap' (episodes from its gap)."""
    return "events" if data.model_event_messages else "gap"


def model_episodes(
    data: CompareData,
    cfg: CompareConfig,
    teng: TengPrediction | None,
    quantity: str = "voltage",
    source: str | None = None,
) -> SourceEpisodes:
    """From the model's contact events, or (when it publishes none) from its gap; source
    ("events" | "gap") instead of that choice (analyze: the live window's, made from what had
    arrived then). Charge per onset: the TENG prediction read by charge_estimator (with
    "step", the event's own charge_c where the model sends one: leaf_sim.electrical computes
    that step)."""
    if (source or model_source(data)) == "events":
        src = _from_events(data.model_events.all(), cfg.merge_gap_s, data.model_events.derived)
    else:
        mod = data.model.all()
        src = _from_gap(mod["t"], mod["gap"], cfg, data.model.derived.setdefault("gap", {}))
    if teng is not None:
        w, estimator = charge_reading(cfg, quantity)
        reach = {"detector": 3 * w, "extent": 0.1}.get(estimator, w)
        # final values by onset, valid while Q(t) has the same start and source (np.interp at
        # four points reads only the samples around them: a kept value is the one a single
        # pass over the whole run gives, as analyze's)
        key = (w, estimator, teng.t[0], teng.load_ohm, teng.source)
        cache = data.charge_cache
        if cache.get("key") != key:
            cache.clear()
            cache.update(key=key, values={})
        values, final_before = cache["values"], teng.t[-1] - CHARGE_FINAL_S
        for k, e in enumerate(src.episodes):
            if not math.isfinite(e.onset_s):
                continue
            if estimator == "step" and math.isfinite(src.onset_charge_c[k]):
                continue  # the model's own event charge is the step Q(t + w) - Q(t - w)
            if e.onset_s - reach < teng.t[0] or e.onset_s + reach > teng.t[-1]:
                continue  # the window reaches outside the modelled stretch
            q = values.get(e.onset_s)
            if q is None:
                q = predicted_charge(teng, e.onset_s, w, estimator)
                if e.onset_s + reach < final_before:
                    values[e.onset_s] = q
            src.onset_charge_c[k] = q
    return src


def tracked_episodes(data: CompareData, cfg: CompareConfig) -> SourceEpisodes:
    mea = data.measured.all()
    return _from_gap(mea["t"], mea["sep"], cfg, data.measured.derived.setdefault("sep", {}))


def electrical_episodes(data: CompareData, cfg: CompareConfig) -> SourceEpisodes:
    return _from_events(
        data.electrical_events.all(), cfg.merge_gap_s, data.electrical_events.derived
    )


@dataclass
class ContactMetrics:
    episodes_model: int = 0
    episodes_measured: int = 0
    precision: float = NAN
    recall: float = NAN
    onset_offset_s: float = NAN
    release_offset_s: float = NAN
    charge_model_c: float = NAN
    charge_measured_c: float = NAN
    charge_pairs: int = 0


def _inside(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return np.isfinite(x) & (x >= lo) & (x <= hi)


def _near(x: np.ndarray, lo: float, hi: float, tol: float) -> np.ndarray:
    return np.isfinite(x) & (x >= lo - tol) & (x <= hi + tol)


def compare_contacts(
    model: SourceEpisodes,
    measured: SourceEpisodes,
    offset_s: float,
    lo: float,
    hi: float,
    cfg: CompareConfig,
) -> ContactMetrics:
    """Match the episodes of [lo, hi] (model time; measured shifted by offset_s into it).

    Onsets and releases are the events: precision = matched measured events / measured events,
    recall = matched model events / model events, counting events inside [lo, hi]; events up to
    one tolerance outside take part in the matching, so that a pair straddling the edge is not a
    miss. Charge per contact: the mean over the episodes with an onset inside [lo, hi] (model
    and measured each over their own episodes), and the number of onset-matched pairs."""
    tol = cfg.event_tolerance_s
    out = ContactMetrics()
    mo, mr = model.onsets, model.releases
    so, sr = measured.onsets + offset_s, measured.releases + offset_s
    reach = max(tol, cfg.offset_search_s)
    keep_m = np.flatnonzero(_near(mo, lo, hi, reach) | _near(mr, lo, hi, reach))
    keep_s = np.flatnonzero(_near(so, lo, hi, reach) | _near(sr, lo, hi, reach))
    mo_k, mr_k, so_k, sr_k = mo[keep_m], mr[keep_m], so[keep_s], sr[keep_s]
    m = match_episode_times(mo_k, mr_k, so_k, sr_k, tol, cfg.offset_search_s)
    out.onset_offset_s, out.release_offset_s = m.onset_offset_s, m.release_offset_s
    in_mo, in_mr = _inside(mo_k, lo, hi), _inside(mr_k, lo, hi)
    in_so, in_sr = _inside(so_k, lo, hi), _inside(sr_k, lo, hi)
    n_model = int(in_mo.sum() + in_mr.sum())
    n_meas = int(in_so.sum() + in_sr.sum())
    hit_m = sum(1 for i, _ in m.onset_pairs if in_mo[i]) + sum(
        1 for i, _ in m.release_pairs if in_mr[i]
    )
    hit_s = sum(1 for _, j in m.onset_pairs if in_so[j]) + sum(
        1 for _, j in m.release_pairs if in_sr[j]
    )
    out.precision = hit_s / n_meas if n_meas else NAN
    out.recall = hit_m / n_model if n_model else NAN
    out.episodes_model = int(in_mo.sum())
    out.episodes_measured = int(in_so.sum())
    qm = model.onset_charge_c[keep_m][in_mo]
    qs = measured.onset_charge_c[keep_s][in_so]
    out.charge_model_c = float(np.mean(qm[np.isfinite(qm)])) if np.isfinite(qm).any() else NAN
    out.charge_measured_c = float(np.mean(qs[np.isfinite(qs)])) if np.isfinite(qs).any() else NAN
    out.charge_pairs = len(m.onset_pairs)
    return out


def energy_model(teng: TengPrediction | None, lo: float, hi: float) -> float:
    """Predicted energy into the load over [lo, hi] (sum of I^2 R dt over the model steps)."""
    if teng is None or not hi > lo:
        return NAN
    # teng.t is increasing: the rows lo <= t < hi by bisection, not a mask over the whole run
    i0, i1 = np.searchsorted(teng.t, [lo, hi], side="left")
    if i1 - i0 < 2:
        return NAN
    dt = teng.dt_median
    if not math.isfinite(dt):
        dt = float(np.median(np.diff(teng.t)))
    return float(np.sum(teng.p[i0:i1]) * dt)


def energy_measured(
    data: CompareData, quantity: str, load_ohm: float, lo: float, hi: float
) -> float:
    """Measured energy into the load over [lo, hi] from the electrometer samples: sum of
    V^2/R dt (voltage) or I^2 R dt (current); NaN for charge readings or without samples."""
    if quantity not in ("voltage", "current") or not hi > lo:
        return NAN
    rows = data.voltage.between(lo, hi)
    v, dt = rows["v"], rows["dt"]
    ok = np.isfinite(v) & np.isfinite(dt)
    if np.count_nonzero(ok) < 2:
        return NAN
    v, dt = v[ok], dt[ok]
    if quantity == "voltage":
        return float(np.sum(v * v * dt) / load_ohm)
    return float(np.sum(v * v * dt) * load_ohm)
