"""Beam cross-sections: axial (EA) and bending (EI) stiffness of rectangles, semicircles and
composite sections (layers or tissues acting as springs in parallel).

Coordinates: y is the section's height coordinate (y = 0 at the bottom face of a stack, at the
flat face of a semicircle, curved side towards +y). Bending happens about the horizontal axis
through the (modulus-weighted) neutral axis, plane sections remain plane, so all parts share one
curvature and their stiffnesses add: EA = sum E_i A_i, EI = sum E_i (I_i + A_i (y_i - y_n)^2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from leaf_sim.errors import ModelError


def check_positive(name: str, value: float, unit: str = "") -> float:
    """Return `value` as float if finite and > 0, else raise ModelError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number > 0 {unit}, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ModelError(f"{name} must be finite and > 0 {unit}".rstrip() + f", got {value!r}")
    return v


def check_finite(name: str, value: float, unit: str = "") -> float:
    """Return `value` as float if finite, else raise ModelError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a finite number {unit}, got {value!r}") from None
    if not math.isfinite(v):
        raise ModelError(f"{name} must be a finite number {unit}".rstrip() + f", got {value!r}")
    return v


@dataclass(frozen=True)
class Part:
    """One layer or tissue of a section.

    y_bottom_m / y_top_m bound the part in the section's y coordinate (used for the extreme-fibre
    distance, e.g. for the strain of a thin electrode); y_centroid_m is its own centroid and
    i_own_m4 its second moment about that centroid.
    """

    name: str
    e_pa: float
    area_m2: float
    i_own_m4: float
    y_centroid_m: float
    y_bottom_m: float
    y_top_m: float


@dataclass(frozen=True)
class Section:
    """A beam cross-section: its parts, neutral axis and stiffnesses."""

    parts: tuple[Part, ...]
    y_neutral_m: float
    ea_n: float
    ei_nm2: float

    def part(self, name: str) -> Part:
        """The part called `name`; ModelError listing the available names if absent."""
        for p in self.parts:
            if p.name == name:
                return p
        names = ", ".join(p.name for p in self.parts) or "none"
        raise ModelError(f"section has no layer named {name!r}; layers: {names}")

    def has_part(self, name: str) -> bool:
        return any(p.name == name for p in self.parts)

    def distance_from_neutral_axis_m(self, name: str) -> tuple[float, float]:
        """(centroid distance, extreme-fibre distance) of part `name` from the neutral axis, >= 0.

        The extreme fibre is the face of the part farthest from the neutral axis: the fibre with
        the largest bending strain |kappa * z| inside that part.
        """
        p = self.part(name)
        z_c = abs(p.y_centroid_m - self.y_neutral_m)
        z_far = max(abs(p.y_bottom_m - self.y_neutral_m), abs(p.y_top_m - self.y_neutral_m))
        return z_c, z_far

    def ei_share(self, name: str) -> float:
        """Fraction of the section's EI carried by part `name` (about the composite axis)."""
        p = self.part(name)
        d = p.y_centroid_m - self.y_neutral_m
        return p.e_pa * (p.i_own_m4 + p.area_m2 * d * d) / self.ei_nm2


def composite(parts: Sequence[Part]) -> Section:
    """Springs in parallel: EA = sum E_i A_i, EI = sum E_i I_i about the composite neutral axis."""
    parts = tuple(parts)
    if not parts:
        raise ModelError("composite section needs at least one part, got none")
    for p in parts:
        check_positive(f"part {p.name!r} e_pa", p.e_pa, "Pa")
        check_positive(f"part {p.name!r} area_m2", p.area_m2, "m^2")
        if not math.isfinite(p.i_own_m4) or p.i_own_m4 < 0.0:
            raise ModelError(f"part {p.name!r} i_own_m4 must be finite and >= 0, got {p.i_own_m4}")
    ea = sum(p.e_pa * p.area_m2 for p in parts)
    y_n = sum(p.e_pa * p.area_m2 * p.y_centroid_m for p in parts) / ea
    ei = sum(p.e_pa * (p.i_own_m4 + p.area_m2 * (p.y_centroid_m - y_n) ** 2) for p in parts)
    return Section(parts=parts, y_neutral_m=y_n, ea_n=ea, ei_nm2=ei)


def rectangle_part(
    name: str, width_m: float, thickness_m: float, e_pa: float, y_bottom_m: float = 0.0
) -> Part:
    """A rectangular part (width x thickness) whose bottom face is at y_bottom_m."""
    b = check_positive(f"{name} width_m", width_m, "m")
    t = check_positive(f"{name} thickness_m", thickness_m, "m")
    e = check_positive(f"{name} e_pa", e_pa, "Pa")
    y0 = check_finite(f"{name} y_bottom_m", y_bottom_m, "m")
    return Part(
        name=name,
        e_pa=e,
        area_m2=b * t,
        i_own_m4=b * t**3 / 12.0,
        y_centroid_m=y0 + t / 2.0,
        y_bottom_m=y0,
        y_top_m=y0 + t,
    )


def rectangle(width_m: float, thickness_m: float, e_pa: float, name: str = "bulk") -> Section:
    """Homogeneous rectangle: EA = E b t, EI = E b t^3 / 12."""
    return composite([rectangle_part(name, width_m, thickness_m, e_pa)])


@dataclass(frozen=True)
class SemicircleGeometry:
    """Geometry of a semicircle of diameter d (flat face at y = 0)."""

    d_m: float
    area_m2: float  # pi d^2 / 8
    y_g_m: float  # centroid from the flat face, 2 d / (3 pi)
    i_centroid_m4: float  # pi d^4 / 128 - A y_G^2 (Steiner)
    width_at_centroid_m: float  # 2 sqrt(d^2/4 - y_G^2)


def semicircle_geometry(d_m: float) -> SemicircleGeometry:
    """Area, centroid, centroidal second moment and width at the centroid of a semicircle."""
    d = check_positive("d_m", d_m, "m")
    area = math.pi * d * d / 8.0
    y_g = 2.0 * d / (3.0 * math.pi)
    i_c = math.pi * d**4 / 128.0 - area * y_g * y_g
    w = 2.0 * math.sqrt(d * d / 4.0 - y_g * y_g)
    return SemicircleGeometry(
        d_m=d, area_m2=area, y_g_m=y_g, i_centroid_m4=i_c, width_at_centroid_m=w
    )


def semicircle(d_m: float, e_pa: float, name: str = "petiole") -> Section:
    """Homogeneous semicircle of diameter d bending about its centroidal axis (parallel to the
    flat face): EA = E pi d^2/8, EI = E (pi d^4/128 - A y_G^2)."""
    g = semicircle_geometry(d_m)
    e = check_positive("e_pa", e_pa, "Pa")
    return composite(
        [
            Part(
                name=name,
                e_pa=e,
                area_m2=g.area_m2,
                i_own_m4=g.i_centroid_m4,
                y_centroid_m=g.y_g_m,
                y_bottom_m=0.0,
                y_top_m=g.d_m / 2.0,
            )
        ]
    )


@dataclass(frozen=True)
class LayerSpec:
    """One layer of a laminate, listed bottom to top: name, thickness [m], modulus [Pa]."""

    name: str
    thickness_m: float
    e_pa: float


def layered(width_m: float, layers: Sequence[LayerSpec]) -> Section:
    """A laminate of equal-width layers stacked bottom to top (perfect bonding)."""
    layers = tuple(layers)
    if not layers:
        raise ModelError("layered section needs at least one layer, got none")
    parts = []
    y = 0.0
    for lay in layers:
        if not isinstance(lay, LayerSpec):
            raise ModelError(f"layers must be LayerSpec(name, thickness_m, e_pa), got {lay!r}")
        p = rectangle_part(lay.name, width_m, lay.thickness_m, lay.e_pa, y_bottom_m=y)
        parts.append(p)
        y = p.y_top_m
    names = [lay.name for lay in layers]
    if len(set(names)) != len(names):
        raise ModelError(f"layer names must be unique, got {names}")
    return composite(parts)


def artificial_leaf_layers(
    e_pet_pa: float = 4.5e9,
    pet_m: float = 200e-6,
    ito_m: float = 100e-9,
    e_ito_pa: float = 100e9,
    silicone_m: float = 500e-6,
    e_silicone_pa: float = 3.6e6,
) -> tuple[LayerSpec, ...]:
    """The paper's laminate, bottom to top: PET / ITO / silicone (Shore A 60).

    Sources: thicknesses and ITO modulus from the paper; silicone E = 3.6 MPa inferred from
    Shore A 60 by Gent's relation (model_notes section 6).
    """
    return (
        LayerSpec("PET", pet_m, e_pet_pa),
        LayerSpec("ITO", ito_m, e_ito_pa),
        LayerSpec("silicone", silicone_m, e_silicone_pa),
    )
