"""`ros2 run leaf_sim drop_test`: the gravity drop test of one leaf (paper, Fig. 5).

Without data: simulates the drop of the leaf and plots it. With a measured record (the
tracker's leaves.csv, any CSV with a time and a value column, or a bag with
/tracking/leaves), identifies Kt and R (optionally E or d) by least squares, overlays model and
experiment as in Fig. 5, prints the fitted parameters with their 1-sigma uncertainties and
writes a leaf parameter YAML that `sim_node` takes (`-p artificial_params_file:=...`).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import yaml

from leaf_common.atomic import atomic_path, cli_errors, output_dir, write_text
from leaf_sim.errors import ModelError

LEAVES = ("natural", "artificial")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ros2 run leaf_sim drop_test", description=__doc__)
    ap.add_argument("--leaf", choices=LEAVES, default="artificial", help="which leaf dropped")
    ap.add_argument("--params", default=None, help="that leaf's parameter YAML (default packaged)")
    ap.add_argument(
        "--data",
        default=None,
        help="measured record: CSV file (tracker leaves.csv or generic) or bag dir",
    )
    ap.add_argument(
        "--quantity",
        choices=("y_c", "phi"),
        default="y_c",
        help="recorded quantity: y_c (centre height, Fig. 5) or phi [default y_c]",
    )
    ap.add_argument("--time-column", default=None, help="CSV time column (default t_s)")
    ap.add_argument(
        "--column",
        default=None,
        help="CSV value column (default <leaf>_y_c_m from the tracker, or y_c_m / phi_rad)",
    )
    ap.add_argument(
        "--t-start",
        type=float,
        default=None,
        help="release time in the record [s] (default: its first sample)",
    )
    ap.add_argument("--duration", type=float, default=2.0, help="model-only drop length [s]")
    ap.add_argument(
        "--fit",
        choices=("kt", "e_pa", "d_m"),
        default=None,
        help="fit Kt (default), or the petiole modulus E or diameter d through the "
        "beam solver (always with R); with --calibrate the default is e_pa for the artificial "
        "leaf (its PET film: petiole and the lamina's PET layer) and d_m for the natural one",
    )
    ap.add_argument(
        "--calibrate",
        action="store_true",
        help="with --lamina flexible: fit the flexible model's petiole (--fit) and R to the "
        "Fig. 5 drop -- the record given with --data (a y_C record, as for the rigid fit), else "
        "the rigid model's drop with the packaged parameters (the project's Fig. 5 "
        "reproduction) -- and write them as the YAML's flexible_calibration section",
    )
    ap.add_argument(
        "--uncalibrated",
        action="store_true",
        help="--lamina flexible: ignore the YAML's flexible_calibration (the rigid model's "
        "petiole values)",
    )
    ap.add_argument(
        "--no-offset",
        action="store_true",
        help="do not fit a constant offset of the record (tracker origin = joint O)",
    )
    ap.add_argument(
        "--lamina",
        choices=("rigid", "flexible"),
        default="rigid",
        help="model drop with a rigid (Eq. 1, default) or flexible lamina (leaf_sim.flex_drop); "
        "with --data (a tracker tracks.csv or a bag with /tracking/markers) 'flexible' fits the "
        "lamina's EI and damping ratio with the petiole's Kt and R (leaf_sim.lamina_fit)",
    )
    ap.add_argument(
        "--lamina-segments", type=int, default=3, help="--lamina flexible: hinges (2..12)"
    )
    ap.add_argument(
        "--inertia",
        choices=("distributed", "point", "leaf"),
        default=None,
        help="rigid-lamina drop: the lamina's distributed inertia J_P = int mu x^2 dx (~1.33 m "
        "l^2, issue 16; the default with --data), Eq. 1's point mass m l^2, or the leaf's own "
        "(its YAML's inertia_kgm2, else m l^2: the default of a model-only drop, as sim_node "
        "runs it); the flexible lamina always has J_P",
    )
    ap.add_argument("-o", "--output", default="drop_test_out", help="output folder")
    return ap


def load_leaf(which: str, params: str | None):
    from leaf_sim.assemble import effective_leaves
    from leaf_sim.params import load_pair

    pair = load_pair(
        params if which == "natural" else None, params if which == "artificial" else None
    )
    return pair, effective_leaves(pair)[LEAVES.index(which)]


def read_record(
    path: str, which: str, quantity: str, time_col: str | None, value_col: str | None
) -> tuple[np.ndarray, np.ndarray]:
    p = Path(path)
    if not p.exists():
        raise ModelError(f"--data {path}: no such file or bag directory")
    if p.is_dir() or p.suffix == ".mcap":
        return _read_bag(p, which, quantity)
    with p.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ModelError(f"--data {path}: no rows (a CSV with a header line is expected)")
    cols = rows[0].keys()
    tc = time_col or "t_s"
    want = (
        [value_col]
        if value_col
        else (
            [f"{which}_y_c_m", "y_c_m"] if quantity == "y_c" else [f"{which}_phi_rad", "phi_rad"]
        )
    )
    vc = next((c for c in want if c in cols), None)
    if tc not in cols or vc is None:
        raise ModelError(
            f"--data {path}: need columns {tc!r} and one of {want}; "
            f"found {sorted(cols)} (use --time-column/--column)"
        )
    valid_col = f"{which}_valid" if f"{which}_valid" in cols else None
    t, x = [], []
    for r in rows:
        if valid_col and r[valid_col] not in ("1", "True", "true"):
            continue  # frames where the tracker lost the leaf
        try:
            tv, xv = float(r[tc]), float(r[vc])
        except ValueError:
            continue
        if math.isfinite(tv) and math.isfinite(xv):
            t.append(tv)
            x.append(xv)
    return np.array(t), np.array(x)


def _read_bag(path: Path, which: str, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    if quantity != "y_c":
        raise ModelError("a bag gives the tracked centre height: use --quantity y_c")
    from rclpy.serialization import deserialize_message

    from leaf_bag.reader import BagReader
    from leaf_interfaces.msg import TrackedLeaves

    t, x = [], []
    for m in BagReader(path).messages(topics=["/tracking/leaves"]):
        msg = deserialize_message(m.data, TrackedLeaves)
        pose = getattr(msg, which)
        if pose.valid:
            t.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
            x.append(pose.y_c_m)
    if not t:
        raise ModelError(f"{path}: no valid /tracking/leaves samples of the {which} leaf")
    return np.array(t), np.array(x)


def _theta_e_entry(theta_e) -> dict:
    return {
        "phi0_rad": {"value": float(theta_e.phi0_rad), "unit": "rad", "source": "fitted"},
        "coeffs": {
            "value": [float(c) for c in theta_e.coeffs],
            "unit": "rad, -, 1/rad, 1/rad^2",
            "source": "fitted",
            "note": "thetaE = sum c_k (phi - phi0)^k",
        },
        "range_rad": {
            "value": [float(c) for c in theta_e.range_rad],
            "unit": "rad",
            "source": "fitted",
        },
    }


def write_params(
    leaf_yaml_in: str | None,
    which: str,
    fit,
    out: Path,
    source: str,
    theta_e,
    inertia_kgm2: float | None = None,
) -> Path:
    """The leaf's YAML with the identified Kt (table stiffness) and R, sources noted."""
    from importlib.resources import files

    name = "natural_oleander.yaml" if which == "natural" else "artificial_prototype.yaml"
    src = Path(leaf_yaml_in) if leaf_yaml_in else files("leaf_sim") / "data" / name
    data = yaml.safe_load(Path(src).read_text())
    note = f"fitted by drop_test from {source}"
    data["kt_nm_per_rad"] = {
        "value": float(fit.kt_nm_per_rad),
        "unit": "N m/rad",
        "source": "fitted",
        "note": f"{note}; 1-sigma {fit.kt_std:.3g}",
    }
    data["damping_nms_per_rad"] = {
        "value": float(fit.damping_nms_per_rad),
        "unit": "N m s/rad",
        "source": "fitted",
        "note": f"{note}; 1-sigma {fit.damping_std:.3g}",
    }
    # the thetaE(phi) the fit used (from the NMSA), so the file reproduces the fitted motion
    data["theta_e"] = _theta_e_entry(theta_e)
    if inertia_kgm2 is not None:  # the fitted Kt, R belong to this inertia
        data["inertia_kgm2"] = {
            "value": float(inertia_kgm2),
            "unit": "kg m^2",
            "source": "inferred",
            "note": "the lamina's distributed inertia J_P about P (laminate), used by the fit",
        }
    data["stiffness_source"] = {
        "value": "table",
        "unit": "-",
        "source": "fitted",
        "note": "Kt identified from the drop test",
    }
    if fit.extra_name:
        data.setdefault("petiole", {})[fit.extra_name] = {
            "value": float(fit.extra_value),
            "unit": "Pa" if fit.extra_name == "e_pa" else "m",
            "source": "fitted",
            "note": f"{note}; 1-sigma {fit.extra_std:.3g}",
        }
    path = out / f"{which}_fitted.yaml"
    write_text(
        path,
        f"# {which} leaf parameters identified by drop_test\n"
        + yaml.safe_dump(data, sort_keys=False),
    )
    return path


def figure(t, measured, model_default, model_fit, quantity: str, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scale, unit = (1e3, "mm") if quantity == "y_c" else (180 / math.pi, "deg")
    fig, ax = plt.subplots(figsize=(8, 4))
    if measured is not None:
        ax.plot(t, measured * scale, ".", ms=2, color="k", label="experiment")
    ax.plot(t, model_default * scale, "--", color="tab:grey", label="model, default parameters")
    if model_fit is not None:
        ax.plot(t, model_fit * scale, color="tab:red", label="model, identified parameters")
    ax.set_xlabel("t since release [s]")
    ax.set_ylabel(("vertical deflection $y_C$" if quantity == "y_c" else "φ") + f" [{unit}]")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def _read_marker_bag(path: str | Path, leaf_name: str) -> tuple[np.ndarray, np.ndarray]:
    """As lamina_fit.read_marker_csv, from a bag's /tracking/markers (TrackedMarkers)."""
    from rclpy.serialization import deserialize_message

    from leaf_bag.reader import BagReader
    from leaf_interfaces.msg import TrackedMarkers
    from leaf_sim.lamina_fit import MARKERS

    names = {f"{leaf_name}_{m}": i for i, m in enumerate(MARKERS)}
    ts, rows = [], []
    for m in BagReader(Path(path)).messages(topics=["/tracking/markers"]):
        msg = deserialize_message(m.data, TrackedMarkers)
        cell = np.full((3, 2), np.nan)
        for mk in msg.markers:
            i = names.get(mk.name)
            if i is not None and mk.valid and math.isfinite(mk.x_mm) and math.isfinite(mk.y_mm):
                cell[i] = (mk.x_mm * 1e-3, mk.y_mm * 1e-3)
        ts.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
        rows.append(cell)
    if not ts:
        raise ModelError(f"{path}: no /tracking/markers messages")
    order = np.argsort(ts)
    return np.asarray(ts)[order], np.stack(rows)[order]


def _lamina_fit_main(args, leaf, g: float, out: Path) -> int:
    """--lamina flexible --data: the lamina fit from the base/centre/tip markers."""
    from leaf_sim import lamina_fit as lf

    p = Path(args.data)
    if p.is_dir() or p.suffix == ".mcap":
        t, mk = _read_marker_bag(p, args.leaf)
    else:
        t, mk = lf.read_marker_csv(p, args.leaf)
    t0 = t[0] if args.t_start is None else args.t_start
    keep = t >= t0
    t, mk = t[keep] - t0, mk[keep]
    fit = lf.fit_lamina_drop(t, mk, leaf, g=g, segments=args.lamina_segments)
    output_dir(out)
    path = write_lamina_params(args.params, args.leaf, fit, out, p.name, leaf.theta_e)
    best = lf.drop_markers(
        lf._with(leaf, np.array([fit.values[k] for k in lf.FIT_NAMES])),
        t,
        g=g,
        segments=fit.segments,
    )
    start = lf.drop_markers(leaf, t, g=g, segments=fit.segments)
    figure(
        t,
        mk[:, 2, 1],
        start[:, 2, 1],
        best[:, 2, 1],
        "y_c",
        out / "drop_test.png",
        f"{args.leaf} lamina tip: fitted EI {fit.values['ei_nm2']:.3g} N m^2 "
        f"({fit.segments} hinges)",
    )
    units = {
        "ei_nm2": "N m^2",
        "damping_ratio": "-",
        "kt_nm_per_rad": "N m/rad",
        "damping_nms_per_rad": "N m s/rad",
    }
    print(
        f"{args.leaf} leaf lamina drop fit ({t.size} frames, {t[-1]:.2f} s, {fit.segments} hinges)"
    )
    for k in lf.FIT_NAMES:
        flag = "" if fit.identified[k] else "  (not identified: 1-sigma > 50 %; not written)"
        print(f"  {k:20s} {fit.values[k]:.5g} +- {fit.std[k]:.2g} {units[k]}{flag}")
    print(f"  marker residual RMS {fit.residual_rms_m * 1e3:.3g} mm")
    print(f"parameters: {path}  (sim_node: -p {args.leaf}_params_file:={path})")
    print(f"figure:     {out / 'drop_test.png'} (tip height)")
    if not fit.success:
        print(f"drop_test: the fit did not converge: {fit.message}", file=sys.stderr)
        return 1
    return 0


def write_lamina_params(
    leaf_yaml_in: str | None, which: str, fit, out: Path, source: str, theta_e
):
    """The leaf's YAML with the lamina's fitted EI and damping ratio and the petiole's Kt and R
    of the flexible drop (each marked fitted, with its source and 1-sigma)."""
    from importlib.resources import files

    name = "natural_oleander.yaml" if which == "natural" else "artificial_prototype.yaml"
    src = Path(leaf_yaml_in) if leaf_yaml_in else files("leaf_sim") / "data" / name
    data = yaml.safe_load(Path(src).read_text())
    note = (
        f"fitted by drop_test --lamina flexible from {source} (flexible drop, "
        f"{fit.segments} hinges, distributed inertia)"
    )

    def entry(key, unit):
        return {
            "value": float(fit.values[key]),
            "unit": unit,
            "source": "fitted",
            "note": f"{note}; 1-sigma {fit.std[key]:.3g}",
        }

    # the lamina fit's Kt and R are the flexible model's own values now
    data.pop("flexible_calibration", None)
    lam = data.setdefault("lamina", {})
    if fit.identified["ei_nm2"]:
        lam.pop("layers", None)  # the fitted EI replaces the stack's
        lam["ei_nm2"] = entry("ei_nm2", "N m^2")
    if fit.identified["damping_ratio"]:
        lam["damping_ratio"] = entry("damping_ratio", "1")
    if fit.identified["kt_nm_per_rad"]:
        data["kt_nm_per_rad"] = entry("kt_nm_per_rad", "N m/rad")
        data["stiffness_source"] = {
            "value": "table",
            "unit": "-",
            "source": "fitted",
            "note": "Kt identified from the flexible drop test",
        }
        data["theta_e"] = _theta_e_entry(theta_e)  # the thetaE(phi) the fit used
    if fit.identified["damping_nms_per_rad"]:
        data["damping_nms_per_rad"] = entry("damping_nms_per_rad", "N m s/rad")
    path = out / f"{which}_fitted.yaml"
    write_text(
        path,
        f"# {which} leaf parameters identified by drop_test --lamina flexible\n"
        + yaml.safe_dump(data, sort_keys=False),
    )
    return path


CALIBRATION_UNITS = {"e_pa": "Pa", "d_m": "m", "kt_nm_per_rad": "N m/rad"}


def _calibrate_main(args, leaf, g: float, out: Path) -> int:
    """--lamina flexible --calibrate: the flexible model's petiole fitted to the Fig. 5 drop."""
    from leaf_sim import flex_calibration as fc
    from leaf_sim import identify
    from leaf_sim.flex_drop import simulate_drop_flexible

    which = {"kt": "kt_nm_per_rad", None: None}.get(args.fit, args.fit)
    if which is None:
        which = "d_m" if "d_m" in leaf.petiole else "e_pa"
    base = dataclasses.replace(leaf, flexible_calibration={})
    if args.data is None:
        # the project's Fig. 5 reproduction: the rigid model's drop (packaged parameters,
        # Eq. 1's point mass, as reproduce_paper's rigid rows), 900 fps as the tracker
        t = np.arange(0.0, 3.0, 1 / 900)
        x = identify.simulate_drop(base, t, g=g, quantity="y_c")
        record = "the rigid model's Fig. 5 drop (packaged parameters, 3 s)"
    else:
        t, x = read_record(args.data, args.leaf, "y_c", args.time_column, args.column)
        t0 = t[0] if args.t_start is None else args.t_start
        keep = t >= t0
        t, x = t[keep] - t0, x[keep]
        record = Path(args.data).name
    n = args.lamina_segments
    fit = fc.fit_flexible_drop(t, x, base, which=which, g=g, segments=n)
    cal = {which: fit.extra_value, "damping_nms_per_rad": fit.damping_nms_per_rad}
    fitted = fc.calibrated(base, g, cal)
    y_fit = simulate_drop_flexible(fitted, t, g=g, quantity="y_c", segments=n)
    y_old = simulate_drop_flexible(base, t, g=g, quantity="y_c", segments=n)
    f_fit = identify.natural_frequency_hz(t, y_fit)
    f_old = identify.natural_frequency_hz(t, y_old)
    command = (
        f"ros2 run leaf_sim drop_test --leaf {args.leaf} --lamina flexible --calibrate"
        + (f" --lamina-segments {n}" if n != 3 else "")
        + (f" --data {record}" if args.data is not None else "")
    )
    source = f"{fc.SOURCE}, {command}"
    units = dict(CALIBRATION_UNITS, damping_nms_per_rad="N m s/rad")
    sens = {
        which: f"{fit.extra_std:.3g} {units[which]} per 1 % of the record's frequency",
        "damping_nms_per_rad": f"{fit.damping_std:.3g} N m s/rad per 1 % of its log decrement",
    }
    section = {
        k: {
            "value": float(v),
            "unit": units[k],
            "source": source,
            "note": f"matches the frequency and log decrement of {record}; {n} hinges; "
            f"flexible drop {f_fit:.3f} Hz (record {fit.frequency_hz:.3f} Hz, uncalibrated "
            f"{f_old:.3f} Hz); sensitivity {sens[k]}",
        }
        for k, v in cal.items()
    }
    output_dir(out)
    from importlib.resources import files

    name = "natural_oleander.yaml" if args.leaf == "natural" else "artificial_prototype.yaml"
    src = Path(args.params) if args.params else files("leaf_sim") / "data" / name
    data = yaml.safe_load(Path(src).read_text())
    data["flexible_calibration"] = section
    path = out / f"{args.leaf}_fitted.yaml"
    write_text(
        path,
        f"# {args.leaf} leaf parameters with the flexible model's calibration ({command})\n"
        + yaml.safe_dump(data, sort_keys=False),
    )
    figure(
        t,
        x,
        y_old,
        y_fit,
        "y_c",
        out / "drop_test.png",
        f"{args.leaf} leaf, flexible model calibrated on {record}: {f_fit:.2f} Hz",
    )
    print(f"{args.leaf} leaf: flexible-model calibration on {record} ({n} hinges)")
    print(f"  record frequency      {fit.frequency_hz:.4f} Hz")
    print(f"  flexible, uncalibrated {f_old:.4f} Hz")
    print(f"  flexible, calibrated   {f_fit:.4f} Hz")
    print(f"  log decrement         record {fit.log_decrement:.4f}")
    print(f"  {which:21s} {fit.extra_value:.5g} {units[which]} ({sens[which]})")
    print(f"  Kt (from it)          {fitted.kt_nm_per_rad:.5g} N m/rad")
    print(f"  R                     {fit.damping_nms_per_rad:.5g} N m s/rad")
    print(f"  waveform RMS (means removed) {fit.residual_rms * 1e3:.3g} mm")
    print("flexible_calibration section (the leaf YAML):")
    print(yaml.safe_dump({"flexible_calibration": section}, sort_keys=False), end="")
    print(f"parameters: {path}")
    if not fit.success:
        print(f"drop_test: the fit did not converge: {fit.message}", file=sys.stderr)
        return 1
    return 0


@cli_errors("drop_test")
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from leaf_sim import identify

    out = Path(args.output)
    try:
        pair, leaf = load_leaf(args.leaf, args.params)
        g = pair.gravity_mps2
        if args.inertia is None:
            args.inertia = "leaf" if args.data is None else "distributed"
        if args.lamina == "rigid" and args.inertia == "distributed":
            from leaf_sim.laminate import with_distributed_inertia

            leaf = with_distributed_inertia(leaf)
        elif args.lamina == "rigid" and args.inertia == "point":
            leaf = dataclasses.replace(leaf, inertia_kgm2=None)
        flexible = args.lamina == "flexible"
        if args.calibrate and not flexible:
            raise ModelError("--calibrate calibrates the flexible model: add --lamina flexible")
        if flexible:
            from leaf_sim.flex_calibration import calibrated
            from leaf_sim.laminate import MAX_SEGMENTS, MIN_SEGMENTS

            if not MIN_SEGMENTS <= args.lamina_segments <= MAX_SEGMENTS:
                raise ModelError(
                    f"--lamina-segments {args.lamina_segments}: allowed "
                    f"{MIN_SEGMENTS}..{MAX_SEGMENTS}"
                )
            if args.calibrate:
                return _calibrate_main(args, leaf, g, out)
            if args.uncalibrated:
                leaf = dataclasses.replace(leaf, flexible_calibration={})
            else:
                leaf = calibrated(leaf, g)
            if args.data is not None:
                return _lamina_fit_main(args, leaf, g, out)
        if args.data is None:
            if not 0.05 <= args.duration <= 60:
                raise ModelError(f"--duration {args.duration}: allowed 0.05..60 s")
            t = np.arange(0.0, args.duration, 1e-3)
            if flexible:
                from leaf_sim.flex_drop import simulate_drop_flexible

                x = simulate_drop_flexible(
                    leaf, t, g=g, quantity=args.quantity, segments=args.lamina_segments
                )
            else:
                x = identify.simulate_drop(leaf, t, g=g, quantity=args.quantity)
            output_dir(out)
            f = identify.natural_frequency_hz(t, x)
            figure(
                t,
                None,
                x,
                None,
                args.quantity,
                out / "drop_test.png",
                f"{args.leaf} leaf drop (model, {args.lamina} lamina): {f:.2f} Hz",
            )
            print(
                f"{args.leaf} leaf, model drop ({args.lamina} lamina): frequency {f:.3f} Hz, Kt = "
                f"{leaf.kt_nm_per_rad:.4g} N m/rad, "
                f"R = {leaf.damping_nms_per_rad:.4g} N m s/rad"
            )
            print(f"figure: {out / 'drop_test.png'}")
            return 0
        t, x = read_record(args.data, args.leaf, args.quantity, args.time_column, args.column)
        t0 = t[0] if args.t_start is None else args.t_start
        keep = t >= t0
        t, x = t[keep] - t0, x[keep]
        extra = None if args.fit in (None, "kt") else args.fit
        model = identify.petiole_stiffness_model(leaf, extra, g) if extra else None
        guess = None if extra is None else float(leaf.petiole[extra])
        fit = identify.fit_drop(
            t,
            x,
            leaf,
            quantity=args.quantity,
            g=g,
            stiffness_model=model,
            extra_name=extra,
            extra_guess=guess,
            fit_offset=not args.no_offset,
        )
    except ModelError as exc:
        print(f"drop_test: {exc}", file=sys.stderr)
        return 2
    output_dir(out)
    fitted_leaf = dataclasses.replace(
        leaf, kt_nm_per_rad=fit.kt_nm_per_rad, damping_nms_per_rad=fit.damping_nms_per_rad
    )
    if fit.extra_name:
        _, te = model(fit.extra_value)
        fitted_leaf = dataclasses.replace(fitted_leaf, theta_e=te)
    x_fit = identify.simulate_drop(fitted_leaf, t, g=g, quantity=args.quantity) + fit.offset
    x_def = identify.simulate_drop(leaf, t, g=g, quantity=args.quantity) + fit.offset
    yaml_path = write_params(
        args.params,
        args.leaf,
        fit,
        out,
        Path(args.data).name,
        fitted_leaf.theta_e,
        leaf.inertia_kgm2,
    )
    figure(
        t,
        x,
        x_def,
        x_fit,
        args.quantity,
        out / "drop_test.png",
        f"{args.leaf} leaf drop: measured {fit.frequency_hz:.2f} Hz, "
        f"log decrement {fit.log_decrement:.3f}",
    )
    unit = "m" if args.quantity == "y_c" else "rad"
    print(f"{args.leaf} leaf drop test ({t.size} samples, {t[-1]:.2f} s)")
    print(f"  inertia          {leaf.jt_kgm2:.4g} kg m^2 ({args.inertia})")
    print(f"  frequency        {fit.frequency_hz:.4f} Hz")
    print(f"  log decrement    {fit.log_decrement:.4f} (damping ratio {fit.damping_ratio:.4f})")
    print(f"  Kt               {fit.kt_nm_per_rad:.5g} +- {fit.kt_std:.2g} N m/rad")
    print(f"  R                {fit.damping_nms_per_rad:.5g} +- {fit.damping_std:.2g} N m s/rad")
    if fit.extra_name:
        print(f"  {fit.extra_name:16s} {fit.extra_value:.5g} +- {fit.extra_std:.2g}")
    if not args.no_offset:
        print(f"  record offset    {fit.offset:.4g} {unit}")
    print(f"  residual RMS     {fit.residual_rms:.3g} {unit}")
    print(f"parameters: {yaml_path}  (sim_node: -p {args.leaf}_params_file:={yaml_path})")
    print(f"figure:     {out / 'drop_test.png'}")
    if not fit.success:
        print(f"drop_test: the fit did not converge: {fit.message}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
