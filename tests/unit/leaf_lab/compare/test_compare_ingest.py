"""Message -> sample translation (duck-typed messages; no ROS needed)."""

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from leaf_lab.compare import ingest
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData


def header(t):
    ns = round(t * 1e9)
    return NS(stamp=NS(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))


def pose(theta, chord, x_c, y_c, valid=True):
    return NS(valid=valid, lamina_angle_rad=theta, chord_angle_rad=chord, x_c_m=x_c, y_c_m=y_c)


def leaves(t, valid_n=True):
    return NS(
        header=header(t),
        natural=pose(-0.5, -0.45, 0.06, -0.03, valid_n),
        artificial=pose(-0.3, -0.35, 0.055, -0.02),
        separation_m=0.004,
        separation_valid=True,
    )


def test_measured_gap_follows_the_model_definition_or_the_separation():
    data = CompareData()
    ingest.add_tracked_leaves(data, leaves(1.0), CompareConfig())
    ingest.add_tracked_leaves(data, leaves(1.1, valid_n=False), CompareConfig())
    row = data.measured.all()
    assert row["sep"][0] == pytest.approx((-0.35 + 0.45) * 0.060)  # (gamma_A - gamma_N) r_ref
    assert math.isnan(row["sep"][1]) and math.isnan(row["yc_n"][1])  # invalid natural pose
    assert row["sep_raw"][0] == 0.004
    # phi of O->P from C and the lamina angle: P = C - l (cos, sin)
    xp, yp = 0.055 - 0.05 * math.cos(-0.3), -0.02 - 0.05 * math.sin(-0.3)
    assert row["phi_a"][0] == pytest.approx(math.atan2(yp, xp))
    sep = CompareData()
    ingest.add_tracked_leaves(sep, leaves(1.0), CompareConfig(gap_source="separation"))
    assert sep.measured.all()["sep"][0] == 0.004


def test_stamps_round_trip_exactly_and_blocks_expand():
    t = 1797118486.407556608
    assert ingest.stamp_s(header(ingest.round_to_stamp(t))) == ingest.round_to_stamp(t)
    data = CompareData()
    block = NS(
        header=header(2.0), quantity="voltage", sample_period_s=0.001, values=[1.0, 2.0, 3.0]
    )
    ingest.add_sample_block(data, block)
    ingest.add_sample_block(
        data, NS(header=header(3.0), quantity="current", sample_period_s=0.001, values=[9.0])
    )
    v = data.voltage.all()
    assert np.allclose(v["t"], [2.0, 2.001, 2.002]) and list(v["v"]) == [1.0, 2.0, 3.0]


def _state(t, t_model, gap=1e-3, in_contact=False):
    leaf = NS(theta_e_rad=-0.3, y_c_m=-0.02, phi_rad=-0.2)
    return NS(
        header=header(t),
        t_model_s=t_model,
        natural=leaf,
        artificial=leaf,
        gap_m=gap,
        in_contact=in_contact,
    )


def _event(t, kind, valid=True):
    return NS(
        header=header(t),
        kind=kind,
        charge_c=math.nan,
        energy_j=math.nan,
        load_ohm=math.nan,
        valid=valid,
    )


def test_a_model_reset_starts_a_new_run():
    """The virtual rig resets the model twice at start-up: samples and events of the earlier
    run are dropped and the reset is the run's time zero; an invalid event is no contact."""
    data = CompareData()
    for k in range(5):  # a run started at stamp 100
        ingest.add_model_state(data, _state(100.0 + 0.1 * k, 0.1 * k))
    ingest.add_model_contact(data, _event(100.25, ingest.IMPACT))
    assert data.run_start_s == pytest.approx(100.0)
    for k in range(3):  # reset: model time restarts at stamp 101
        ingest.add_model_state(data, _state(101.0 + 0.1 * k, 0.1 * k, gap=-1e-5, in_contact=True))
    ingest.add_model_contact(data, _event(100.9, ingest.IMPACT))  # late, from before the reset
    ingest.add_model_contact(data, _event(101.05, ingest.SEPARATION, valid=False))
    ingest.add_model_contact(data, _event(101.15, ingest.SEPARATION))
    assert data.run_start_s == pytest.approx(101.0)
    rows = data.model.all()
    assert rows["t"][0] == pytest.approx(101.0) and len(rows["t"]) == 3
    assert np.all(rows["teng_gap"] == 0.0)  # in contact: the TENG sees no gap
    assert list(data.model_events.all()["t"]) == [pytest.approx(101.15)]
    assert data.model_event_messages == 4
