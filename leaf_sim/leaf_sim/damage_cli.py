"""`ros2 run leaf_sim damage_check`: static safety report for a leaf + device combination.

Jourawski shear at the natural petiole (device weight + wind drag), safety factor, what the
leaf can still take, and the strain of the ITO electrode in the artificial petiole (static
equilibrium under the device's weight; with --simulate also the maximum over a wind run).
Exit code 0 = every check passes, 1 = a check fails, 2 = bad input.
"""

from __future__ import annotations

import argparse
import sys

from leaf_sim.errors import ModelError


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ros2 run leaf_sim damage_check", description=__doc__)
    ap.add_argument(
        "--device-mass-g",
        type=float,
        default=None,
        help="mass of the artificial leaf / device [g] (default: the prototype, 3 g)",
    )
    ap.add_argument("--wind", type=float, default=10.0, help="wind speed U [m/s] (default 10)")
    ap.add_argument(
        "--d-mm",
        type=float,
        default=None,
        help="natural petiole diameter [mm] (default: the leaf file, 3 mm)",
    )
    ap.add_argument(
        "--leaf-mass-g",
        type=float,
        default=None,
        help="natural leaf mass [g] (default: the leaf file)",
    )
    ap.add_argument(
        "--area-m2",
        type=float,
        default=None,
        help="area catching the wind [m^2] (default: natural + artificial lamina)",
    )
    ap.add_argument(
        "--cd",
        type=float,
        default=1.0,
        help="drag coefficient on the full area (paper's check: 1)",
    )
    ap.add_argument(
        "--simulate",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="also simulate SECONDS of wind and report the max ITO strain and stress",
    )
    ap.add_argument("--natural", default=None, help="natural leaf parameter YAML")
    ap.add_argument("--artificial", default=None, help="artificial leaf parameter YAML")
    return ap


def static_ito_strain(pair, device_mass_kg: float) -> float:
    """ITO strain of the artificial petiole at the dynamics' rest position (the pair at rest, A
    resting on N, device mass as mu * m_A): the same petiole model as the dynamics and sweep.
    ModelError when the dynamics cannot represent that device (mu out of range, rest angle
    outside the petiole's beam table)."""
    import numpy as np

    from leaf_sim import assemble
    from leaf_sim.sweep import ito_strain_table

    p = pair.replace({"mu": device_mass_kg / pair.artificial.mass_kg})
    vec, _, _, nat, art = assemble.pack(p)
    phi_a = float(assemble.start_state(p, vec, nat, art)[1])
    phi_tab, strain_tab = ito_strain_table(pair)
    if not phi_tab[0] <= phi_a <= phi_tab[-1]:
        raise ModelError(
            f"the artificial petiole's rest angle {np.degrees(phi_a):.1f} deg is "
            f"outside its beam table {np.degrees(phi_tab[0]):.1f}.."
            f"{np.degrees(phi_tab[-1]):.1f} deg"
        )
    return float(np.interp(phi_a, phi_tab, strain_tab))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        from leaf_sim import damage
        from leaf_sim.params import load_pair

        pair = load_pair(args.natural, args.artificial)
        nat, art = pair.natural, pair.artificial
        device = art.mass_kg if args.device_mass_g is None else args.device_mass_g * 1e-3
        d_m = float(nat.petiole.get("d_m", 3e-3)) if args.d_mm is None else args.d_mm * 1e-3
        leaf_mass = nat.mass_kg if args.leaf_mass_g is None else args.leaf_mass_g * 1e-3
        area = nat.area_m2 + art.area_m2 if args.area_m2 is None else args.area_m2
        strain, ito_note = 0.0, None
        if device > 0:
            try:
                strain = static_ito_strain(pair, device)
            except ModelError as exc:  # the shear checks still stand; say why ITO is missing
                strain, ito_note = (
                    None,
                    f"ITO strain not checked for a {device * 1e3:g} g device: {exc}",
                )
        sim_line = None
        if args.simulate > 0:
            from leaf_sim.sweep import ito_strain_table, run_one

            # the same ITO table the sweep uses for its column
            run = run_one(
                pair, args.wind, device / art.mass_kg, 1.0, args.simulate, ito_strain_table(pair)
            )
            strain = max(strain or 0.0, run.max_ito_strain)
            sim_line = (
                f"simulated {args.simulate:g} s at {args.wind:g} m/s: outcome "
                f"{run.outcome}, max petiole stress {run.max_petiole_stress_pa / 1e3:.2f}"
                f" kPa, max ITO strain {run.max_ito_strain:.4g}"
            )
            if run.status != "ok":
                raise ModelError(f"--simulate: the run failed ({run.message})")
            if not run.valid:
                sim_line += (
                    f" (over the valid part only: the model left its range at "
                    f"{run.valid_until_s:.3g} s, {run.invalid_reason})"
                )
        report = damage.damage_report(
            d_m, leaf_mass, device, args.wind, area, ito_strain=strain, cd=args.cd
        )
    except ModelError as exc:
        print(f"damage_check: {exc}", file=sys.stderr)
        return 2
    for line in report.lines():
        print(line)
    if ito_note:
        print(ito_note)
    if sim_line:
        print(sim_line)
    print("RESULT: " + ("PASS" if report.passed else "FAIL"))
    return 0 if report.passed else 1


if __name__ == "__main__":
    sys.exit(main())
