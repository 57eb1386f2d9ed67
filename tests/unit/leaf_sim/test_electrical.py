"""leaf_sim.electrical: the model's predicted TENG output is leaf_common.teng's circuit on the
model's gap, independent of how the states are batched, with per-event charge and energy."""

import math

import numpy as np
import pytest

from leaf_common.teng import TengCircuit, TengParams
from leaf_sim.electrical import PredictedTeng
from leaf_sim.errors import ModelError
from leaf_sim.live import LiveSim
from leaf_sim.params import load_pair

P = TengParams()  # the virtual electrometer's defaults


def flap(t):
    return np.maximum(5e-3 * np.sin(2 * np.pi * 5 * t) + 1.5e-3, 0.0)  # 5 Hz, contact 40 %


def test_matches_the_circuit_run_directly_on_the_fine_gap():
    fs, dt = 500.0, 20e-6
    t = np.arange(0.0, 2.0, 1 / fs)
    teng = PredictedTeng(P, dt_s=dt)
    q = np.concatenate(
        [teng.feed(t[i : i + 37], flap(t[i : i + 37])).charge_c for i in range(0, t.size, 37)]
    )  # odd batches, as node ticks give
    t_fine = np.arange(0.0, t[-1] + dt / 2, dt)
    q_ref, _, _ = TengCircuit(P, dt).step(np.interp(t_fine, t, flap(t)))
    np.testing.assert_allclose(q, np.interp(t, t_fine, q_ref), rtol=0, atol=1e-15)
    assert 0.8e-9 < q.max() < P.area_m2 * P.sigma_c_m2  # ~0.9 nC at 6.5 mm, below S sigma


def test_event_figures_hardly_depend_on_the_publication_rate():
    t_close = (np.pi + np.arcsin(0.3)) / (2 * np.pi * 5) + 0.4  # a closing of the flap, ~0.51 s
    figs = {}
    for fs in (250.0, 500.0, 2000.0):
        t = np.arange(0.0, 1.0, 1 / fs)
        teng = PredictedTeng(P)
        teng.feed(t, flap(t))
        figs[fs] = teng.event(t_close)
    # only the gap's linear interpolation between the states differs: the charge (a difference
    # of Q_sc at the window's ends) hardly; energy and peak current (the approach's last ms)
    # need rate_hz >= 500 (docs/model.md: within 10 % of 5 kHz; 250 Hz is 25 % low)
    assert figs[250.0].charge_c == pytest.approx(figs[2000.0].charge_c, rel=0.01)
    assert figs[500.0].energy_j == pytest.approx(figs[2000.0].energy_j, rel=0.10)


def test_event_charge_energy_and_window():
    t = np.arange(0.0, 1.0, 2e-3)
    teng = PredictedTeng(P, window_s=0.01)
    teng.feed(t[:250], flap(t[:250]))
    t_close = (np.pi + np.arcsin(0.3)) / (2 * np.pi * 5)  # the gap closes at ~0.11 s
    assert teng.ready(t_close) and not teng.ready(0.495)
    ev = teng.event(t_close)
    # closing from ~1.9 mm (10 ms before) to contact moves about -Q_sc(1.9 mm) through the load
    q_before = P.q_sc(flap(np.array([t_close - 0.01])))[0]
    assert ev.charge_c == pytest.approx(-q_before, rel=0.05)
    assert ev.energy_j > 0 and ev.peak_current_a > 0
    assert math.isnan(teng.event(0.005).charge_c)  # window before the first state
    assert math.isnan(teng.event(0.495).charge_c)  # window not computed yet


def test_model_events_get_physical_charges():
    pair = load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0})  # Fig. 6: impacts
    live = LiveSim(pair, 500.0)
    cols, events = live.due_columns(6.0)
    gap = np.where(cols["laminae_in_contact"], 0.0, cols["lamina_gap_mean_m"])
    teng = PredictedTeng(P)
    teng.feed(cols["t_s"], gap)
    figs = [(e, teng.event(e.t_s)) for e in events if teng.ready(e.t_s)]
    assert len(figs) >= 3, "precondition: repeated contacts"
    alone = 0
    for e, f in figs:
        assert abs(f.charge_c) <= P.area_m2 * P.sigma_c_m2 and f.energy_j >= 0
        if any(0 < abs(o.t_s - e.t_s) < 2 * teng.window_s for o in events):
            continue  # a double bounce (~10 ms apart, issue 16): the windows overlap
        alone += 1
        # an impact returns charge (Q -> 0), a separation drives it out again
        assert (f.charge_c < 0) if e.kind == "impact" else (f.charge_c > 0)
    assert alone >= 2


@pytest.mark.parametrize("kw", [{"dt_s": 0.0}, {"window_s": 5.0}, {"dt_s": 5e-3}])
def test_bad_settings_are_refused(kw):
    with pytest.raises(ModelError):
        PredictedTeng(P, **kw)


def test_times_must_increase():
    teng = PredictedTeng(P)
    teng.feed([0.0, 0.002], [1e-3, 1e-3])
    with pytest.raises(ModelError, match="increase"):
        teng.feed([0.001], [1e-3])


def test_the_compiled_uniform_grid_path_gives_the_numpy_paths_results(monkeypatch):
    """sim_node's 500 Hz grid in 20 ms ticks: Q, I, V per state, the fine history and every
    event figure are the numpy path's, to the last bit (the same operations in order)."""
    import leaf_sim.electrical as electrical

    sim = LiveSim(load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0}), 500.0)
    ticks = [sim.due_columns(0.02 * (k + 1))[0] for k in range(150)]  # 3 s: impacts
    runs = {}
    for fast in (False, True):
        monkeypatch.setattr(electrical, "FAST", fast)
        teng = PredictedTeng(TengParams())
        blocks = [
            teng.feed(c["t_s"], np.where(c["laminae_in_contact"], 0.0, c["gap_m"])) for c in ticks
        ]
        figs = [teng.event(t) for t in np.arange(0.5, 2.95, 0.0137)]
        runs[fast] = (blocks, figs, teng.peak_current_a(1.0, 2.9))
    (b0, f0, p0), (b1, f1, p1) = runs[False], runs[True]
    for a, b in zip(b0, b1):
        for name in ("t_s", "charge_c", "current_a", "voltage_v"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert f0 == f1 and p0 == p1
    assert any(math.isfinite(f.charge_c) and f.charge_c < -1e-10 for f in f1)  # contacts in it
