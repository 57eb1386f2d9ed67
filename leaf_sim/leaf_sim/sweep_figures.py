"""Figures of the design sweep: the Fig. 6 "flower" and per-run time series (matplotlib Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from leaf_sim.outcome import OUTCOME_COLOURS, OUTCOME_NAMES
from leaf_sim.params import PairParams
from leaf_sim.sweep import RunResult

LABELS = {
    "constant_contact": "(i) joint motion, constant contact",
    "multiple_impacts": "(ii) repeated contact and separation",
    "separated": "(iii) constantly separated",
    "flip": "(iv) artificial leaf flips backward",
}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def petal(angle_rad: float, length: float, left: float, right: float, n: int = 40) -> np.ndarray:
    """Closed outline of one petal from the centre: length along angle, half-widths l/r."""
    s = np.linspace(0.0, 1.0, n)
    bulge = np.sin(np.pi * s) ** 0.8
    x = np.concatenate([s, s[::-1]]) * length
    y = np.concatenate([bulge * left, -bulge[::-1] * right])
    c, si = math.cos(angle_rad), math.sin(angle_rad)
    return np.column_stack([c * x - si * y, si * x + c * y])


def flower_figure(results: list[RunResult], path: Path) -> None:
    """One petal per run: length = U, left/right half-widths ~ mu/kappa, colour = outcome."""
    plt = _plt()
    runs = sorted(results, key=lambda r: (r.mu, r.kappa, r.u_mps))
    n = len(runs)
    u_max = max(r.u_mps for r in runs) or 1.0
    w_max = max(max(r.mu, r.kappa) for r in runs) or 1.0
    sector = 2 * math.pi / max(n, 1)
    fig, ax = plt.subplots(figsize=(8.5, 8.5))
    for i, r in enumerate(runs):
        ang = math.pi / 2 - i * sector
        width = 0.45 * sector * u_max / w_max  # neighbouring petals of the widest runs just touch
        pts = petal(ang, r.u_mps, r.mu * width * 0.5, r.kappa * width * 0.5)
        colour = OUTCOME_COLOURS.get(r.outcome, "#999999")
        ax.fill(
            pts[:, 0],
            pts[:, 1],
            facecolor=colour,
            edgecolor="k",
            linewidth=0.4,
            alpha=0.95 if r.status == "ok" else 0.3,
        )
        tx = (r.u_mps + 0.6) * math.cos(ang)
        ty = (r.u_mps + 0.6) * math.sin(ang)
        ax.text(tx, ty, f"{r.u_mps:g}", ha="center", va="center", fontsize=6)
    # group labels (mu, kappa) around the outside
    groups: dict[tuple[float, float], list[int]] = {}
    for i, r in enumerate(runs):
        groups.setdefault((r.mu, r.kappa), []).append(i)
    for (mu, ka), idx in groups.items():
        ang = math.pi / 2 - np.mean(idx) * sector
        rad = u_max + 2.2
        ax.text(
            rad * math.cos(ang),
            rad * math.sin(ang),
            f"µ={mu:g}\nκ={ka:g}",
            ha="center",
            va="center",
            fontsize=7,
            color="#333333",
        )
    handles = [
        plt.matplotlib.patches.Patch(facecolor=OUTCOME_COLOURS[k], edgecolor="k", label=LABELS[k])
        for k in OUTCOME_NAMES
    ]
    ax.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, -0.12),
        ncol=2,
        fontsize=8,
        frameon=False,
    )
    lim = u_max + 3.2
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(
        "Design sweep: petal length = U [m/s], left width = µ, right width = κ,\n"
        "colour = outcome class (numbers: U)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def run_figure(pair: PairParams, r: RunResult, path: Path) -> None:
    """Angles, gap and wind of one sweep run, impacts marked."""
    from leaf_sim.sweep import simulate_run

    plt = _plt()
    p = pair.replace({"mu": r.mu, "kappa": r.kappa, "wind.speed_mps": r.u_mps})
    res = simulate_run(p, r.t_end_s)
    # the gap the row was classified on: flexible laminae the smallest along them
    gap = res.lamina_gap_min_m if p.lamina_model == "flexible" else res.gap_m
    fig, axs = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axs[0].plot(res.t_s, np.degrees(res.phi[:, 0]), label="natural φN")
    axs[0].plot(res.t_s, np.degrees(res.phi[:, 1]), label="artificial φA")
    axs[0].set_ylabel("φ [deg]")
    axs[0].legend(fontsize=8)
    axs[1].plot(res.t_s, gap * 1e3, color="k")
    for ev in res.events:
        if ev.kind == "impact" and getattr(ev, "location", "lamina") != "petiole":
            axs[1].axvline(ev.t_s, color=OUTCOME_COLOURS["multiple_impacts"], lw=0.6)
    axs[1].set_ylabel("gap [mm]")
    axs[2].plot(res.t_s, res.wind_speed_mps, color="tab:green")
    axs[2].set_ylabel("U [m/s]")
    axs[2].set_xlabel("t [s]")
    fig.suptitle(
        f"U = {r.u_mps:g} m/s, µ = {r.mu:g}, κ = {r.kappa:g}: {LABELS.get(r.outcome, r.outcome)}"
        f" ({r.impact_rate_hz:.2f} impacts/s)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
