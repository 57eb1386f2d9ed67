"""`ros2 run leaf_sim sweep`: the design sweep U x mu x kappa from the command line.

Writes sweep.csv (one row per run) and flower.png (Fig. 6 style) to the output folder, plus
per-run time-series figures on request. `--scheduler tcp://HOST:8786` runs the same sweep on
an existing Dask cluster; results are identical to the local run (same code, same inputs).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from leaf_common.atomic import atomic_open, atomic_path, check_output_dir, cli_errors, output_dir
from leaf_sim.errors import ModelError
from leaf_sim.laminate import MAX_SEGMENTS, MIN_SEGMENTS
from leaf_sim.params import LAMINA_MODELS
from leaf_sim.sweep import CSV_FIELDS, PAPER_KAPPA, PAPER_MU, PAPER_U, RunResult, run_sweep


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="ros2 run leaf_sim sweep",
        description="Design sweep of the hybrid leaf pair (Meder et al. 2022, Eq. 7, Fig. 6).",
    )
    ap.add_argument(
        "--u",
        type=float,
        nargs="+",
        default=list(PAPER_U),
        metavar="M_S",
        help="wind speeds U [m/s] (default: the paper's 4 5 6 8 10)",
    )
    ap.add_argument(
        "--mu",
        type=float,
        nargs="+",
        default=list(PAPER_MU),
        help="mass factors of the artificial leaf (default 0.6 1 1.4)",
    )
    ap.add_argument(
        "--kappa",
        type=float,
        nargs="+",
        default=list(PAPER_KAPPA),
        help="stiffness factors of the artificial petiole (default 0.6 1 1.4)",
    )
    ap.add_argument("--duration", type=float, default=10.0, help="model time per run [s]")
    ap.add_argument("-o", "--output", default="sweep_out", help="output folder (created)")
    ap.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    ap.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:8786",
        help="address of an existing dask.distributed scheduler",
    )
    ap.add_argument("--natural", default=None, help="natural leaf parameter YAML")
    ap.add_argument("--artificial", default=None, help="artificial leaf parameter YAML")
    ap.add_argument(
        "--plot-runs",
        nargs="*",
        default=None,
        metavar="U,MU,KAPPA",
        help="write a time-series figure per run (no value: every run)",
    )
    ap.add_argument(
        "--turbulence-intensity",
        type=float,
        default=0.0,
        metavar="TI",
        help="free-stream turbulence sigma_u/U on top of Eq. 8 (default 0: none)",
    )
    ap.add_argument(
        "--turbulence-length-scale",
        type=float,
        default=None,
        metavar="M",
        help="integral length scale L [m] (default: model_defaults.yaml, 0.2)",
    )
    ap.add_argument(
        "--turbulence-spectrum",
        choices=("von_karman", "kaimal"),
        default=None,
        help="turbulence spectrum (default von_karman)",
    )
    ap.add_argument(
        "--turbulence-cutoff-hz",
        type=float,
        default=None,
        metavar="HZ",
        help="highest resolved turbulence frequency (default 50 Hz)",
    )
    ap.add_argument(
        "--seed",
        type=int,
        default=None,
        help="turbulence seed (default 0; every run gets the same realisation)",
    )
    ap.add_argument(
        "--lamina",
        choices=LAMINA_MODELS,
        default="rigid",
        help="lamina model: rigid (Eq. 1-4, default) or flexible (bending laminae)",
    )
    ap.add_argument(
        "--lamina-segments",
        type=int,
        default=None,
        metavar="N",
        help=f"--lamina flexible: hinges per lamina, {MIN_SEGMENTS}..{MAX_SEGMENTS} "
        "(default: model_defaults.yaml, 3)",
    )
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def lamina_overrides(args) -> dict:
    """The pair overrides of --lamina / --lamina-segments (checked by load_pair)."""
    over = {"lamina_model": args.lamina}
    if args.lamina_segments is not None:
        over["lamina_segments"] = args.lamina_segments
    return over


def turbulence_overrides(args) -> dict:
    """The pair overrides of the --turbulence-* options that were given."""
    over = {"wind.turbulence_intensity": args.turbulence_intensity}
    for opt, key in (
        ("turbulence_length_scale", "length_scale_m"),
        ("turbulence_spectrum", "spectrum"),
        ("turbulence_cutoff_hz", "cutoff_hz"),
        ("seed", "seed"),
    ):
        if getattr(args, opt) is not None:
            over[f"wind.turbulence_{key}"] = getattr(args, opt)
    return over


def write_csv(results: list[RunResult], path: Path) -> None:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(CSV_FIELDS))
        w.writeheader()
        for r in results:
            w.writerow(r.to_row())


def _client(address: str):
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - pinned in requirements.txt
        raise ModelError("--scheduler needs dask.distributed (pip install distributed)") from exc
    try:
        return Client(address, timeout=10)
    except OSError as exc:
        raise ModelError(
            f"--scheduler {address}: cannot connect ({exc}); start one with "
            "`dask scheduler` and `dask worker tcp://HOST:8786`"
        ) from None


@cli_errors("sweep")
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = check_output_dir(args.output)  # before the sweep: an unwritable folder fails at once
    try:
        from leaf_sim.params import load_pair

        over = {**turbulence_overrides(args), **lamina_overrides(args)}
        pair = load_pair(args.natural, args.artificial, over)
        runs = len(args.u) * len(args.mu) * len(args.kappa)
        bar = None
        if not args.no_progress:
            from tqdm import tqdm

            bar = tqdm(total=runs, unit="run", desc="sweep", file=sys.stderr)

        def progress(done: int, total: int) -> None:
            if bar is not None:
                bar.n = done
                bar.refresh()

        client = _client(args.scheduler) if args.scheduler else None
        try:
            results = run_sweep(
                args.u,
                args.mu,
                args.kappa,
                t_end_s=args.duration,
                workers=args.workers,
                progress=progress,
                executor=client,
                pair=pair,
            )
        finally:
            if bar is not None:
                bar.close()
            if client is not None:
                client.close()
    except ModelError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2
    output_dir(out)
    write_csv(results, out / "sweep.csv")
    from leaf_sim.sweep_figures import flower_figure, run_figure

    with atomic_path(out / "flower.png") as tmp:
        flower_figure(results, tmp)
    if args.plot_runs is not None:
        wanted = _parse_runs(args.plot_runs)
        for r in results:
            if r.status == "setup_failed":
                continue  # nothing ran: no time series to draw (the row says why)
            if wanted is None or (r.u_mps, r.mu, r.kappa) in wanted:
                name = f"run_U{r.u_mps:g}_mu{r.mu:g}_kappa{r.kappa:g}.png"
                with atomic_path(out / name) as tmp:
                    run_figure(pair, r, tmp)
    counts: dict[str, int] = {}
    for r in results:
        counts[r.outcome] = counts.get(r.outcome, 0) + 1
    print(f"{len(results)} runs -> {out / 'sweep.csv'}, {out / 'flower.png'}")
    print("outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    invalid = [r for r in results if r.status == "ok" and not r.valid]
    if invalid:
        print(
            f"{len(invalid)} runs left the model's validity (beam tables; figures over the "
            "valid part only, column valid_until_s)"
        )
    failed = [r for r in results if r.status != "ok"]
    for r in failed:
        print(
            f"run U={r.u_mps} mu={r.mu} kappa={r.kappa} {r.status}: {r.message}", file=sys.stderr
        )
    return 1 if failed else 0


def _parse_runs(items: list[str]) -> set[tuple[float, float, float]] | None:
    if not items:
        return None
    wanted = set()
    for it in items:
        try:
            u, m, k = (float(x) for x in it.split(","))
        except ValueError:
            raise SystemExit(
                f"sweep: --plot-runs {it!r}: expected U,MU,KAPPA e.g. 6,0.6,1"
            ) from None
        wanted.add((u, m, k))
    return wanted


if __name__ == "__main__":
    sys.exit(main())
