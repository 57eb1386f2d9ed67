"""Damage and safety checks of the paper (Meder et al. 2022, sections on damage and Table 1).

- Jourawski shear of the semicircular petiole section, tau = V Q / (w I), at the neutral axis
  (through the centroid, parallel to the flat face), with the paper's y_G, w, I, A;
- the breaking load V_U = tau_U w I / Q and the added mass m_add = V_U / g (tau_U = 0.74 MPa);
- safety factor m_add / m_leaf, wind drag 0.5 rho C_D S U^2, the added mass and the wind the
  petiole can still take with a device on it;
- the strain of the ITO electrode against its ultimate strain 0.022 (Cairns et al. 2001).

As in the paper's Table 1, V counts only loads *added* to the leaf (m_add g): tau_U was computed
that way, so the leaf's own weight is already inside tau_U and is not added again here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from leaf_sim.errors import ModelError
from leaf_sim.sections import check_positive, semicircle_geometry

TAU_U_PA = 0.74e6  # mean ultimate shear stress of N. oleander petioles [PAPER]
G_PAPER = 9.806  # m/s^2, the paper's g
ITO_ULTIMATE_STRAIN = 0.022  # [PAPER] citing Cairns et al. 2001
RHO_DRAG = 1.2  # kg/m^3, the paper's drag estimate (Eq. 2 uses 1.22)


def _nonneg(name: str, value: float, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number >= 0 {unit}, got {value!r}") from None
    if not math.isfinite(v) or v < 0.0:
        raise ModelError(f"{name} must be finite and >= 0 {unit}, got {value!r}")
    return v


def first_moment_above_neutral_axis_m3(d_m: float) -> float:
    """Q: first moment about the centroidal axis of the part of the semicircle beyond it.

    Closed form of the paper's Eq. 6 integral for the curved part, y from y_G to R = d/2,
    width 2 sqrt(R^2 - y^2): Q = 2/3 (R^2 - y_G^2)^(3/2) - y_G A_above.
    """
    g = semicircle_geometry(d_m)
    r, yg = g.d_m / 2.0, g.y_g_m
    h = math.sqrt(r * r - yg * yg)
    area_above = r * r * math.pi / 2.0 - yg * h - r * r * math.asin(yg / r)
    return 2.0 / 3.0 * h**3 - yg * area_above


def jourawski_shear_stress_pa(shear_force_n: float, d_m: float) -> float:
    """tau = V Q / (w I) at the neutral axis of a semicircle of diameter d (= 3.57 V / d^2)."""
    v = _nonneg("shear_force_n", shear_force_n, "N")
    g = semicircle_geometry(d_m)
    q = first_moment_above_neutral_axis_m3(d_m)
    return v * q / (g.width_at_centroid_m * g.i_centroid_m4)


def breaking_shear_force_n(d_m: float, tau_u_pa: float = TAU_U_PA) -> float:
    """V_U = tau_U w I / Q: the shear force that breaks a petiole of diameter d."""
    tau_u = check_positive("tau_u_pa", tau_u_pa, "Pa")
    g = semicircle_geometry(d_m)
    q = first_moment_above_neutral_axis_m3(d_m)
    return tau_u * g.width_at_centroid_m * g.i_centroid_m4 / q


def breaking_added_mass_kg(d_m: float, tau_u_pa: float = TAU_U_PA, g: float = G_PAPER) -> float:
    """m_add = V_U / g: the mass hung at the lamina that breaks the petiole (paper, Table 1)."""
    return breaking_shear_force_n(d_m, tau_u_pa) / check_positive("g", g, "m/s^2")


def safety_factor(m_add_kg: float, m_leaf_kg: float) -> float:
    """m_add / m_leaf (the paper reports 111-409 for N. oleander)."""
    m_add = check_positive("m_add_kg", m_add_kg, "kg")
    return m_add / check_positive("m_leaf_kg", m_leaf_kg, "kg")


def drag_force_n(
    wind_speed_m_s: float, area_m2: float, rho_kg_m3: float = RHO_DRAG, cd: float = 1.0
) -> float:
    """F = 0.5 rho C_D S U^2 (paper: 10 m/s, 0.0026 m^2, rho 1.2, C_D 1 -> 0.156 N)."""
    u = _nonneg("wind_speed_m_s", wind_speed_m_s, "m/s")
    s = check_positive("area_m2", area_m2, "m^2")
    rho = check_positive("rho_kg_m3", rho_kg_m3, "kg/m^3")
    c = check_positive("cd", cd)
    return 0.5 * rho * c * s * u * u


def max_wind_speed_m_s(
    capacity_n: float, area_m2: float, rho_kg_m3: float = RHO_DRAG, cd: float = 1.0
) -> float:
    """Wind speed whose drag alone equals `capacity_n` (0 if capacity_n is 0)."""
    cap = _nonneg("capacity_n", capacity_n, "N")
    s = check_positive("area_m2", area_m2, "m^2")
    rho = check_positive("rho_kg_m3", rho_kg_m3, "kg/m^3")
    c = check_positive("cd", cd)
    return math.sqrt(2.0 * cap / (rho * c * s))


def ito_strain_from_curvature(curvature_per_m: float, z_ito_m: float) -> float:
    """|strain| = |kappa| z, z the ITO fibre's distance from the neutral axis."""
    k = float(curvature_per_m)
    if not math.isfinite(k):
        raise ModelError(f"curvature_per_m must be finite, got {curvature_per_m!r}")
    return abs(k) * check_positive("z_ito_m", z_ito_m, "m")


@dataclass(frozen=True)
class Check:
    """One pass/fail line: value, allowed limit, margin = limit / value (inf if value is 0)."""

    name: str
    value: float
    limit: float
    unit: str
    margin: float
    passed: bool


def _check(name: str, value: float, limit: float, unit: str) -> Check:
    margin = math.inf if value == 0.0 else limit / value
    return Check(name, value, limit, unit, margin, value < limit)


@dataclass(frozen=True)
class DamageReport:
    """Damage and safety figures of one leaf + device + wind (SI units)."""

    d_m: float
    tau_u_pa: float
    breaking_force_n: float
    m_add_break_kg: float
    leaf_mass_kg: float
    safety_factor: float  # m_add / m_leaf
    device_mass_kg: float
    device_ratio: float  # m_add / m_device (paper: 3 g is "50 to 150 times less")
    wind_speed_m_s: float
    drag_force_n: float
    drag_equivalent_mass_kg: float
    shear_stress_pa: float  # from device weight + drag, added as magnitudes
    remaining_added_mass_kg: float  # what can still be hung on with this device and wind
    max_wind_speed_m_s: float  # wind that breaks the petiole with this device on it
    ito_strain: float | None
    checks: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def lines(self) -> list[str]:
        """Human-readable lines for a CLI."""
        out = [
            f"petiole d = {self.d_m * 1e3:.2f} mm, tau_U = {self.tau_u_pa / 1e6:.3f} MPa",
            f"breaking load V_U = {self.breaking_force_n:.4g} N "
            f"(m_add = {self.m_add_break_kg * 1e3:.1f} g)",
            f"safety factor m_add/m_leaf = {self.safety_factor:.1f} "
            f"(leaf {self.leaf_mass_kg * 1e3:.2f} g)",
            f"device {self.device_mass_kg * 1e3:.2f} g: m_add/m_device = {self.device_ratio:.1f}",
            f"wind {self.wind_speed_m_s:.2f} m/s: drag {self.drag_force_n:.4g} N "
            f"= {self.drag_equivalent_mass_kg * 1e3:.1f} g",
            f"shear stress (device + drag) = {self.shear_stress_pa / 1e3:.2f} kPa",
            f"remaining added mass = {self.remaining_added_mass_kg * 1e3:.1f} g, "
            f"max wind with device = {self.max_wind_speed_m_s:.1f} m/s",
        ]
        for c in self.checks:
            verdict = "PASS" if c.passed else "FAIL"
            out.append(
                f"{verdict} {c.name}: {c.value:.4g} {c.unit} < {c.limit:.4g} {c.unit} "
                f"(margin x{c.margin:.3g})"
            )
        return out


def damage_report(
    d_m: float,
    leaf_mass_kg: float,
    device_mass_kg: float,
    wind_speed_m_s: float,
    area_m2: float,
    ito_strain: ArrayLike | None = None,
    tau_u_pa: float = TAU_U_PA,
    rho_kg_m3: float = RHO_DRAG,
    cd: float = 1.0,
    g: float = G_PAPER,
    ito_ultimate_strain: float = ITO_ULTIMATE_STRAIN,
) -> DamageReport:
    """All damage checks for a natural petiole of diameter d carrying a device in wind.

    ito_strain: the ITO strain of a run (a number or a time series; its max |.| is used), or
    None to skip the electrode check. Device weight and drag are added as magnitudes
    (conservative: their vector sum is never larger).
    """
    m_leaf = check_positive("leaf_mass_kg", leaf_mass_kg, "kg")
    m_dev = _nonneg("device_mass_kg", device_mass_kg, "kg")
    g = check_positive("g", g, "m/s^2")
    ult = check_positive("ito_ultimate_strain", ito_ultimate_strain)
    v_u = breaking_shear_force_n(d_m, tau_u_pa)
    m_add = v_u / g
    f_drag = drag_force_n(wind_speed_m_s, area_m2, rho_kg_m3, cd)
    load = m_dev * g + f_drag
    tau = jourawski_shear_stress_pa(load, d_m)
    checks = [_check("petiole shear (device + drag)", tau, float(tau_u_pa), "Pa")]
    strain = None
    if ito_strain is not None:
        arr = np.asarray(ito_strain, dtype=float)
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ModelError(f"ito_strain must be finite numbers (non-empty), got {ito_strain!r}")
        strain = float(np.abs(arr).max())
        checks.append(_check("ITO strain", strain, ult, ""))
    return DamageReport(
        d_m=float(d_m),
        tau_u_pa=float(tau_u_pa),
        breaking_force_n=v_u,
        m_add_break_kg=m_add,
        leaf_mass_kg=m_leaf,
        safety_factor=m_add / m_leaf,
        device_ratio=math.inf if m_dev == 0.0 else m_add / m_dev,
        device_mass_kg=m_dev,
        wind_speed_m_s=float(wind_speed_m_s),
        drag_force_n=f_drag,
        drag_equivalent_mass_kg=f_drag / g,
        shear_stress_pa=tau,
        remaining_added_mass_kg=max(0.0, (v_u - load) / g),
        max_wind_speed_m_s=max_wind_speed_m_s(max(0.0, v_u - m_dev * g), area_m2, rho_kg_m3, cd),
        ito_strain=strain,
        checks=tuple(checks),
    )
