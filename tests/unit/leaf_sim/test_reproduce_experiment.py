"""reproduce_paper's experiment rows (Fig. 4B/C): scored from a flexible run's own series, so
they pass for a run that claps as the paper's prototype does and fail for one that does not."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from leaf_sim.experiment import experiment_pair, measure
from leaf_sim.flex_live import LocatedEvent
from leaf_sim.params import load_pair
from leaf_sim.reproduce import experiment_rows


@pytest.fixture(scope="module")
def pair():
    return experiment_pair(load_pair())


def _tip(t, kind):
    return LocatedEvent(float(t), kind, math.nan, math.nan, location="tip", position_along_m=0.1)


CLAP_M = (12e-3, 15e-3, 45e-3)  # opening amplitude per cycle, in turn


def _clap(freq_hz, petioles=True, amp_m=CLAP_M, t_end=3.0):
    """Laminae closing and opening at freq_hz (gap A_k cos, half of each cycle in contact; the
    amplitude A_k of cycle k from amp_m in turn), petioles touching or not."""
    t = np.arange(0.0, t_end + 1e-9, 1e-3)
    amp = np.atleast_1d(amp_m)[np.floor(t * freq_hz).astype(int) % np.size(amp_m)]
    gap = amp * np.cos(2 * math.pi * freq_hz * t)
    k = np.arange(1, int(t_end * freq_hz) + 1)
    closing = (k - 0.75) / freq_hz  # gap = A cos(2 pi f t) falls through 0
    opening = (k - 0.25) / freq_hz
    events = [_tip(x, "impact") for x in closing] + [_tip(x, "separation") for x in opening]
    return SimpleNamespace(
        t_s=t,
        phi=np.tile([0.78, -0.3], (t.size, 1)),  # inside the (calibrated) beam tables
        lamina_gap_min_m=gap,
        lamina_gap_mean_m=np.maximum(gap, 0.0),
        petioles_in_contact=np.full(t.size, petioles),
        events=sorted(events, key=lambda e: e.t_s),
        status="ok",
    )


def test_a_clapping_run_reproduces_every_row(pair):
    rows = experiment_rows(measure(_clap(6.0), pair))
    assert [r.verdict for r in rows] == ["REPRODUCED"] * 5, [r.model for r in rows]
    assert rows[0].model.startswith("6.0")
    # separating from 45 mm at ~1.7 m/s: the largest spike ~25 V into 10 MOhm; the median
    # cycle (15 mm) ~1.5 uA -- computed by the one TENG core, not looked up
    assert "V (largest" in rows[3].model and "uA (median" in rows[4].model


@pytest.mark.parametrize(
    "run, failing",
    [
        # too slow (the same speeds: amplitudes x 1.5): only the rate fails
        (_clap(4.0, amp_m=tuple(1.5 * a for a in CLAP_M)), {0}),
        (_clap(6.0, petioles=False), {1}),  # the petioles apart
        # every cycle 2 mm: 0.3 m/s at separation, spikes ~0.4 uA, 5 V: too small, charge ok
        (_clap(6.0, amp_m=2e-3), {3, 4}),
        # every cycle 45 mm: all spikes ~2.5 uA, above the 1-2 uA of the paper's spikes
        (_clap(6.0, amp_m=45e-3), {4}),
        # never 1 mm apart: no impact by the Fig. 6 criteria, though each touch still moves
        # ~0.6 nC (the TENG saturates at gaps >> d0 = 50 um): rows are independent
        (_clap(6.0, amp_m=0.3e-3), {0, 1, 3, 4}),
        (_clap(6.0, amp_m=0.02e-3), {0, 1, 2, 3, 4}),  # 20 um: too little charge as well
    ],
)
def test_rows_fail_where_the_run_differs(pair, run, failing):
    rows = experiment_rows(measure(run, pair))
    assert {i for i, r in enumerate(rows) if not r.ok} == failing, [r.model for r in rows]


def test_an_invalid_run_counts_its_valid_part_only(pair):
    run = _clap(6.0)
    run.phi[1500:, 1] = 3.0  # swung over after 1.5 s: beyond the beam tables
    fig = measure(run, pair)
    assert fig.valid_until_s == pytest.approx(1.499)
    assert fig.lamina_impacts == 6  # impacts in 0.5..1.5 s only
    assert "valid to" in experiment_rows(fig)[0].model
