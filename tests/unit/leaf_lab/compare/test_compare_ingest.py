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
    return NS(header=header(t), natural=pose(-0.5, -0.45, 0.06, -0.03, valid_n),
              artificial=pose(-0.3, -0.35, 0.055, -0.02), separation_m=0.004,
              separation_valid=True)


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
    block = NS(header=header(2.0), quantity="voltage", sample_period_s=0.001,
               values=[1.0, 2.0, 3.0])
    ingest.add_sample_block(data, block)
    ingest.add_sample_block(data, NS(header=header(3.0), quantity="current",
                                     sample_period_s=0.001, values=[9.0]))
    v = data.voltage.all()
    assert np.allclose(v["t"], [2.0, 2.001, 2.002]) and list(v["v"]) == [1.0, 2.0, 3.0]
