"""The contact comparison against code it did not write: leaf_sim's model (its impact,
rebound and separation events) and leaf_electrometer's detector (spikes in a TENG voltage
sampled like the 6517B), with the world equal to the model -- the virtual rig without its
real-time chain. The same contacts must come out on both sides, with the same charge."""

import numpy as np
import pytest

from leaf_common.teng import TengCircuit, TengParams
from leaf_electrometer.detection import EventDetector
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.summary import whole_run
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate

T0 = 1000.0  # stamps far from 0


def _rig(mu: float, t_end: float = 8.0) -> CompareData:
    res = simulate(
        load_pair().replace({"wind.speed_mps": 6.0, "mu": mu, "kappa": 1.0}),
        t_end,
        output_dt_s=2e-3,
    )
    teng_gap = np.maximum(res.gap_m, 0.0)  # 0 in contact, as the virtual 6517B is driven
    # the instrument: the TENG at 20 us, V averaged over each 2 ms reading (500 Hz), 5 mV noise
    dt, n = 20e-6, 100
    tf = np.arange(0.0, res.t_s[-1], dt)
    gf = np.where(np.interp(tf, res.t_s, res.gap_m) <= 0, 0.0, np.interp(tf, res.t_s, teng_gap))
    _, _, v = TengCircuit(TengParams(), dt).step(gf)
    m = len(v) // n * n
    volts = v[:m].reshape(-1, n).mean(1) + np.random.default_rng(1).normal(0, 5e-3, m // n)
    t_read = tf[:m:n]
    det = EventDetector("voltage", n * dt, load_ohm=10e6)
    events = []
    for k in range(0, len(volts), 250):  # blocks of 0.5 s, as the driver publishes them
        events += det.process(volts[k : k + 250], T0 + t_read[k])
    data = CompareData()
    data.run_start_s = T0
    for k in range(len(res.t_s)):
        row = (res.theta_e[k, 0], res.theta_e[k, 1], res.y_c[k, 0], res.y_c[k, 1])
        data.model.append(T0 + res.t_s[k], *row, res.gap_m[k], res.phi[k, 1], teng_gap[k])
        data.measured.append(T0 + res.t_s[k], *row, res.gap_m[k], res.phi[k, 1], res.gap_m[k])
    for e in res.events:
        data.model_events.append(
            T0 + e.t_s, 0 if e.kind == "impact" else 1, np.nan, np.nan, np.nan
        )
    data.model_event_messages = len(res.events)
    for e in events:
        data.electrical_events.append(
            e.time_s, 0 if e.kind == "impact" else 1, e.charge_c, e.energy_j, e.load_ohm
        )
    data.electrical_event_messages = len(events)
    data.voltage.extend(T0 + t_read, volts, np.full(len(volts), n * dt))
    # the driver's blocks vouch for the events up to their last reading (compare/ingest.py)
    data.electrometer_blocks = len(range(0, len(volts), 250))
    data.electrometer_complete_s = T0 + t_read[-1]
    return data


def test_repeated_impacts_are_the_same_contacts_with_the_same_charge():
    """mu = 0.6 at 6 m/s: one contact per 2 s gust, which the model reports as an impact, a
    2.6 ms rebound and a re-contact; merged into one episode it matches the electrical one
    (onset and release) and the charge the detector measures is the predicted one."""
    data = _rig(0.6)
    run = whole_run(data, CompareConfig())
    assert run.match_source == "electrical"
    assert run.episodes_model == run.episodes_measured == 4
    assert run.event_precision == 1.0 and run.event_recall == 1.0
    assert run.impact_rate_electrical_hz == pytest.approx(run.impact_rate_model_hz, rel=0.05)
    assert run.charge_per_contact_measured_c == pytest.approx(
        run.charge_per_contact_model_c, rel=0.05
    )
    # at most S sigma (0.9 nC, from the widest opening to contact)
    assert 0.4e-9 < run.charge_per_contact_model_c < 0.9e-9
    assert run.energy_measured_j == pytest.approx(run.energy_model_j, rel=0.3)
    assert run.agreement_score >= 0.95
    # the detector's reading of a contact (its own extent, leaf_electrometer.detection) takes
    # more of the charge than the step over the fixed +-15 ms window did (the slow approach's
    # current before it)
    step = whole_run(data, CompareConfig(charge_estimator="step"))
    assert step.charge_per_contact_model_c < run.charge_per_contact_model_c
    # without merging bounces the model has two impacts per contact (the old 0.33/0.17)
    raw = whole_run(data, CompareConfig(merge_gap_s=0.0))
    assert raw.episodes_model == 8 and raw.event_recall < 0.6


def test_constant_contact_has_no_events_on_either_side():
    run = whole_run(_rig(1.0), CompareConfig())
    assert run.outcome_model == run.outcome_measured == "constant_contact"
    assert run.episodes_model == 0 and run.episodes_measured == 0
    assert run.impact_rate_tracked_hz == 0.0


def test_the_prediction_is_leaf_sims_own_teng_output():
    """The comparison's TENG on the model's gap gives the Q(t) leaf_sim.electrical publishes on
    /model/electrical (the same relations, written by someone else)."""
    from leaf_common.teng import TengParams as P
    from leaf_lab.compare.episodes import teng_prediction
    from leaf_sim.electrical import PredictedTeng

    data = _rig(0.6)
    mod = data.model.all()
    block = PredictedTeng(P()).feed(mod["t"] - T0, mod["gap"])
    ours = teng_prediction(data, CompareConfig())
    assert np.allclose(ours.q, block.charge_c, rtol=0, atol=0.02 * np.ptp(block.charge_c))


def _ns_header(t_s, frame):
    from types import SimpleNamespace as NS

    ns = round(t_s * 1e9)
    return NS(stamp=NS(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame)


def _blocks(t_s, charge, frame, n=10):
    from types import SimpleNamespace as NS

    return [
        NS(
            header=_ns_header(t_s[k], frame),
            quantity="charge",
            sample_period_s=2e-3,
            values=charge[k : k + n],
        )
        for k in range(0, len(t_s), n)
    ]


def test_the_prediction_is_the_models_own_electrical_output_not_another_sims():
    """/model/electrical (leaf_sim.electrical's Q(t)) is the prediction when the model sends it,
    and only the model's: the virtual rig's world sim published its blocks there too (its own
    reset, another t0), which made the predicted energy ~400x too large. Here a "world" whose
    run is 0.3 s later interleaves its blocks with the model's, the first before any state."""
    from types import SimpleNamespace as NS

    from leaf_common.teng import TengParams as P
    from leaf_lab.compare import ingest
    from leaf_sim.electrical import PredictedTeng

    ref = _rig(0.6)
    own = whole_run(ref, CompareConfig())  # the comparison's own TENG on the model's gap
    mod = ref.model.all()
    tm = mod["t"] - T0
    model_q = PredictedTeng(P()).feed(tm, mod["teng_gap"]).charge_c
    world_q = PredictedTeng(P()).feed(tm, np.roll(mod["teng_gap"], 150)).charge_c
    data = CompareData()
    for name in ("measured", "model_events", "electrical_events", "voltage"):
        setattr(data, name, getattr(ref, name))
    data.model_event_messages = ref.model_event_messages
    data.electrical_event_messages = ref.electrical_event_messages
    data.electrometer_blocks = ref.electrometer_blocks
    data.electrometer_complete_s = ref.electrometer_complete_s
    n = 10
    for k, (mb, wb) in enumerate(
        zip(
            _blocks(mod["t"], model_q, "leaf_pair", n),
            _blocks(mod["t"] + 0.3, world_q, "world", n),
        )
    ):
        ingest.add_model_electrical(data, wb)
        ingest.add_model_electrical(data, mb)
        for j in range(k * n, min((k + 1) * n, len(tm))):
            nat = NS(theta_e_rad=mod["theta_n"][j], y_c_m=mod["yc_n"][j])
            art = NS(theta_e_rad=mod["theta_a"][j], y_c_m=mod["yc_a"][j], phi_rad=mod["phi_a"][j])
            state = NS(
                header=_ns_header(mod["t"][j], "leaf_pair"),
                t_model_s=tm[j],
                natural=nat,
                artificial=art,
                gap_m=mod["gap"][j],
                in_contact=bool(mod["gap"][j] <= 0),
            )
            ingest.add_model_state(data, state)
    from leaf_lab.compare.episodes import teng_prediction

    pred = teng_prediction(data, CompareConfig())
    assert np.array_equal(pred.q, model_q)
    assert data.foreign_electrical_blocks == len(range(0, len(tm), n))
    run = whole_run(data, CompareConfig())
    assert run.energy_model_j == pytest.approx(own.energy_model_j, rel=0.05)
    assert run.charge_per_contact_model_c == pytest.approx(
        own.charge_per_contact_model_c, rel=0.05
    )
    assert run.event_recall == own.event_recall == 1.0


def test_short_readings_alias_the_charge_per_contact_by_their_phase():
    """Why the virtual rig reads with an aperture of the whole sample period (launch: nplc
    0.12 at 2 ms): a 0.17 ms reading every 2 ms samples the ~1 ms spike of a contact at one
    phase, and the periodic gust puts every contact at the same phase, so the detector's charge
    per contact is off by that phase; integrating over the whole period it is not."""
    res = simulate(
        load_pair().replace({"wind.speed_mps": 6.0, "mu": 0.6, "kappa": 1.0}),
        4.0,
        output_dt_s=2e-3,
    )
    dt, n = 20e-6, 100
    tf = np.arange(0.0, res.t_s[-1], dt)
    g = np.maximum(res.gap_m, 0.0)
    gf = np.where(np.interp(tf, res.t_s, res.gap_m) <= 0, 0.0, np.interp(tf, res.t_s, g))
    _, _, v = TengCircuit(TengParams(), dt).step(gf)

    def charge(aperture: int, phase: int) -> float:
        starts = np.arange(phase, len(v) - n, n)
        volts = np.array([v[s + n - aperture : s + n].mean() for s in starts])
        det = EventDetector("voltage", n * dt, load_ohm=10e6)
        events = det.process(volts, float(tf[starts[0] + n - 1]))
        q = [abs(e.charge_c) for e in events if e.kind == "impact" and abs(e.charge_c) > 1e-10]
        return float(np.mean(q))

    phases = range(0, n, 20)
    short = [charge(9, p) for p in phases]  # 0.01 NPLC at 60 Hz: 0.17 ms of each 2 ms
    whole = [charge(n, p) for p in phases]
    assert np.ptp(short) / np.mean(short) > 0.15
    assert np.ptp(whole) / np.mean(whole) < 0.03
