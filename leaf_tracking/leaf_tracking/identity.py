"""Marker identity held by the leaves' geometry.

Base, centre and tip of one lamina (markers named `<leaf>_base`, `<leaf>_center`, `<leaf>_tip`)
keep their distances, their order along the lamina, its direction and its bend within
tolerances of the first frame; two laminae stay on their own side of each other. After a gap
the lost markers are assigned to candidate blobs jointly: every combination of candidates for
each lamina is scored (geometry + distance from where each marker was last seen), laminae are
combined without sharing a blob, and the cheapest combination wins. A marker whose assignment
the runner-up combination changes at nearly the same cost is left unassigned (invalid) rather
than put on a blob that may be another marker's.

Tolerances (why these numbers): distances +-(8 % + 1.5 px) per unit of cost, gated at 25 % +
3 px -- a flexing lamina's chord shortens by a few per cent, a swapped marker changes a distance
by its whole spacing; direction 0.3 rad per unit, gated at 0.9 rad (the laminae sway +-0.15..0.3
rad); bend 0.12 rad per unit (a flexible lamina bends with the stroke), gated at 0.5 rad.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass

import numpy as np

_PART = re.compile(r"^(.+)_(base|center|tip)$")
NONE_COST = 9.0  # leaving a lost marker unassigned (a 3-sigma misfit)
AMBIGUOUS = 2.0  # runner-up closer than this: the markers it changes stay unassigned
_TOP = 24  # hypotheses kept per lamina


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Lamina:
    members: tuple[int, int, int]  # indices of base, centre, tip
    d_ref: tuple[float, float, float]  # |bc|, |ct|, |bt| in the reference frame
    dir_ref: tuple[float, float, float]  # directions b->c, c->t, b->t [rad]
    bend_ref: float  # turn from b->c to c->t [rad]


_PAIRS = ((0, 1), (1, 2), (0, 2))


class LeafGeometry:
    """Built from the first frame's measured positions of the valid markers."""

    def __init__(
        self,
        names: tuple[str, ...],
        x: np.ndarray,
        y: np.ndarray,
        valid: np.ndarray,
        radius: float = 4.0,
    ) -> None:
        self.n = len(names)
        parts: dict[str, dict[str, int]] = {}
        for i, nm in enumerate(names):
            m = _PART.match(nm)
            if m:
                parts.setdefault(m.group(1), {})[m.group(2)] = i
        self.laminae: list[Lamina] = []
        for leaf in parts.values():
            if set(leaf) != {"base", "center", "tip"}:
                continue
            mem = (leaf["base"], leaf["center"], leaf["tip"])
            if not all(valid[i] for i in mem):
                continue  # no reference for this lamina: its markers are treated singly
            p = [(float(x[i]), float(y[i])) for i in mem]
            d = tuple(math.dist(p[a], p[b]) for a, b in _PAIRS)
            if min(d) < 1.0:
                continue
            dirs = tuple(math.atan2(p[b][1] - p[a][1], p[b][0] - p[a][0]) for a, b in _PAIRS)
            self.laminae.append(Lamina(mem, d, dirs, _wrap(dirs[1] - dirs[0])))
        grouped = {i for la in self.laminae for i in la.members}
        self.singles = [i for i in range(self.n) if i not in grouped]
        # side of each other lamina relative to lamina A's polyline; its markers must stay
        # on that side by at least half a marker radius (laminae touch, never cross)
        self._side: dict[tuple[int, int], float] = {}
        for a, la in enumerate(self.laminae):
            for b, lb in enumerate(self.laminae):
                if a != b:
                    d = [_signed_distance(_poly(la, x, y), (x[m], y[m])) for m in lb.members]
                    if all(abs(v) > 1.0 for v in d) and len({math.copysign(1, v) for v in d}) == 1:
                        self._side[(a, b)] = math.copysign(1.0, d[0])
        self.min_sep = 0.5 * radius
        # the distance gates as arrays: the tracker checks them every frame in a kernel
        # (frame_kernels.lamina_breaks)
        self.members = np.array([la.members for la in self.laminae], np.int64).reshape(-1, 3)
        self.d_ref = np.array([la.d_ref for la in self.laminae], float).reshape(-1, 3)

    # -- scoring ------------------------------------------------------------------------------
    def lamina_cost(self, la: Lamina, pts: np.ndarray) -> np.ndarray:
        """pts: (H, 3, 2) positions of base, centre, tip for H hypotheses (NaN = absent).
        Geometry cost per hypothesis; inf where a gate fails."""
        cost = np.zeros(pts.shape[0])
        vec = {}
        for q, (a, b) in enumerate(_PAIRS):
            dx = pts[:, b, 0] - pts[:, a, 0]
            dy = pts[:, b, 1] - pts[:, a, 1]
            d = np.hypot(dx, dy)
            vec[q] = np.arctan2(dy, dx)
            ok = np.isfinite(d)
            dev = np.abs(d - la.d_ref[q])
            c = (dev / (0.08 * la.d_ref[q] + 1.5)) ** 2
            c[dev > 0.25 * la.d_ref[q] + 3.0] = np.inf
            cost += np.where(ok, c, 0.0)
        # direction: base->tip if both there, else whichever pair is
        done = np.zeros(pts.shape[0], bool)
        for q in (2, 0, 1):
            dv = np.abs((vec[q] - la.dir_ref[q] + np.pi) % (2 * np.pi) - np.pi)
            use = np.isfinite(dv) & ~done
            c = np.where(dv > 0.9, np.inf, (dv / 0.3) ** 2)
            cost = np.where(use, cost + c, cost)
            done |= use
        bend = (vec[1] - vec[0] + np.pi) % (2 * np.pi) - np.pi
        db = np.abs(bend - la.bend_ref)
        cb = np.where(db > 0.5, np.inf, (db / 0.12) ** 2)
        cost += np.where(np.isfinite(db), cb, 0.0)
        return cost

    # -- joint assignment ---------------------------------------------------------------------
    def assign(
        self,
        lost: np.ndarray,
        cand: np.ndarray,
        anchor: np.ndarray,
        unc: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        valid: np.ndarray,
        allowed: np.ndarray,
    ) -> dict[int, int]:
        """lost: indices to assign; cand: (N, 2) candidate positions; anchor/unc: where each
        marker was last seen and how far it may have gone [px]; x, y, valid: the markers that
        stay as they are; allowed: (n, N) bool, candidate j may be marker k (contrast, size).
        Returns {marker: candidate index or -1}."""
        lost_set = {int(k) for k in lost}
        opts_of = {}
        for k in lost_set:
            d = np.hypot(cand[:, 0] - anchor[k, 0], cand[:, 1] - anchor[k, 1])
            ok = np.flatnonzero(allowed[k] & (d <= 3.0 * unc[k]))
            opts_of[k] = (ok, (d[ok] / unc[k]) ** 2)
        hyps_per_group = []
        for gi, la in enumerate(self.laminae):
            m = la.members
            if not any(i in lost_set for i in m):
                continue
            hyps_per_group.append(
                ("lamina", gi, self._lamina_hypotheses(la, lost_set, opts_of, cand, x, y, valid))
            )
        for k in self.singles:
            if k in lost_set:
                ok, c = opts_of[k]
                h = [(float(ci), ((k, int(j)),)) for j, ci in zip(ok, c)]
                h.append((NONE_COST, ((k, -1),)))
                hyps_per_group.append(("single", k, sorted(h)[:_TOP]))
        if not hyps_per_group:
            return {}
        best, runner = self._combine(hyps_per_group, cand, x, y, valid)
        result = dict(best[1]) if best else {k: -1 for k in lost_set}
        if best and runner and runner[0] - best[0] < AMBIGUOUS:
            other = dict(runner[1])
            for k, j in result.items():
                if other.get(k) != j:
                    result[k] = -1
        return {k: result.get(k, -1) for k in lost_set}

    def _lamina_hypotheses(self, la, lost_set, opts_of, cand, x, y, valid):
        options = []
        for i in la.members:
            if i in lost_set:
                ok, c = opts_of[i]
                options.append([(int(j), float(cj)) for j, cj in zip(ok, c)] + [(-1, NONE_COST)])
            elif valid[i]:
                options.append([(-2, 0.0)])  # stays where it is
            else:
                options.append([(-1, 0.0)])  # lost, not being assigned now
        combos = list(itertools.product(*options))
        pts = np.full((len(combos), 3, 2), np.nan)
        unary = np.zeros(len(combos))
        dup = np.zeros(len(combos), bool)
        for h, combo in enumerate(combos):
            used = [j for j, _ in combo if j >= 0]
            dup[h] = len(used) != len(set(used))
            for s, (j, c) in enumerate(combo):
                unary[h] += c
                if j >= 0:
                    pts[h, s] = cand[j]
                elif j == -2:
                    i = la.members[s]
                    pts[h, s] = (x[i], y[i])
        cost = unary + self.lamina_cost(la, pts)
        cost[dup] = np.inf
        order = np.argsort(cost)[:_TOP]
        out = []
        for h in order:
            if not math.isfinite(cost[h]):
                break
            pairs = tuple(
                (la.members[s], j)
                for s, (j, _c) in enumerate(combos[h])
                if la.members[s] in lost_set
            )
            out.append((float(cost[h]), pairs))
        if not out:  # every combination gated: all of them unassigned
            out.append((NONE_COST * 3, tuple((i, -1) for i in la.members if i in lost_set)))
        return out

    def _combine(self, groups, cand, x, y, valid):
        """Cheapest and runner-up combination of one hypothesis per group, no blob shared,
        laminae on their reference sides."""
        lists = [g[2] for g in groups]
        total = math.prod(len(h) for h in lists)
        if total > 50_000:  # many singles: keep each group's best few
            lists = [h[:4] for h in lists]
        best = runner = None
        for combo in itertools.product(*lists):
            cost = sum(c for c, _ in combo)
            if runner is not None and cost >= runner[0]:
                continue
            assign = [p for _, pairs in combo for p in pairs]
            used = [j for _, j in assign if j >= 0]
            if len(used) != len(set(used)):
                continue
            if self._side and not self._sides_ok(dict(assign), cand, x, y, valid):
                continue
            if best is None or cost < best[0]:
                best, runner = (cost, assign), best
            else:
                runner = (cost, assign)
        return best, runner

    def _sides_ok(self, assign, cand, x, y, valid) -> bool:
        px = np.where(valid, x, np.nan).astype(float)
        py = np.where(valid, y, np.nan).astype(float)
        for k, j in assign.items():
            px[k], py[k] = cand[j] if j >= 0 else (np.nan, np.nan)
        for (a, b), s in self._side.items():
            poly = _poly(self.laminae[a], px, py)
            if len(poly) < 2:
                continue
            for m in self.laminae[b].members:
                if (
                    math.isfinite(px[m])
                    and s * _signed_distance(poly, (px[m], py[m])) < self.min_sep
                ):
                    return False
        return True


def _poly(la: Lamina, x, y) -> list[tuple[float, float]]:
    return [(float(x[m]), float(y[m])) for m in la.members if math.isfinite(x[m])]


def _signed_distance(poly: list[tuple[float, float]], p: tuple[float, float]) -> float:
    """Signed distance of p from the polyline (its end segments extended as lines): the
    nearest segment's; positive on the left of its direction (image coordinates)."""
    best = math.inf
    out = 0.0
    n = len(poly)
    for i in range(n - 1):
        (ax, ay), (bx, by) = poly[i], poly[i + 1]
        ux, uy = bx - ax, by - ay
        L2 = ux * ux + uy * uy
        if L2 <= 0:
            continue
        t = ((p[0] - ax) * ux + (p[1] - ay) * uy) / L2
        if i > 0:
            t = max(t, 0.0)
        if i < n - 2:
            t = min(t, 1.0)
        qx, qy = ax + t * ux, ay + t * uy
        d = math.hypot(p[0] - qx, p[1] - qy)
        if d < best:
            best = d
            cross = ux * (p[1] - ay) - uy * (p[0] - ax)
            out = math.copysign(d, cross) if cross != 0 else 0.0
    return out
