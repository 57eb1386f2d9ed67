"""The five outcome statements the paper's text makes about Fig. 6, checked on sweep results.

Each statement names the grid points it covers and the classes it allows there (the text's
wording, model_notes sect. 0). Evaluation only reads RunResult.outcome: nothing is assumed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from leaf_sim.errors import ModelError


@dataclass(frozen=True)
class Statement:
    key: str
    text: str
    points: tuple[tuple[float, float, float], ...]  # (U, mu, kappa)
    allowed: tuple[tuple[str, ...], ...]  # per point


@dataclass(frozen=True)
class StatementCheck:
    statement: Statement
    observed: tuple[str, ...]
    holds: bool

    def describe_observed(self) -> str:
        return ", ".join(
            f"(U={u:g}, mu={m:g}, kappa={k:g}): {o}"
            for (u, m, k), o in zip(self.statement.points, self.observed)
        )


_MK = [(m, k) for m in (0.6, 1.0, 1.4) for k in (0.6, 1.0, 1.4)]
STATEMENTS = (
    Statement(
        "U4_contact",
        "U = 4 m/s: constant contact for every mu, kappa",
        tuple((4.0, m, k) for m, k in _MK),
        (("constant_contact",),) * 9,
    ),
    Statement(
        "U10_no_collision_or_flip",
        "U = 10 m/s: the leaves never collide, or A flips",
        tuple((10.0, m, k) for m, k in _MK),
        (("separated", "flip"),) * 9,
    ),
    Statement(
        "mu1_kappa1",
        "mu = 1, kappa = 1: constant contact or flip (every U)",
        tuple((u, 1.0, 1.0) for u in (4.0, 5.0, 6.0, 8.0, 10.0)),
        (("constant_contact", "flip"),) * 5,
    ),
    Statement(
        "mu06_kappa1_impacts",
        "mu = 0.6, kappa = 1: multiple impacts at U = 5, 6, 8",
        tuple((u, 0.6, 1.0) for u in (5.0, 6.0, 8.0)),
        (("multiple_impacts",),) * 3,
    ),
    Statement(
        "mu06_kappa06",
        "mu = 0.6, kappa = 0.6: impacts at U = 5, flip at U = 6 and 8",
        ((5.0, 0.6, 0.6), (6.0, 0.6, 0.6), (8.0, 0.6, 0.6)),
        (("multiple_impacts",), ("flip",), ("flip",)),
    ),
)


def check_statements(results: Sequence) -> list[StatementCheck]:
    """results: RunResult-like objects with u_mps, mu, kappa, outcome (the 45-run grid)."""
    table = {(round(r.u_mps, 6), round(r.mu, 6), round(r.kappa, 6)): r.outcome for r in results}
    checks = []
    for st in STATEMENTS:
        obs = []
        for u, m, k in st.points:
            key = (round(u, 6), round(m, 6), round(k, 6))
            if key not in table:
                raise ModelError(
                    f"statement {st.key!r} needs the run U={u}, mu={m}, kappa={k}, "
                    "which is not in the results (run the paper's grid)"
                )
            obs.append(table[key])
        holds = all(o in allowed for o, allowed in zip(obs, st.allowed))
        checks.append(StatementCheck(st, tuple(obs), holds))
    return checks
