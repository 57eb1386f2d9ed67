"""Planar corotational beam solver for large deflections (Crisfield 1991 vol. 1 ch. 7, Battini).

Each element carries a small-strain Euler-Bernoulli beam in a frame that follows its chord, so
rigid rotations of any size are exact and only the local deformations (axial stretch, the two end
rotations relative to the chord) are assumed small. Dead nodal loads are ramped by a load factor
lambda; every increment is solved by Newton iterations on the consistent tangent; an increment
that does not converge is bisected, and a failure below the minimum increment is reported as a
status with a message (the states reached so far are kept).

Written here rather than taken from a library because no FE package is in the pinned set and the
formulation is ~100 lines (model_notes section 5).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from leaf_sim.errors import ModelError
from leaf_sim.sections import check_positive


@dataclass(frozen=True)
class BeamModel:
    """Nodes (initial coordinates), 2-node elements with EA and EI, and the fixed dofs.

    dof numbering: node k has (ux, uy, theta) = dofs (3k, 3k+1, 3k+2).
    """

    node_xy: np.ndarray
    elements: np.ndarray
    ea_n: np.ndarray
    ei_nm2: np.ndarray
    fixed_dofs: tuple[int, ...]

    @property
    def n_nodes(self) -> int:
        return int(self.node_xy.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.elements.shape[0])

    @property
    def element_lengths_m(self) -> np.ndarray:
        d = self.node_xy[self.elements[:, 1]] - self.node_xy[self.elements[:, 0]]
        return np.hypot(d[:, 0], d[:, 1])


def build_beam(
    node_xy: np.ndarray | Sequence[Sequence[float]],
    ea_n: Sequence[float],
    ei_nm2: Sequence[float],
    elements: np.ndarray | None = None,
    fixed_nodes: Sequence[int] = (0,),
) -> BeamModel:
    """A beam model; elements default to the chain 0-1, 1-2, ...; fixed nodes are clamped."""
    xy = np.asarray(node_xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 2:
        raise ModelError(f"node_xy must have shape (n>=2, 2), got {xy.shape}")
    if not np.all(np.isfinite(xy)):
        raise ModelError("node_xy must be finite")
    n = xy.shape[0]
    el = (
        np.column_stack([np.arange(n - 1), np.arange(1, n)])
        if elements is None
        else np.asarray(elements, dtype=int)
    )
    if el.ndim != 2 or el.shape[1] != 2 or np.any(el < 0) or np.any(el >= n):
        raise ModelError(f"elements must be pairs of node indices in [0, {n - 1}]")
    ea = np.asarray(ea_n, dtype=float).reshape(-1)
    ei = np.asarray(ei_nm2, dtype=float).reshape(-1)
    if ea.size != el.shape[0] or ei.size != el.shape[0]:
        raise ModelError(
            f"need one EA and one EI per element ({el.shape[0]}), got {ea.size} and {ei.size}"
        )
    for k in range(el.shape[0]):
        check_positive(f"ea_n[{k}]", ea[k], "N")
        check_positive(f"ei_nm2[{k}]", ei[k], "N m^2")
    lengths = np.hypot(*(xy[el[:, 1]] - xy[el[:, 0]]).T)
    if np.any(lengths <= 0.0):
        raise ModelError(f"element {int(np.argmin(lengths))} has zero length")
    fixed = []
    for node in fixed_nodes:
        if not 0 <= int(node) < n:
            raise ModelError(f"fixed node {node} out of range [0, {n - 1}]")
        fixed += [3 * int(node), 3 * int(node) + 1, 3 * int(node) + 2]
    if not fixed:
        raise ModelError("at least one node must be fixed (the beam would be a mechanism)")
    return BeamModel(xy, el, ea, ei, tuple(sorted(set(fixed))))


def add_link(
    model: BeamModel,
    from_node: int,
    length_m: float,
    angle_rad: float,
    stiffness_factor: float = 1e6,
) -> tuple[BeamModel, int]:
    """Append a stiff link element from `from_node` of `length_m` at `angle_rad` (from +x).

    Its EI is `stiffness_factor` times the largest EI of the model, so its bending is ~1e-6 of
    the beam's (a penalty form of a rigid body). Its EA is that of a solid bar of depth l/10
    with this EI (12 EI / (l/10)^2), at least the largest EA of the model: scaling EA by the
    same factor would make the axial term dominate the tangent (condition number ~1e15) and
    Newton would stall at round-off, while the link's stretch (< 1e-9 of l here) is irrelevant.
    Returns (new model, index of the far node).
    """
    length = check_positive("length_m", length_m, "m")
    factor = check_positive("stiffness_factor", stiffness_factor)
    end = model.node_xy[from_node] + length * np.array([math.cos(angle_rad), math.sin(angle_rad)])
    xy = np.vstack([model.node_xy, end])
    el = np.vstack([model.elements, [from_node, xy.shape[0] - 1]])
    ei_link = factor * model.ei_nm2.max()
    ea_link = max(model.ea_n.max(), 1200.0 * ei_link / length**2)
    new = BeamModel(
        xy, el, np.append(model.ea_n, ea_link), np.append(model.ei_nm2, ei_link), model.fixed_dofs
    )
    return new, xy.shape[0] - 1


def _elements(model: BeamModel, u: np.ndarray, need_k: bool = True):
    """All elements at once (vectorised over elements; the same formulas per element):
    local forces (N, M1, M2), current lengths, element force vectors (m, 6) and tangents
    (m, 6, 6) in global axes, and the global dof indices (m, 6)."""
    i, j = model.elements[:, 0], model.elements[:, 1]
    d0 = model.node_xy[j] - model.node_xy[i]
    uu = u.reshape(-1, 3)
    du = uu[j, :2] - uu[i, :2]
    d = d0 + du
    l0 = np.hypot(d0[:, 0], d0[:, 1])
    ln = np.hypot(d[:, 0], d[:, 1])
    c, s = d[:, 0] / ln, d[:, 1] / ln
    c0, s0 = d0[:, 0] / l0, d0[:, 1] / l0
    alpha = np.arctan2(c0 * s - s0 * c, c0 * c + s0 * s)  # rigid rotation of the chord
    # wrap so that the local rotations stay small even after whole turns of the nodes
    th1 = np.angle(np.exp(1j * (uu[i, 2] - alpha)))
    th2 = np.angle(np.exp(1j * (uu[j, 2] - alpha)))
    # (ln^2 - l0^2)/(ln + l0) avoids cancellation for the tiny axial strains of slender beams
    ul = (2.0 * np.einsum("ek,ek->e", d0, du) + np.einsum("ek,ek->e", du, du)) / (ln + l0)
    ea, ei = model.ea_n, model.ei_nm2
    n_ax = ea * ul / l0
    m1 = ei / l0 * (4.0 * th1 + 2.0 * th2)
    m2 = ei / l0 * (2.0 * th1 + 4.0 * th2)
    zero = np.zeros_like(c)
    r = np.stack([-c, -s, zero, c, s, zero], axis=1)
    z = np.stack([s, -c, zero, -s, c, zero], axis=1)
    b = np.empty((c.size, 3, 6))
    b[:, 0] = r
    b[:, 1] = -z / ln[:, None]
    b[:, 1, 2] += 1.0
    b[:, 2] = -z / ln[:, None]
    b[:, 2, 5] += 1.0
    f = np.einsum("eak,ea->ek", b, np.stack([n_ax, m1, m2], axis=1))
    kt = None
    if need_k:
        dmat = np.zeros((c.size, 3, 3))
        dmat[:, 0, 0] = ea / l0
        dmat[:, 1, 1] = dmat[:, 2, 2] = 4.0 * ei / l0
        dmat[:, 1, 2] = dmat[:, 2, 1] = 2.0 * ei / l0
        rz = np.einsum("ek,el->ekl", r, z)
        kt = (
            np.einsum("eak,eab,ebl->ekl", b, dmat, b)
            + (n_ax / ln)[:, None, None] * np.einsum("ek,el->ekl", z, z)
            + ((m1 + m2) / ln**2)[:, None, None] * (rz + rz.transpose(0, 2, 1))
        )
    dofs = np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2], axis=1)
    return (n_ax, m1, m2), ln, f, kt, dofs


def internal_forces(
    model: BeamModel, u: np.ndarray, need_k: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Global internal force vector and tangent stiffness at displacement u."""
    ndof = 3 * model.n_nodes
    _, _, fe, ke, dofs = _elements(model, u, need_k)
    f = np.zeros(ndof)
    np.add.at(f, dofs, fe)
    kt = None
    if need_k:
        kt = np.zeros((ndof, ndof))
        np.add.at(kt, (dofs[:, :, None], dofs[:, None, :]), ke)
    return f, kt


@dataclass(frozen=True)
class BeamState:
    """The converged configuration at one load factor.

    curvature_per_m[k] = (kappa at the start node, kappa at the end node) of element k: the
    change of curvature from the unloaded shape, positive CCW-increasing rotation along the
    element; the moment is linear along an element loaded at its nodes, so these are its extremes.
    """

    load_factor: float
    node_xy: np.ndarray  # current coordinates (n, 2)
    rotation_rad: np.ndarray  # total nodal rotations from the initial shape (n,)
    axial_force_n: np.ndarray  # N per element, tension positive (m,)
    end_moments_nm: np.ndarray  # (M1, M2) local end moments per element (m, 2)
    shear_force_n: np.ndarray  # (M1 + M2) / L per element (m,)
    end_forces_global: np.ndarray  # element end forces (Fx1, Fy1, M1, Fx2, Fy2, M2) (m, 6)
    curvature_per_m: np.ndarray  # (m, 2)
    iterations: int  # Newton iterations spent reaching this state


@dataclass(frozen=True)
class BeamResult:
    """States at the requested load factors reached (in order); converged False says why not."""

    states: tuple[BeamState, ...]
    converged: bool
    message: str
    total_iterations: int = 0
    bisections: int = 0
    load_factors_requested: tuple[float, ...] = field(default=())


def _state(model: BeamModel, u: np.ndarray, lam: float, iters: int) -> BeamState:
    (n_ax, m1, m2), ln, fe, _, _ = _elements(model, u, need_k=False)
    kap = np.stack([-m1 / model.ei_nm2, m2 / model.ei_nm2], axis=1)
    xy = model.node_xy + u.reshape(-1, 3)[:, :2]
    return BeamState(
        lam,
        xy,
        u.reshape(-1, 3)[:, 2].copy(),
        n_ax,
        np.stack([m1, m2], axis=1),
        (m1 + m2) / ln,
        fe,
        kap,
        iters,
    )


def _scales(model: BeamModel) -> np.ndarray:
    """Per-dof scale: moments are divided by the model size so force and moment residuals mix."""
    span = float(np.ptp(model.node_xy, axis=0).max()) or 1.0
    return np.tile([1.0, 1.0, 1.0 / span], model.n_nodes)


def _newton(model, u0, lam, f_ref, free, scale, tol, max_iter):
    """Newton iterations at load factor lam from u0; returns (u, iterations) or (None, its)."""
    u = u0.copy()
    rot_free = (free % 3) == 2
    # translations measured in model sizes so they compare with rotations in rad
    dscale = np.where(rot_free, 1.0, float(1.0 / scale[2]))
    ref = max(float(np.linalg.norm((f_ref * scale)[free])) * max(abs(lam), 1.0), 1e-300)
    for it in range(1, max_iter + 1):
        f_int, kt = internal_forces(model, u)
        res = lam * f_ref - f_int
        try:
            du = np.linalg.solve(kt[np.ix_(free, free)], res[free])
        except np.linalg.LinAlgError:
            return None, it
        if not np.all(np.isfinite(du)):
            return None, it
        # a rotation jump above ~1 rad in one iteration means Newton left its basin: bisect
        if np.any(np.abs(du[rot_free]) > 1.0):
            return None, it
        u[free] += du
        res_norm = float(np.linalg.norm((res * scale)[free]))
        if res_norm <= tol * ref and it > 1:
            return u, it
        # the residual of stiff axial springs (a stiff link) has a round-off floor of about
        # EA * 1e-16 that can exceed tol; a Newton correction below 1e-10 (rad, or fraction of
        # the model size) then means convergence: quadratic convergence leaves ~1e-20 behind
        du_norm = float(np.linalg.norm(du / dscale))
        if it > 1 and du_norm <= 1e-10 * max(1.0, float(np.linalg.norm(u[free] / dscale))):
            return u, it
    f_int, _ = internal_forces(model, u, need_k=False)
    if float(np.linalg.norm(((lam * f_ref - f_int) * scale)[free])) <= tol * ref:
        return u, max_iter
    return None, max_iter


def solve_static(
    model: BeamModel,
    reference_loads: np.ndarray,
    load_factors: Sequence[float],
    *,
    max_increment: float | None = None,
    min_increment: float = 1e-6,
    tol: float = 1e-9,
    max_iterations: int = 25,
) -> BeamResult:
    """March from the unloaded shape through `load_factors` (in the given order).

    reference_loads: (n_nodes, 3) nodal (Fx, Fy, M) dead loads multiplied by lambda.
    Each target is reached by increments of at most `max_increment` (default: the whole step),
    halved on non-convergence down to `min_increment`. tol: relative residual (forces and
    moments/size) after the last Newton update.
    """
    f_ref = np.asarray(reference_loads, dtype=float)
    if f_ref.shape != (model.n_nodes, 3) or not np.all(np.isfinite(f_ref)):
        raise ModelError(
            f"reference_loads must be finite with shape ({model.n_nodes}, 3), got {f_ref.shape}"
        )
    f_ref = f_ref.reshape(-1)
    targets = [float(x) for x in load_factors]
    if not targets or not all(math.isfinite(x) for x in targets):
        raise ModelError(
            f"load_factors must be a non-empty sequence of finite numbers, got {load_factors!r}"
        )
    check_positive("min_increment", min_increment)
    check_positive("tol", tol)
    if max_increment is not None:
        check_positive("max_increment", max_increment)
    free = np.setdiff1d(np.arange(3 * model.n_nodes), np.array(model.fixed_dofs))
    scale = _scales(model)
    u = np.zeros(3 * model.n_nodes)
    lam = 0.0
    states: list[BeamState] = []
    total_its = bisections = 0
    step = None
    for target in targets:
        its_here = 0
        while lam != target:
            remaining = target - lam
            if abs(remaining) <= 1e-12 * max(1.0, abs(target)):
                lam = target  # round-off of the caller's grid, not a load step
                break
            full = abs(remaining) if max_increment is None else min(abs(remaining), max_increment)
            size = full if step is None else min(step, full)
            trial = target if size >= abs(remaining) else lam + math.copysign(size, remaining)
            u_new, its = _newton(model, u, trial, f_ref, free, scale, tol, max_iterations)
            total_its += its
            its_here += its
            if u_new is None:
                bisections += 1
                step = size / 2.0
                if step < min_increment:
                    msg = (
                        f"Newton did not converge from lambda={lam:.6g} towards {trial:.6g} "
                        f"with increments down to {min_increment:g} (target {target:.6g}); "
                        f"the load may exceed a limit point or the mesh is too coarse"
                    )
                    return BeamResult(
                        tuple(states), False, msg, total_its, bisections, tuple(targets)
                    )
                continue
            u, lam = u_new, trial
            # grow again after ordinary increments (Newton here takes ~6 iterations), keep the
            # size after hard ones
            step = 2.0 * size if its <= 8 else size
        states.append(_state(model, u, lam, its_here))
    return BeamResult(tuple(states), True, "converged", total_its, bisections, tuple(targets))
