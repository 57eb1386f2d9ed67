"""`ros2 run leaf_sim experiment_scan`: issue 16's parameter scan (leaf_sim.experiment_scan).

Writes experiment_scan.csv (one row per run), experiment_scan.png (the map: rate, petiole
contact and charge over natural-lamina EI x turbulence) and experiment_scan.md (the tables and
the verdict) to the output folder. The full plan (~156 runs of 20 s) takes ~10-25 min on two
busy cores; run it in the background with nice.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from leaf_common.atomic import atomic_open, atomic_path, check_output_dir, cli_errors, output_dir
from leaf_sim import experiment_scan as es
from leaf_sim.errors import ModelError


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="ros2 run leaf_sim experiment_scan",
        description="Where does the flexible model give the experiment's 5-7 Hz lamina "
        "contact-separation at U = 4 m/s, mu = kappa = 1 (issue 16)?",
    )
    ap.add_argument(
        "--ei-natural",
        type=float,
        nargs="+",
        default=list(es.MAP_EI_N),
        metavar="NM2",
        help="natural-lamina bending stiffnesses EI [N m^2] of the map "
        "(default: blade-only 1e-5 .. stiff midrib 1e-3)",
    )
    ap.add_argument(
        "--turbulence",
        type=float,
        nargs="+",
        default=list(es.MAP_TURBULENCE),
        metavar="TI",
        help="turbulence intensities sigma_u/U of the map (default 0 0.05 0.1 0.2 0.3)",
    )
    ap.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=list(es.MAP_SEEDS),
        help="turbulence seeds per turbulent point (default 0 1 2)",
    )
    ap.add_argument(
        "--length-scale",
        type=float,
        default=es.MAP_LENGTH_SCALE_M,
        metavar="M",
        help=f"turbulence length scale of the map [m] (default {es.MAP_LENGTH_SCALE_M})",
    )
    ap.add_argument(
        "--duration", type=float, default=es.DURATION_S, help="model time per run [s] (20)"
    )
    ap.add_argument(
        "--lamina-segments", type=int, default=3, metavar="N", help="hinges per lamina (3)"
    )
    ap.add_argument(
        "--groups",
        nargs="+",
        choices=es.GROUPS,
        default=list(es.GROUPS),
        help="which parts of the plan to run (default all: the map and every slice)",
    )
    ap.add_argument(
        "--workers", type=int, default=1, help="processes (default 1: the machine is shared)"
    )
    ap.add_argument(
        "--packaged-petioles",
        action="store_true",
        help="drop the leaf YAMLs' flexible_calibration: the flexible model on the rigid "
        "model's petioles and laminate (default: the calibration, as sim_node runs it)",
    )
    ap.add_argument("--natural", default=None, help="natural leaf parameter YAML")
    ap.add_argument("--artificial", default=None, help="artificial leaf parameter YAML")
    ap.add_argument("-o", "--output", default="experiment_scan_out", help="output folder")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument(
        "--from-csv",
        nargs="+",
        default=None,
        metavar="CSV",
        help="run nothing: rebuild the figure and the tables from these experiment_scan.csv "
        "files (joined)",
    )
    return ap


def read_csv(paths) -> list:
    rows = []
    for p in paths:
        try:
            with open(p, newline="") as fh:
                rows += es.rows_from_csv(list(csv.DictReader(fh)))
        except OSError as exc:
            raise ModelError(f"--from-csv {p}: cannot read ({exc.strerror})") from None
    if not rows:
        raise ModelError(f"--from-csv {' '.join(map(str, paths))}: no rows")
    return rows


def write_csv(rows, path: Path) -> None:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(es.CSV_FIELDS))
        w.writeheader()
        for r in rows:
            w.writerow(r.to_row())


def map_figure(rows, path: Path) -> None:
    """Three heat maps over EI_N x turbulence: rate (valid part), rate including the part
    beyond the beam tables (diagnostic), laminae in contact (with the petioles' share and the
    charge per contact); cells with a run meeting the target outlined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = es.map_cells(rows)
    if not cells:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "no map runs (group 'map' not in this scan)", ha="center")
        fig.savefig(path, dpi=80, format="png")
        plt.close(fig)
        return
    eis = sorted({c.ei_natural for c in cells})
    tis = sorted({c.turbulence for c in cells})
    shape = (len(tis), len(eis))
    grids = {k: np.full(shape, np.nan) for k in ("rate", "all", "charge", "pet", "out", "lam")}
    valid = np.zeros(shape, dtype=int)
    runs = np.zeros(shape, dtype=int)
    meet = np.zeros(shape, dtype=int)
    for c in cells:
        i, j = tis.index(c.turbulence), eis.index(c.ei_natural)
        grids["rate"][i, j] = c.rate_hz
        grids["all"][i, j] = c.rate_hz_all
        grids["charge"][i, j] = c.charge_nc
        grids["pet"][i, j] = c.petiole_contact_fraction
        grids["lam"][i, j] = c.lamina_contact_fraction
        grids["out"][i, j] = c.outside_fraction
        valid[i, j], runs[i, j], meet[i, j] = c.valid_runs, c.runs, c.meeting
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.2), constrained_layout=True)
    panels = (
        ("rate", "contact-separation rate [Hz], valid part", "viridis", (0, 8)),
        (
            "all",
            "rate incl. the part beyond the beam tables [Hz]\n(diagnostic, not physics)",
            "viridis",
            (0, 8),
        ),
        (
            "lam",
            "laminae in contact [share of time], valid part\n(pet: petioles; Q: nC/contact)",
            "cividis",
            (0, 1.0),
        ),
    )
    for ax, (key, title, cmap, (lo, hi)) in zip(axes, panels):
        data = np.ma.masked_invalid(grids[key])
        cm = plt.get_cmap(cmap).with_extremes(bad="#cccccc")
        im = ax.imshow(data, origin="lower", aspect="auto", cmap=cm, vmin=lo, vmax=hi)
        fig.colorbar(im, ax=ax, shrink=0.85)
        for i in range(shape[0]):
            for j in range(shape[1]):
                v = grids[key][i, j]
                if key == "all":
                    txt = f"{v:.1f}\nout {grids['out'][i, j]:.0%}" if math.isfinite(v) else "–"
                elif key == "rate":
                    pet = grids["pet"][i, j]
                    txt = (
                        f"{v:.1f}\npet {pet:.0%}" if math.isfinite(v) else "invalid"
                    ) + f"\n{valid[i, j]}/{runs[i, j]} ok"
                else:
                    q = grids["charge"][i, j]
                    txt = (
                        f"{v:.0%}\npet {grids['pet'][i, j]:.0%}" if math.isfinite(v) else "invalid"
                    ) + (f"\nQ {q:.2f}" if math.isfinite(q) else "")
                light = key == "lam" and math.isfinite(v) and v > 0.6  # yellow cells
                ax.text(
                    j, i, txt, ha="center", va="center", fontsize=7, color="k" if light else "w"
                )
                if meet[i, j]:
                    ax.add_patch(
                        plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2.5)
                    )
        ax.set_xticks(range(len(eis)), [f"{e:.2g}" for e in eis], rotation=45)
        ax.set_yticks(range(len(tis)), [f"{t:g}" for t in tis])
        ax.set_xlabel("natural-lamina EI [N m²] (default 2.5e-4)")
        ax.set_ylabel("turbulence intensity")
        ax.set_title(title, fontsize=10)
    fig.suptitle(
        "Flexible model, U = 4 m/s, mu = kappa = 1: target 5-7 Hz, petioles >= 90 %, "
        "0.5-0.9 nC (red outline: a run meets all three)",
        fontsize=11,
    )
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def _run(args) -> list:
    from leaf_sim.params import load_pair

    base = load_pair(args.natural, args.artificial)
    if args.packaged_petioles:
        base = es.without_calibration(base)
    points = es.plan(
        args.ei_natural,
        args.turbulence,
        args.seeds,
        length_scale_m=args.length_scale,
        duration_s=args.duration,
        segments=args.lamina_segments,
        groups=args.groups,
    )
    bar = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=len(points), unit="run", desc="experiment_scan", file=sys.stderr)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.n = done
            bar.refresh()

    try:
        rows = es.run_scan(base, points, workers=args.workers, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    return rows


@cli_errors("experiment_scan")
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = check_output_dir(args.output)  # before the scan: an unwritable folder fails at once
    try:
        if args.from_csv:
            rows = read_csv(args.from_csv)
        else:
            rows = _run(args)
    except ModelError as exc:
        print(f"experiment_scan: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("experiment_scan: interrupted; nothing written", file=sys.stderr)
        return 130
    output_dir(out)
    write_csv(rows, out / "experiment_scan.csv")
    with atomic_path(out / "experiment_scan.png") as tmp:
        map_figure(rows, tmp)
    with atomic_open(out / "experiment_scan.md", "w") as fh:
        fh.write(es.markdown(rows))
    print(f"{len(rows)} runs -> {out / 'experiment_scan.csv'}, .png, .md")
    for line in es.verdict(rows):
        print(line)
    failed = [r for r in rows if r.status != "ok"]
    for r in failed:
        print(
            f"run EI_N={r.ei_natural:g} TI={r.turbulence:g} seed={r.seed} {r.status}: {r.message}",
            file=sys.stderr,
        )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
