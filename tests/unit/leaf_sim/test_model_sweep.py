"""The design sweep: the paper's Fig. 6 statements (validation), grid order, executors."""

from concurrent.futures import ThreadPoolExecutor

import pytest

from leaf_sim.errors import ModelError
from leaf_sim.paper_claims import check_statements
from leaf_sim.params import load_pair
from leaf_sim.sweep import CSV_FIELDS, run_sweep


@pytest.fixture(scope="module")
def paper_grid():
    return run_sweep(t_end_s=10.0)  # the paper's 45 runs, default (calibrated) parameters


def test_fig6_statements_at_least_four_of_five(paper_grid):
    # target of issue 3 / model_notes sect. 10: >= 4 of the 5 text statements with physical
    # parameters (conventions in docs/model.md: leaf-frame psi, CN90 1.45, E_PET 3.75 GPa,
    # d = 3 mm, lP = 5 mm, vertical-to-horizontal arc, start at rest in equilibrium)
    checks = check_statements(paper_grid)
    held = {c.statement.key for c in checks if c.holds}
    assert len(held) >= 4, [(c.statement.key, c.observed) for c in checks]


def test_sweep_rows_are_in_grid_order_and_complete(paper_grid):
    assert len(paper_grid) == 45
    assert [(r.u_mps, r.mu, r.kappa) for r in paper_grid[:4]] == [
        (4.0, 0.6, 0.6),
        (4.0, 0.6, 1.0),
        (4.0, 0.6, 1.4),
        (4.0, 1.0, 0.6),
    ]
    for r in paper_grid:
        assert r.status == "ok"
        assert set(r.to_row()) == set(CSV_FIELDS)
        assert r.safety_factor > 1.0  # the paper: the petiole is far from breaking
        assert r.max_ito_strain > 0.0


def test_outcome_ordering_is_physical(paper_grid):
    # more wind never brings a flipped artificial leaf back (same mu, kappa)
    by = {(r.mu, r.kappa): [] for r in paper_grid}
    for r in paper_grid:
        by[(r.mu, r.kappa)].append(r.outcome)
    for outcomes in by.values():
        first_flip = next((i for i, o in enumerate(outcomes) if o == "flip"), None)
        if first_flip is not None:
            assert all(o == "flip" for o in outcomes[first_flip:]), outcomes


def test_executor_and_progress_and_determinism():
    calls = []
    with ThreadPoolExecutor(max_workers=2) as ex:
        a = run_sweep(
            [5.0],
            [0.6],
            [1.0, 1.4],
            t_end_s=3.0,
            executor=ex,
            progress=lambda d, n: calls.append((d, n)),
        )
    b = run_sweep([5.0], [0.6], [1.0, 1.4], t_end_s=3.0, workers=1)
    assert calls[-1] == (2, 2) and len(calls) == 2
    assert [repr(r) for r in a] == [repr(r) for r in b]  # repr: NaN fields compare equal


def test_bad_grid_values():
    with pytest.raises(ModelError, match="mu_values value -0.6"):
        run_sweep([4.0], [-0.6], [1.0])
    with pytest.raises(ModelError, match="u_values: at least one"):
        run_sweep([], [1.0], [1.0])
    with pytest.raises(ModelError, match="t_end_s"):
        run_sweep([4.0], [1.0], [1.0], t_end_s=0.0, pair=load_pair())


def test_a_point_without_a_run_gets_a_row_and_the_others_run(monkeypatch):
    # issue 16: one bad point (no rest position) aborted the whole 45-run sweep
    from leaf_sim import assemble

    real = assemble.start_state

    def start_state(pair, *args):
        if pair.mu == 1.4:
            raise ModelError("no rest position found (test)")
        return real(pair, *args)

    monkeypatch.setattr(assemble, "start_state", start_state)
    with ThreadPoolExecutor(max_workers=2) as ex:  # threads: the patch reaches the workers
        rows = run_sweep([5.0], [0.6, 1.4], [1.0], t_end_s=1.0, executor=ex)
    assert [r.status for r in rows] == ["ok", "setup_failed"]
    assert rows[1].outcome == "failed" and "no rest position" in rows[1].message
    assert set(rows[1].to_row()) == set(CSV_FIELDS)


def test_a_crashing_worker_loses_only_its_own_row(monkeypatch):
    from leaf_sim import sweep

    real = sweep.run_one

    def run_one(pair, u, mu, kappa, *args):
        if kappa == 1.4:
            raise RuntimeError("worker died")
        return real(pair, u, mu, kappa, *args)

    monkeypatch.setattr(sweep, "run_one", run_one)
    with ThreadPoolExecutor(max_workers=2) as ex:
        rows = run_sweep([5.0], [0.6], [1.0, 1.4], t_end_s=1.0, executor=ex)
    assert [r.status for r in rows] == ["ok", "crashed"]
    assert "worker died" in rows[1].message
