"""`ros2 run leaf_sim reproduce_paper`: every checkable claim of the paper against the model.

One row per claim: claim, paper value, model value, tolerance, verdict. Figures (drop tests,
the sweep's flower) go to the output folder. The last line is `REPRODUCED n/m`. Nothing is
looked up: every model value is computed here from the default parameters.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from leaf_common.atomic import OutputError, atomic_open, atomic_path, write_text
from leaf_sim import damage
from leaf_sim.assemble import effective_leaves
from leaf_sim.errors import ModelError
from leaf_sim.experiment import ExperimentFigures, experiment_pair, measure, run_experiment
from leaf_sim.identify import natural_frequency_hz, simulate_drop
from leaf_sim.outcome import OUTCOME_COLOURS, OUTCOME_NAMES
from leaf_sim.paper_claims import check_statements
from leaf_sim.params import LAMINA_MODELS, PairParams, load_pair
from leaf_sim.sweep import PAPER_KAPPA, PAPER_MU, PAPER_U, run_sweep


@dataclass(frozen=True)
class Row:
    claim: str
    paper: str
    model: str
    tolerance: str
    ok: bool

    @property
    def verdict(self) -> str:
        return "REPRODUCED" if self.ok else "NOT REPRODUCED"


def drop_rows(pair: PairParams, out: Path | None) -> list[Row]:
    """Fig. 5's drop tests with pair.lamina_model (flexible: leaf_sim.flex_drop)."""
    nat, art = effective_leaves(pair)
    t = np.arange(0.0, 3.0, 1 / 900)
    g = pair.gravity_mps2
    if pair.lamina_model == "flexible":
        from leaf_sim.flex_drop import simulate_drop_flexible

        n = pair.lamina_segments
        y_a = simulate_drop_flexible(art, t, quantity="y_c", g=g, segments=n)
        y_n = simulate_drop_flexible(nat, t, quantity="y_c", g=g, segments=n)
        tag = "Fig. 5 (flexible laminae)"
    else:
        y_a = simulate_drop(art, t, quantity="y_c", g=g)
        y_n = simulate_drop(nat, t, quantity="y_c", g=g)
        tag = "Fig. 5"
    f_a, f_n = natural_frequency_hz(t, y_a), natural_frequency_hz(t, y_n)
    if out is not None:
        _drop_figure(t, y_a, y_n, f_a, f_n, out / "drop_tests.png")
    return [
        Row(
            f"{tag}A: artificial-leaf drop-test frequency",
            "model ~4 Hz, measured ~3.5 Hz",
            f"{f_a:.2f} Hz",
            "3.5-4.0 Hz",
            3.5 <= f_a <= 4.0,
        ),
        Row(
            f"{tag}B: natural-leaf drop-test frequency",
            "~5 Hz (model and measured)",
            f"{f_n:.2f} Hz",
            "5 Hz +- 10 %",
            4.5 <= f_n <= 5.5,
        ),
    ]


def damage_rows(pair: PairParams) -> list[Row]:
    d = float(pair.natural.petiole.get("d_m", 3e-3))
    m_add = damage.breaking_added_mass_kg(d)
    sf = damage.safety_factor(m_add, pair.natural.mass_kg)
    ratio = m_add / pair.artificial.mass_kg
    # the paper's estimate (0.5 rho C_D S U^2, C_D = 1) with the model's rho and lamina area
    nat, u = pair.natural, 10.0
    rho, area = pair.aero.rho_kg_m3, nat.area_m2
    drag = damage.drag_force_n(u, area, rho_kg_m3=rho, cd=1.0)
    drag_g = drag / damage.G_PAPER * 1e3
    # the force the dynamics itself puts on that lamina at 10 m/s, at its worst angle
    cn_max = _max_normal_coefficient(pair)
    force = damage.drag_force_n(u, area, rho_kg_m3=rho, cd=cn_max)
    v_u = damage.breaking_shear_force_n(d)
    return [
        Row(
            "safety factor m_add/m_l of the petiole (Table 1, tau_U = 0.74 MPa)",
            "111-409",
            f"{sf:.0f} (d = {d * 1e3:.1f} mm, m_l = {pair.natural.mass_kg * 1e3:.1f} g)",
            "inside 111-409",
            111 <= sf <= 409,
        ),
        Row(
            "the 3 g artificial leaf vs m_add",
            "50-150 times less",
            f"{ratio:.0f} times",
            "inside 50-150",
            50 <= ratio <= 150,
        ),
        Row(
            "drag at 10 m/s on the natural lamina, 0.5 rho C_D S U^2 with C_D = 1",
            "0.156 N (~16 g; S = 0.0026 m^2, rho 1.2)",
            f"{drag:.3f} N = {drag_g:.1f} g (S = {area:.4g} m^2, rho {rho:g} of Eq. 2)",
            "16 g as stated (15.5-16.5 g)",
            15.5 <= drag_g < 16.5,
        ),
        Row(
            "the wind alone does not detach the leaf (10 m/s)",
            "drag << breaking load",
            f"{force:.3f} N with the dynamics' max C_N = {cn_max:.2f}: {v_u / force:.1f} x "
            f"below V_U = {v_u:.2f} N (d = {d * 1e3:.1f} mm)",
            "force < V_U",
            force < v_u,
        ),
    ]


def _max_normal_coefficient(pair: PairParams) -> float:
    """The largest C_N(psi) of the model's aerodynamics on the natural lamina (any psi)."""
    from leaf_sim.aero import cn_array, helmbold_kp

    a, nat = pair.aero, pair.natural
    width = nat.area_m2 / nat.lamina_length_m
    kp = helmbold_kp(width**2 / nat.area_m2)
    psi = np.linspace(0.0, 0.5 * math.pi, 901)
    return float(np.max(np.abs(cn_array(psi, a.model, a.cn90, kp, a.kv, a.alpha_m_deg))))


def sweep_rows(
    pair: PairParams, t_end_s: float, out: Path | None, workers: int | None
) -> list[Row]:
    results = run_sweep(
        PAPER_U, PAPER_MU, PAPER_KAPPA, t_end_s=t_end_s, workers=workers, pair=pair
    )
    if out is not None:
        _write_csv(results, out / "sweep.csv")
        _flower_figure(results, out / "flower.png")
    return fig6_rows(results, pair.lamina_model)


def fig6_rows(results, lamina: str = "rigid") -> list[Row]:
    """One row per Fig. 6 statement; the flexible model's rows say so in the claim."""
    tag = "Fig. 6" if lamina == "rigid" else "Fig. 6 (flexible laminae)"
    rows = []
    for c in check_statements(results):
        allowed = " / ".join(sorted({a for al in c.statement.allowed for a in al}))
        rows.append(
            Row(
                f"{tag}: {c.statement.text}",
                allowed,
                c.describe_observed(),
                "every listed run",
                c.holds,
            )
        )
    return rows


EXPERIMENT_RATE_HZ = (5.0, 7.0)  # paper, Fig. 4B/C: contact-separation at about 5-7 Hz
EXPERIMENT_CHARGE_C = (0.5e-9, 0.9e-9)  # paper, Fig. 4B: charge per contact, up to 0.9 nC
PETIOLE_SHARE = 0.9  # "the petioles stay in contact": at least 90 % of the time
EXPERIMENT_VOLTAGE_V = 20.0  # paper, Fig. 4B: voltage above 20 V
EXPERIMENT_CURRENT_A = (1e-6, 2e-6)  # paper, Fig. 4B: current spikes of 1-2 uA per contact


def experiment_rows(fig: ExperimentFigures) -> list[Row]:
    """The experiment's rows (Fig. 4B/C) from the flexible model's run at U = 4 m/s,
    mu = kappa = 1 (leaf_sim.experiment): each can fail, each says what the model gave."""
    where = f"{fig.duration_s:g} s run"
    if not math.isfinite(fig.valid_until_s) or fig.valid_until_s < fig.duration_s - 1e-9:
        where += f", valid to {fig.valid_until_s:.3g} s ({fig.invalid_reason or fig.status})"
    lo, hi = EXPERIMENT_RATE_HZ
    rate = fig.impact_rate_hz
    clapping = fig.lamina_impacts >= 2  # repeated contact and separation
    q, qlo, qhi = fig.charge_per_contact_c, *EXPERIMENT_CHARGE_C
    point = "U = 4 m/s, mu = kappa = 1, flexible laminae"
    return [
        Row(
            f"Fig. 4B/C: repeated lamina contact-separation at 5-7 Hz ({point})",
            "about 5-7 Hz",
            f"{rate:.2f} Hz ({fig.lamina_impacts} lamina impacts; laminae in contact "
            f"{fig.lamina_contact_fraction:.0%} of the time; {where})",
            "5-7 Hz",
            clapping and lo <= rate <= hi,
        ),
        Row(
            f"Fig. 4B/C: the petioles stay in contact meanwhile ({point})",
            "petioles in contact while the laminae clap",
            f"petioles in contact {fig.petiole_contact_fraction:.0%} of the time, "
            f"{fig.lamina_impacts} lamina impacts",
            f">= {PETIOLE_SHARE:.0%} and >= 2 lamina impacts",
            clapping and fig.petiole_contact_fraction >= PETIOLE_SHARE,
        ),
        Row(
            f"Fig. 4B: charge per lamina contact ({point}, the rig's TENG)",
            "0.5-0.9 nC",
            (
                f"{q * 1e9:.3f} nC (median |Q| of {len(fig.charges_c)} lamina impacts)"
                if math.isfinite(q)
                else "no lamina impact: no charge per contact"
            ),
            "0.5-0.9 nC",
            math.isfinite(q) and qlo <= q <= qhi,
        ),
        Row(
            f"Fig. 4B: voltage per lamina contact ({point}, the rig's TENG into "
            f"{_ohm(fig.load_ohm)})",
            "reaching over 20 V",
            _per_contact(fig, fig.max_voltage_v, 1.0, "V", "largest", "peak |V| = |I| x load"),
            f"largest > {EXPERIMENT_VOLTAGE_V:g} V",
            math.isfinite(fig.max_voltage_v) and fig.max_voltage_v > EXPERIMENT_VOLTAGE_V,
        ),
        Row(
            f"Fig. 4B: current spike per lamina contact ({point}, the rig's TENG into "
            f"{_ohm(fig.load_ohm)})",
            "1-2 uA spikes",
            _per_contact(fig, fig.peak_current_a, 1e6, "uA", "median", "peak |I|"),
            "median 1-2 uA",
            math.isfinite(fig.peak_current_a)
            and EXPERIMENT_CURRENT_A[0] <= fig.peak_current_a <= EXPERIMENT_CURRENT_A[1],
        ),
    ]


def _ohm(r: float) -> str:
    return f"{r / 1e6:g} MOhm" if math.isfinite(r) else "its load"


def _per_contact(fig: ExperimentFigures, value: float, scale: float, unit: str, how, what):
    if not math.isfinite(value):
        return f"no lamina impact: no {what} per contact"
    n = len(fig.peak_currents_a)
    return f"{value * scale:.3g} {unit} ({how} {what} over {n} lamina impacts)"


def fig6_compare(pair: PairParams, t_end_s: float, out: Path, workers: int | None) -> int:
    """Fig. 6's statements scored on the rigid and on the flexible model, side by side."""
    both, runs = {}, {}
    for lamina in ("rigid", "flexible"):
        results = run_sweep(
            PAPER_U,
            PAPER_MU,
            PAPER_KAPPA,
            t_end_s=t_end_s,
            workers=workers,
            pair=dataclasses.replace(pair, lamina_model=lamina),
        )
        _write_csv(results, out / f"sweep_{lamina}.csv")
        both[lamina] = check_statements(results)
        runs[lamina] = {(r.u_mps, r.mu, r.kappa): r for r in results}

    def note(lamina, key) -> str:
        r = runs[lamina][key]
        if r.status != "ok":
            return f" ({r.status} at {r.valid_until_s:.3g} s)"
        return "" if r.valid else f" (valid to {r.valid_until_s:.3g} s)"

    n_valid = {k: sum(r.valid and r.status == "ok" for r in v.values()) for k, v in runs.items()}
    lines = [
        f"Fig. 6 statements, {t_end_s:g} s per run, rigid vs flexible laminae "
        f"({pair.lamina_segments} hinges); flexible: classes from the smallest gap along the "
        "laminae. Runs inside the model's validity for the whole run: rigid "
        f"{n_valid['rigid']}/{len(runs['rigid'])}, flexible {n_valid['flexible']}/"
        f"{len(runs['flexible'])} (the others are classified on their valid part; a flip from "
        "beyond it).",
        "",
        "| statement | rigid | flexible | runs whose class changes (U, mu, kappa) |",
        "|---|---|---|---|",
    ]

    def verdict(lamina, c) -> str:
        text = "holds" if c.holds else "does not hold"
        left = [runs[lamina][p] for p in c.statement.points]
        left = [x.valid_until_s for x in left if not (x.valid and x.status == "ok")]
        if left:
            text += (
                f" ({len(left)}/{len(c.statement.points)} runs left the validity at "
                f"{min(left):.2g}-{max(left):.2g} s)"
            )
        return text

    for r, f in zip(both["rigid"], both["flexible"]):
        v = {r: verdict("rigid", r), f: verdict("flexible", f)}
        changed = [
            f"({u:g}, {m:g}, {k:g}): {a}{note('rigid', (u, m, k))} -> "
            f"{b}{note('flexible', (u, m, k))}"
            for (u, m, k), a, b in zip(r.statement.points, r.observed, f.observed)
            if a != b
        ]
        lines.append(
            f"| {r.statement.text} | {v[r]} | {v[f]} | {'; '.join(changed) or 'no run'} |"
        )
    text = "\n".join(lines) + "\n"
    write_text(out / "fig6_compare.md", text)
    print(text, end="")
    print(f"sweeps in {out.resolve()}")
    return 0


def _write_csv(results, path: Path) -> None:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(results[0].to_row()))
        w.writeheader()
        for r in results:
            w.writerow(r.to_row())


def _drop_figure(t, y_a, y_n, f_a, f_n, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax[0].plot(t, y_a * 1e3, color="#1f3b8c")
    ax[0].set_title(f"artificial leaf dropped from horizontal: {f_a:.2f} Hz (paper: ~3.5-4)")
    ax[1].plot(t, y_n * 1e3, color="#2a9d3f")
    ax[1].set_title(f"natural leaf: {f_n:.2f} Hz (paper: ~5)")
    for a in ax:
        a.set_ylabel("yC [mm] (Eq. 5)")
        a.grid(alpha=0.3)
    ax[1].set_xlabel("t [s]")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def _flower_figure(results, path: Path) -> None:
    """Fig. 6 style: one petal per (mu, kappa), rings = U, colour = outcome class."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    mk = [(m, k) for m in PAPER_MU for k in PAPER_KAPPA]
    us = sorted({r.u_mps for r in results})
    fig = plt.figure(figsize=(6.5, 6.5))
    ax = fig.add_subplot(projection="polar")
    width = 2 * math.pi / len(mk)
    for r in results:
        if (r.mu, r.kappa) not in mk:
            continue
        i = mk.index((r.mu, r.kappa))
        ring = us.index(r.u_mps)
        ax.bar(
            i * width,
            1.0,
            width=width * 0.92,
            bottom=ring + 0.5,
            color=OUTCOME_COLOURS.get(r.outcome, "#999999"),
            edgecolor="white",
        )
    ax.set_xticks([i * width for i in range(len(mk))])
    ax.set_xticklabels([f"mu={m:g}\nkappa={k:g}" for m, k in mk], fontsize=7)
    ax.set_yticks([i + 1.0 for i in range(len(us))])
    ax.set_yticklabels([f"{u:g} m/s" for u in us], fontsize=7)
    ax.legend(
        handles=[Patch(color=OUTCOME_COLOURS[n], label=n) for n in OUTCOME_NAMES],
        loc="lower center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=2,
        fontsize=8,
    )
    ax.set_title("Design sweep (paper Fig. 6 layout): outcome per U, mu, kappa")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def conventions(pair: PairParams) -> str:
    w, a = pair.wind, pair.aero
    return (
        f"conventions: psi {w.psi_convention}, wind from the {w.wind_from}, "
        f"CN = {a.model} (CN90 {a.cn90:g}), arm {a.moment_arm}, "
        f"E_PET {pair.artificial.petiole.get('e_pa', float('nan')) / 1e9:g} GPa, "
        f"d {pair.natural.petiole.get('d_m', float('nan')) * 1e3:g} mm, "
        f"lP_N {pair.natural.petiole_chord_m * 1e3:g} mm, "
        f"arc {pair.natural.petiole.get('orientation', '?')}, start {pair.start}"
    )


def print_table(rows: list[Row]) -> None:
    heads = ("claim", "paper", "model", "tolerance", "verdict")
    cells = [heads] + [(r.claim, r.paper, r.model, r.tolerance, r.verdict) for r in rows]
    widths = [min(60, max(len(c[i]) for c in cells)) for i in range(5)]
    for j, c in enumerate(cells):
        print(" | ".join(s[:60].ljust(w) for s, w in zip(c, widths)))
        if j == 0:
            print("-+-".join("-" * w for w in widths))
    for r in rows:  # long texts (the sweep's observed outcomes) in full below the table
        if len(r.model) > 60 or len(r.claim) > 60:
            print(f"  {r.claim}: {r.model}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="ros2 run leaf_sim reproduce_paper",
        description="Reproduce the checkable claims of Meder et al. "
        "2022 with the default model parameters.",
    )
    ap.add_argument("-o", "--output", default="reproduce_out", help="folder for the figures")
    ap.add_argument("--duration", type=float, default=10.0, help="model time per sweep run [s]")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    ap.add_argument("--natural", default=None, help="natural leaf parameter YAML")
    ap.add_argument("--artificial", default=None, help="artificial leaf parameter YAML")
    ap.add_argument(
        "--lamina",
        choices=LAMINA_MODELS,
        default="rigid",
        help="lamina model of the drop tests and the Fig. 6 sweep: rigid (Eq. 1-4, default) "
        "or flexible",
    )
    ap.add_argument(
        "--lamina-segments",
        type=int,
        default=None,
        metavar="N",
        help="hinges per flexible lamina (Fig. 6 with --lamina flexible, and the experiment "
        "rows; default: model_defaults.yaml, 3)",
    )
    ap.add_argument(
        "--experiment-duration",
        type=float,
        default=4.0,
        help="model time of the flexible run at U = 4 m/s, mu = kappa = 1 (Fig. 4B/C) [s]",
    )
    ap.add_argument(
        "--fig6-compare",
        action="store_true",
        help="only Fig. 6: the statements with the rigid and the flexible model side by side "
        "(both sweeps; writes fig6_compare.md, sweep_rigid.csv, sweep_flexible.csv)",
    )
    args = ap.parse_args(argv)
    try:
        out = Path(args.output)
        out.mkdir(parents=True, exist_ok=True)
        over = {} if args.lamina_segments is None else {"lamina_segments": args.lamina_segments}
        pair = load_pair(args.natural, args.artificial, over)
        if not 0.5 < args.experiment_duration <= 600:
            raise ModelError(
                f"--experiment-duration {args.experiment_duration!r}: allowed 0.5..600 s"
            )
        if args.fig6_compare:
            return fig6_compare(pair, args.duration, out, args.workers)
        rigid = dataclasses.replace(pair, lamina_model="rigid")
        sweep_pair = dataclasses.replace(pair, lamina_model=args.lamina)
        exp_pair = experiment_pair(pair)
        rows = (
            drop_rows(sweep_pair, out)
            + damage_rows(rigid)
            + sweep_rows(sweep_pair, args.duration, out, args.workers)
            + experiment_rows(
                measure(run_experiment(exp_pair, args.experiment_duration), exp_pair)
            )
        )
    except (ModelError, OutputError, OSError) as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    print(conventions(pair))
    print_table(rows)
    print(f"figures and sweep.csv in {out.resolve()}")
    n = sum(r.ok for r in rows)
    print(f"REPRODUCED {n}/{len(rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
