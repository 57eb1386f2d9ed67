"""The lamina as a beam: bending stiffness from a layer stack, mass distribution, and its
pseudo-rigid-body discretisation for the flexible model (leaf_sim.flexible).

Layer stack (composite beam, perfect bonding): the neutral axis z_na = sum(E_i A_i z_i) /
sum(E_i A_i); EI = sum E_i (b h_i^3 / 12 + b h_i (z_i - z_na)^2).

Mass: a uniform laminate over the blade's width profile w(x): a rectangle of length
L - tip_length and a triangular tip (the artificial blade's 10 mm point, paper), so the
mass per length is mu(x) = m w(x) / A_blade with the leaf's total mass m (Eq. 1's m: the whole
lamina mass).

Discretisation (a Hencky-type bar chain): the clamped-free blade of length L is cut into
n elements of length e = L/n; each element's bending is lumped into one hinge at its middle,
of stiffness EI/e. That gives n hinges at x_j = (j - 1/2) e and n + 1 rigid pieces (the first
and the last half an element long). The tip deflection under a tip load is the midpoint rule
of the beam's integral: PL^3/EI x (1/3 - 1/(12 n^2)), 6 % low at n = 2, 0.9 % at n = 3.
Each piece carries the exact mass, centroid and moment of inertia of its part of the blade,
so the rigid-body inertia about P is the continuous one, J_P = int mu x^2 dx, for any n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from leaf_sim.errors import ModelError

# clamped-free Euler-Bernoulli beam: (beta_k L) for the first modes
BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613)
MIN_SEGMENTS = 2
MAX_SEGMENTS = 12


@dataclass(frozen=True)
class Layer:
    name: str
    thickness_m: float
    e_pa: float
    density_kg_m3: float


def laminate_ei(layers: list[Layer], width_m: float) -> tuple[float, float]:
    """(EI [N m^2], neutral-axis height above the bottom [m]) of a bonded stack, bottom first."""
    if not layers:
        raise ModelError("lamina.layers is empty; give at least one layer or lamina.ei_nm2")
    z, ea, eaz = 0.0, 0.0, 0.0
    mids = []
    for ly in layers:
        if not (ly.thickness_m > 0 and ly.e_pa > 0):
            raise ModelError(f"lamina layer {ly.name!r}: thickness and E must be > 0")
        mid = z + 0.5 * ly.thickness_m
        mids.append(mid)
        ea += ly.e_pa * width_m * ly.thickness_m
        eaz += ly.e_pa * width_m * ly.thickness_m * mid
        z += ly.thickness_m
    zna = eaz / ea
    ei = sum(
        ly.e_pa * (width_m * ly.thickness_m**3 / 12.0 + width_m * ly.thickness_m * (m - zna) ** 2)
        for ly, m in zip(layers, mids)
    )
    return ei, zna


def areal_density(layers: list[Layer]) -> float:
    return sum(ly.thickness_m * ly.density_kg_m3 for ly in layers)


@lru_cache(maxsize=1)
def _gauss() -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class Blade:
    """A lamina of length L, width b, triangular tip of length tip_length, total mass m."""

    length_m: float
    width_m: float
    tip_length_m: float
    mass_kg: float
    ei_nm2: float

    def width_at(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        taper = self.length_m - self.tip_length_m
        w = np.full_like(x, self.width_m)
        if self.tip_length_m > 0:
            w = np.where(x > taper, self.width_m * (self.length_m - x) / self.tip_length_m, w)
        return np.clip(w, 0.0, self.width_m)

    @property
    def area_m2(self) -> float:
        return self.width_m * (self.length_m - 0.5 * self.tip_length_m)

    def _moments(self, a: float, b: float) -> tuple[float, float, float]:
        """(mass, first, second moment about P) of the blade part a <= x <= b: Gauss-Legendre on
        each side of the taper start (the width is linear on each, so this is exact)."""
        xg, wg = _gauss()
        cuts = [a, b]
        taper = self.length_m - self.tip_length_m
        if a < taper < b:
            cuts = [a, taper, b]
        m = s1 = s2 = 0.0
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            x = 0.5 * (hi - lo) * xg + 0.5 * (lo + hi)
            w = 0.5 * (hi - lo) * wg
            mu = self.mass_kg * self.width_at(x) / self.area_m2
            m += float(np.sum(w * mu))
            s1 += float(np.sum(w * mu * x))
            s2 += float(np.sum(w * mu * x * x))
        return m, s1, s2

    def centroid_m(self) -> float:
        m, s1, _ = self._moments(0.0, self.length_m)
        return s1 / m

    def inertia_about_base(self) -> float:
        """J_P = int mu x^2 dx (rigid lamina, distributed mass)."""
        return self._moments(0.0, self.length_m)[2]

    def first_mode_hz(self) -> float:
        """Clamped-free uniform-beam estimate with the mean mass per length (docs/model.md)."""
        mu = self.mass_kg / self.length_m
        return BETA_L[0] ** 2 / (2 * math.pi) * math.sqrt(self.ei_nm2 / (mu * self.length_m**4))


@dataclass(frozen=True)
class Chain:
    """The pseudo-rigid-body chain: n + 1 pieces, n hinges (piece j-1 | piece j at hinge j)."""

    seg_len: np.ndarray  # (n+1,) length of each piece (joint to joint; last ends at the tip)
    start_m: np.ndarray  # (n+1,) arc position of each piece's proximal end
    mass: np.ndarray  # (n+1,)
    com: np.ndarray  # (n+1,) centroid distance from the piece's proximal end
    inertia: np.ndarray  # (n+1,) about the piece's own centroid
    area: np.ndarray  # (n+1,) blade area of the piece (strip theory)
    k_hinge: np.ndarray  # (n,) EI / e
    c_hinge: np.ndarray  # (n,) 2 zeta sqrt(k J_out), J_out: the pieces beyond, about the hinge
    width_nodes: np.ndarray  # (n+2,) blade width at the piece ends and the tip


def discretise(blade: Blade, n: int, damping_ratio: float) -> Chain:
    """The chain of n elements (n hinges). Hinge damping c_j = 2 zeta sqrt(k_j J_j), J_j the
    inertia of the pieces beyond hinge j about it: each hinge's local mode gets about zeta
    (a stiffness-proportional damping would over-damp the upper chain modes into fast real
    eigenvalues that an explicit integrator must resolve)."""
    if not (isinstance(n, (int, np.integer)) and MIN_SEGMENTS <= n <= MAX_SEGMENTS):
        raise ModelError(
            f"lamina_segments = {n!r}; allowed integers {MIN_SEGMENTS}..{MAX_SEGMENTS}"
        )
    L = blade.length_m
    e = L / n
    edges = np.concatenate(([0.0], (np.arange(n) + 0.5) * e, [L]))
    seg = np.diff(edges)
    mass, com, inertia, area = (np.empty(n + 1) for _ in range(4))
    for k in range(n + 1):
        a, b = edges[k], edges[k + 1]
        m, s1, s2 = blade._moments(a, b)
        xc = s1 / m if m > 0 else 0.5 * (a + b)
        mass[k], com[k] = m, xc - a
        inertia[k] = max(s2 - m * xc * xc, 0.0)
        area[k] = m / blade.mass_kg * blade.area_m2
    k_h = np.full(n, blade.ei_nm2 / e)
    j_out = np.empty(n)
    for j in range(1, n + 1):  # hinge j sits at edges[j]
        _, s1, s2 = blade._moments(edges[j], L)
        m_out = blade._moments(edges[j], L)[0]
        j_out[j - 1] = s2 - 2 * edges[j] * s1 + edges[j] ** 2 * m_out
    c_h = 2.0 * damping_ratio * np.sqrt(k_h * j_out)
    return Chain(seg, edges[:-1].copy(), mass, com, inertia, area, k_h, c_h, blade.width_at(edges))


def layers_from_dict(items: list) -> list[Layer]:
    out = []
    for i, d in enumerate(items):
        try:
            out.append(
                Layer(
                    str(d.get("name", f"layer{i}")),
                    float(d["thickness_m"]),
                    float(d["e_pa"]),
                    float(d["density_kg_m3"]),
                )
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(
                f"lamina.layers[{i}] = {d!r}: need thickness_m, e_pa, density_kg_m3 ({exc})"
            ) from None
    return out


def lamina_ei(leaf) -> float:
    """EI of a LeafParams' lamina: lamina.ei_nm2 if given, else from lamina.layers."""
    lam = leaf.lamina
    if lam.get("ei_nm2") is not None:
        return float(lam["ei_nm2"])
    if lam.get("layers"):
        return laminate_ei(layers_from_dict(lam["layers"]), float(lam["width_m"]))[0]
    raise ModelError(
        f"{leaf.name}: lamina.ei_nm2 or lamina.layers is needed for the flexible "
        "model (leaf YAML, section lamina)"
    )


def blade(leaf) -> Blade:
    """The Blade of a LeafParams (lamina length, lamina.width_m, lamina.tip_length_m, mass)."""
    lam = leaf.lamina
    width = float(lam.get("width_m", leaf.area_m2 / leaf.lamina_length_m))
    return Blade(
        leaf.lamina_length_m,
        width,
        float(lam.get("tip_length_m", 0.0)),
        leaf.mass_kg,
        lamina_ei(leaf),
    )


def distributed_inertia_kgm2(leaf) -> float:
    """J_P = int mu x^2 dx of the leaf's blade (lamina length, width, tip, mass); no EI needed."""
    lam = leaf.lamina
    width = float(lam.get("width_m", leaf.area_m2 / leaf.lamina_length_m))
    b = Blade(
        leaf.lamina_length_m, width, float(lam.get("tip_length_m", 0.0)), leaf.mass_kg, math.nan
    )
    return b.inertia_about_base()


def with_distributed_inertia(leaf):
    """The leaf with Jt = J_P of its blade's mass distribution instead of Eq. 1's m l^2."""
    import dataclasses

    return dataclasses.replace(leaf, inertia_kgm2=distributed_inertia_kgm2(leaf))
