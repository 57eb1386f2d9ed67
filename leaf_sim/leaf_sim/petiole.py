"""Petiole builders and the NMSA analysis that turns a petiole into the lumped leaf of Eq. 1.

The lamina is a stiff link P -> C of length l aligned with the apex tangent; its weight -m g at C
is ramped by a load factor lambda (lambda = 1: gravity equilibrium; lambda < 0: lifting loads,
as wind and contact push the leaf up). For every lambda the chord angle phi = angle(O -> P) and
the apex rotation theta_E are recorded, which gives theta_E(phi) over the whole motion, the
secant stiffness Kt = m g l cos(theta_E_eq) / |phi_eq - phi0| (model_notes section 5) and the
bending curvature (and ITO strain) along the petiole.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from leaf_sim.beam import add_link, build_beam, solve_static
from leaf_sim.errors import ModelError
from leaf_sim.sections import (
    LayerSpec,
    Section,
    check_finite,
    check_positive,
    layered,
    rectangle,
    semicircle,
)

ITO_LAYER = "ITO"


@dataclass(frozen=True)
class PetioleGeometry:
    """A discretised petiole: node coordinates from the base O (node 0, clamped) to the apex P
    (last node), one section per element, and the apex tangent angle theta_E0 of the unloaded
    axis (the direction of the lamina)."""

    name: str
    node_xy: np.ndarray
    sections: tuple[Section, ...]
    theta_e0_rad: float

    @property
    def phi0_rad(self) -> float:
        """Chord angle O -> P of the unloaded petiole."""
        p = self.node_xy[-1] - self.node_xy[0]
        return math.atan2(p[1], p[0])

    @property
    def chord_m(self) -> float:
        return float(np.hypot(*(self.node_xy[-1] - self.node_xy[0])))

    @property
    def arc_length_m(self) -> float:
        return float(np.hypot(*np.diff(self.node_xy, axis=0).T).sum())

    @property
    def has_ito(self) -> bool:
        return all(s.has_part(ITO_LAYER) for s in self.sections)


def artificial_petiole(
    e_pa: float = 4.5e9,
    length_m: float = 0.010,
    thickness_m: float = 2e-4,
    widths_m: Sequence[float] = (4e-3, 4e-3, 4e-3, 4e-3, 6e-3, 8e-3),
    layers: Sequence[LayerSpec] | None = None,
) -> PetioleGeometry:
    """The paper's artificial petiole: straight, horizontal, one equal element per width.

    layers=None: PET only (the paper's model), modulus e_pa, thickness thickness_m. With layers
    (e.g. sections.artificial_leaf_layers()) every element is that laminate at its width; all
    layers then count in EA/EI, and e_pa/thickness_m are not used.
    """
    length = check_positive("length_m", length_m, "m")
    widths = tuple(widths_m)
    if not widths:
        raise ModelError("widths_m must list at least one element width, got none")
    for k, w in enumerate(widths):
        check_positive(f"widths_m[{k}]", w, "m")
    if layers is None:
        e = check_positive("e_pa", e_pa, "Pa")
        t = check_positive("thickness_m", thickness_m, "m")
        sections = tuple(rectangle(w, t, e, name="PET") for w in widths)
    else:
        sections = tuple(layered(w, layers) for w in widths)
    x = np.linspace(0.0, length, len(widths) + 1)
    xy = np.column_stack([x, np.zeros_like(x)])
    return PetioleGeometry("artificial", xy, sections, 0.0)


ORIENTATIONS = ("vertical_to_horizontal", "symmetric")


def natural_petiole(
    d_m: float = 3.0e-3,
    e_pa: float = 20e6,
    chord_m: float = 0.005,
    orientation: str = "vertical_to_horizontal",
    n_elements: int = 20,
) -> PetioleGeometry:
    """N. oleander petiole: a 90 deg circular arc (chord O -> P = chord_m, radius chord/sqrt 2),
    semicircular section of diameter d (flat face up).

    orientation (model_notes section 8, the true one is not known):
      'vertical_to_horizontal': leaves the stem vertically, ends horizontal (theta_E0 = 0,
        phi0 = 45 deg);
      'symmetric': symmetric about a horizontal chord (theta_E0 = -45 deg, phi0 = 0).
    """
    chord = check_positive("chord_m", chord_m, "m")
    if orientation not in ORIENTATIONS:
        raise ModelError(f"orientation must be one of {ORIENTATIONS}, got {orientation!r}")
    if not isinstance(n_elements, int | np.integer) or n_elements < 2:
        raise ModelError(f"n_elements must be an integer >= 2, got {n_elements!r}")
    section = semicircle(d_m, e_pa)
    radius = chord / math.sqrt(2.0)
    theta_e0 = 0.0 if orientation == "vertical_to_horizontal" else -math.pi / 4.0
    # tangent angle runs from theta_E0 + 90 deg at O to theta_E0 at P (the arc turns clockwise)
    tangent = np.linspace(theta_e0 + math.pi / 2.0, theta_e0, n_elements + 1)
    centre_dir = tangent - math.pi / 2.0  # centre lies to the right of the tangent
    pts = -radius * np.column_stack([np.cos(centre_dir), np.sin(centre_dir)])
    xy = pts - pts[0]
    return PetioleGeometry("natural", xy, (section,) * n_elements, theta_e0)


class _Smooth1D:
    """Cubic spline through (x, y) with linear extrapolation (value and slope of the ends)."""

    def __init__(self, x: np.ndarray, y: np.ndarray):
        self._s = CubicSpline(x, y)
        self._ds = self._s.derivative()
        self._x0, self._x1 = float(x[0]), float(x[-1])
        self._y0, self._y1 = float(y[0]), float(y[-1])
        self._d0, self._d1 = float(self._ds(self._x0)), float(self._ds(self._x1))

    def value(self, x):
        x = np.asarray(x, dtype=float)
        out = np.where(
            x < self._x0,
            self._y0 + self._d0 * (x - self._x0),
            np.where(
                x > self._x1,
                self._y1 + self._d1 * (x - self._x1),
                self._s(np.clip(x, self._x0, self._x1)),
            ),
        )
        return out if out.ndim else float(out)

    def slope(self, x):
        x = np.asarray(x, dtype=float)
        out = np.where(
            x < self._x0,
            self._d0,
            np.where(x > self._x1, self._d1, self._ds(np.clip(x, self._x0, self._x1))),
        )
        return out if out.ndim else float(out)


def _linear(x_tab: np.ndarray, y_tab: np.ndarray, x):
    """Piecewise-linear interpolation with linear extrapolation from the end segments."""
    x = np.asarray(x, dtype=float)
    y = np.interp(x, x_tab, y_tab)
    lo = (y_tab[1] - y_tab[0]) / (x_tab[1] - x_tab[0])
    hi = (y_tab[-1] - y_tab[-2]) / (x_tab[-1] - x_tab[-2])
    y = np.where(x < x_tab[0], y_tab[0] + lo * (x - x_tab[0]), y)
    y = np.where(x > x_tab[-1], y_tab[-1] + hi * (x - x_tab[-1]), y)
    return y if y.ndim else float(y)


@dataclass(frozen=True)
class PetioleResponse:
    """What the lumped dynamics needs from the NMSA of one petiole + lamina (SI units, rad)."""

    kt_nm_per_rad: float
    phi0_rad: float
    theta_e0_rad: float
    phi_eq_rad: float
    theta_e_eq_rad: float
    phi_table_rad: np.ndarray  # ascending
    theta_e_table_rad: np.ndarray
    load_factor_table: np.ndarray  # lambda of each row
    theta_e_poly: tuple[float, float, float, float]  # theta_E ~ sum c_k (phi - phi0)^k
    fit_max_error_rad: float
    max_curvature_table_per_m: np.ndarray
    curvature_at_equilibrium_per_m: np.ndarray  # both ends of every element, base to apex
    s_at_equilibrium_m: np.ndarray  # arc length of those points (undeformed)
    ito_strain_table: np.ndarray | None = None  # max |kappa z_ITO| per row, None without ITO
    _theta: _Smooth1D = field(default=None, repr=False, compare=False)

    def theta_e(self, phi: ArrayLike) -> float | np.ndarray:
        """theta_E(phi), cubic spline over the table, linear extrapolation outside."""
        return self._theta.value(phi)

    def dtheta_e_dphi(self, phi: ArrayLike) -> float | np.ndarray:
        """d theta_E / d phi of the same spline."""
        return self._theta.slope(phi)

    def max_curvature(self, phi: ArrayLike) -> float | np.ndarray:
        """Max |kappa| along the petiole [1/m] at chord angle phi (piecewise linear in phi)."""
        return _linear(self.phi_table_rad, self.max_curvature_table_per_m, phi)

    def ito_strain(self, phi: ArrayLike) -> float | np.ndarray:
        """Max |strain| in the ITO layer (kappa * extreme-fibre distance from the neutral axis)."""
        if self.ito_strain_table is None:
            raise ModelError(
                f"ito_strain needs a petiole section with a layer named "
                f"{ITO_LAYER!r}; build it with artificial_petiole(layers="
                f"artificial_leaf_layers())"
            )
        return _linear(self.phi_table_rad, self.ito_strain_table, phi)


def analyse_petiole(
    geometry: PetioleGeometry,
    mass_kg: float,
    lever_m: float,
    g: float = 9.806,
    load_range: tuple[float, float] = (-3.0, 3.0),
    n_steps: int = 61,
) -> PetioleResponse:
    """NMSA of a petiole carrying a rigid lamina (mass at distance lever_m from the apex).

    load_range: lambda span of the table (must contain 0 and 1); n_steps rows evenly spaced, plus
    lambda = 0 and 1 exactly. ModelError if the solver does not converge or phi is not monotonic.
    """
    if not isinstance(geometry, PetioleGeometry):
        raise ModelError(f"geometry must be a PetioleGeometry, got {type(geometry).__name__}")
    m = check_positive("mass_kg", mass_kg, "kg")
    lever = check_positive("lever_m", lever_m, "m")
    g = check_positive("g", g, "m/s^2")
    lo, hi = (
        check_finite("load_range[0]", load_range[0]),
        check_finite("load_range[1]", load_range[1]),
    )
    if not (lo <= 0.0 and hi >= 1.0):
        raise ModelError(
            f"load_range must satisfy load_range[0] <= 0 and load_range[1] >= 1 "
            f"(unloaded state and gravity equilibrium), got {load_range}"
        )
    if not isinstance(n_steps, int | np.integer) or n_steps < 5:
        raise ModelError(f"n_steps must be an integer >= 5, got {n_steps!r}")

    xy = geometry.node_xy
    beam = build_beam(
        xy, [s.ea_n for s in geometry.sections], [s.ei_nm2 for s in geometry.sections]
    )
    n_pet = beam.n_elements
    apex = xy.shape[0] - 1
    model, c_node = add_link(beam, apex, lever, geometry.theta_e0_rad)
    loads = np.zeros((model.n_nodes, 3))
    loads[c_node, 1] = -m * g

    grid = np.unique(np.concatenate([np.linspace(lo, hi, n_steps), [0.0, 1.0]]))
    up = grid[grid >= 0.0]
    down = grid[grid <= 0.0][::-1]
    # small increments help Newton through the strongly bent states; bisection does the rest
    rows = []
    for branch in (up, down):
        res = solve_static(model, loads, branch, max_increment=0.25)
        if not res.converged:
            raise ModelError(
                f"petiole analysis ({geometry.name}, m={m} kg, l={lever} m): {res.message}"
            )
        rows.extend(res.states)

    z_ito = None
    if geometry.has_ito:
        z_ito = np.array([s.distance_from_neutral_axis_m(ITO_LAYER)[1] for s in geometry.sections])
    table: dict[float, tuple] = {}
    for st in rows:
        p = st.node_xy[apex] - st.node_xy[0]
        phi = math.atan2(p[1], p[0])
        theta = geometry.theta_e0_rad + st.rotation_rad[apex]
        kap = st.curvature_per_m[:n_pet]
        ito = None if z_ito is None else float((np.abs(kap) * z_ito[:, None]).max())
        table[st.load_factor] = (phi, theta, float(np.abs(kap).max()), ito, kap)

    lam = np.array(sorted(table))
    phi = np.array([table[x][0] for x in lam])
    order = np.argsort(phi)
    if np.any(np.diff(phi[order]) <= 0.0) or not (
        np.all(np.diff(phi) < 0) or np.all(np.diff(phi) > 0)
    ):
        raise ModelError(
            "phi(lambda) is not strictly monotonic over load_range "
            f"{load_range}: the table cannot be inverted to theta_E(phi); "
            "narrow load_range"
        )
    lam, phi = lam[order], phi[order]
    theta = np.array([table[x][1] for x in lam])
    kmax = np.array([table[x][2] for x in lam])
    ito_tab = None if z_ito is None else np.array([table[x][3] for x in lam])

    phi0, theta0 = table[0.0][0], table[0.0][1]
    phi_eq, theta_eq = table[1.0][0], table[1.0][1]
    if phi_eq == phi0:
        raise ModelError("the load did not move the petiole (phi_eq == phi0); check E and mass")
    kt = m * g * lever * math.cos(theta_eq) / abs(phi_eq - phi0)

    coeffs = np.polynomial.polynomial.polyfit(phi - phi0, theta, 3)
    fit_err = float(np.abs(np.polynomial.polynomial.polyval(phi - phi0, coeffs) - theta).max())

    # the response is shared by the dynamics; read-only arrays keep it truly frozen
    for arr in (phi, theta, lam, kmax, ito_tab):
        if arr is not None:
            arr.setflags(write=False)
    s_nodes = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    s_eq = np.column_stack([s_nodes[:-1], s_nodes[1:]]).reshape(-1)
    kappa_eq = np.array(table[1.0][4]).reshape(-1)
    kappa_eq.setflags(write=False)
    s_eq.setflags(write=False)
    return PetioleResponse(
        kt_nm_per_rad=kt,
        phi0_rad=phi0,
        theta_e0_rad=theta0,
        phi_eq_rad=phi_eq,
        theta_e_eq_rad=theta_eq,
        phi_table_rad=phi,
        theta_e_table_rad=theta,
        load_factor_table=lam,
        theta_e_poly=tuple(float(c) for c in coeffs),
        fit_max_error_rad=fit_err,
        max_curvature_table_per_m=kmax,
        curvature_at_equilibrium_per_m=kappa_eq,
        s_at_equilibrium_m=s_eq,
        ito_strain_table=ito_tab,
        _theta=_Smooth1D(phi, theta),
    )


def effective_frequency_hz(
    response: PetioleResponse, mass_kg: float, lever_m: float, g: float = 9.806
) -> float:
    """Linearised frequency of Eq. 1 about equilibrium (model_notes section 8):
    K_eff = Kt + m g l |sin theta_E_eq| dtheta_E/dphi(phi_eq), Jt = m l^2."""
    m = check_positive("mass_kg", mass_kg, "kg")
    lever = check_positive("lever_m", lever_m, "m")
    g = check_positive("g", g, "m/s^2")
    k_eff = response.kt_nm_per_rad + m * g * lever * abs(
        math.sin(response.theta_e_eq_rad)
    ) * float(response.dtheta_e_dphi(response.phi_eq_rad))
    return math.sqrt(k_eff / (m * lever * lever)) / (2.0 * math.pi)
