"""Marker identity held by the leaves' geometry.

Base, centre and tip of one lamina (markers named `<leaf>_base`, `<leaf>_center`, `<leaf>_tip`)
keep the shapes a lamina can take; two laminae stay on their own side of each other. After a
gap the lost markers are assigned to candidate blobs jointly: every combination of candidates
for each lamina is scored (geometry + distance from where each marker was last seen), laminae
are combined without sharing a blob, and the cheapest combination wins. A marker whose
assignment the runner-up combination changes at nearly the same cost is left unassigned
(invalid) rather than put on a blob that may be another marker's.

What a lamina can do (hard gates, the same in every frame): it does not stretch -- a chord is
at most its arc length (+8 % + 3 px: measurement, paint) -- and it bends, which shortens the
chords: the arc length base -> centre -> tip is conserved, not the chords (a flexible lamina at
8 m/s shortens its base -> centre chord to 0.45 of its arc and turns by 1.47 rad between its
chords; issue 16). So: chord base -> centre and centre -> tip in [CHORD_MIN x arc - 3 px,
1.08 x arc + 3 px], base -> tip no longer than the path, the turn between the chords
|bend| <= BEND_MAX (past ~115 deg the blade would fold back onto itself), and the centre on the
tip's side of the base (projection on base -> tip > 0). The arcs come from the first frame
(its chords, corrected for its bend as a circular arc).

What a lamina did (costs, relative to the last frame in which its three markers were valid,
widening with the time since): distances +-(8 % + 1.5 px) per unit of cost, direction
0.3 rad per unit (gated at 0.9 rad), bend 0.12 rad per unit, all x (1 + time since / 0.1 s;
frames since / 10 without a frame rate), at most x 3: right after a short gap a swapped marker
costs its whole spacing; after a longer one the lamina may have swung by up to 2.7 rad (the
artificial lamina swings by ~1.25 rad at mu = 0.6), never reversed (base and tip swapped: a
change of pi; the natural lamina's centre is halfway, so only this and the anchors tell);
once widened to the cap (0.2 s unseen) the direction is not used at all (a stale direction
refused the lamina's true shape after it had swung over and favoured wrong partial ones) and
the anchors alone keep the lamina's orientation.
Before this, the references were the first frame's (distances gated at 25 % + 3 px, direction
at 0.9 rad, bend at 0.5 rad): a lamina that had swung by > 0.9 rad since the first frame could
not be re-acquired, and its markers were then put on the neighbour's blobs (two bases 16 px apart).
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
STRETCH, STRETCH_PX = 0.08, 3.0  # a chord exceeds its arc by at most this (measurement)
CHORD_MIN = 0.3  # a chord base->centre / centre->tip is at least this x its arc (bent)
BEND_MAX = 2.0  # rad, turn between the chords base->centre and centre->tip
WIDEN_S = 0.1  # s since the lamina was last seen whole per unit of widening ...
WIDEN_FRAMES = 10.0  # ... or frames, when the frame rate is not known
WIDEN_MAX = 3.0  # at most: a direction change > 2.7 rad (a reversed lamina) stays refused


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Lamina:
    members: tuple[int, int, int]  # indices of base, centre, tip
    d_ref: tuple[float, float, float]  # |bc|, |ct|, |bt| in the reference frame
    dir_ref: tuple[float, float, float]  # directions b->c, c->t, b->t [rad]
    bend_ref: float  # turn from b->c to c->t [rad]
    arc: tuple[float, float]  # arc lengths base->centre, centre->tip [px]
    lo: tuple[float, float, float]  # gates of |bc|, |ct|, |bt| [px]
    hi: tuple[float, float, float]


def _arc(chord: float, bend: float) -> float:
    """Arc length of a circular arc with this chord whose half turns by `bend` against the
    other half's chord (each half of a circular arc turns by the same angle inside)."""
    h = 0.5 * abs(bend)
    return chord * h / math.sin(h) if h > 1e-6 else chord


def lamina_bounds(d: tuple[float, float, float], bend: float):
    """(arcs, lo, hi) of a lamina whose reference chords are d = (|bc|, |ct|, |bt|) at this
    bend (module docstring)."""
    a1, a2 = _arc(d[0], bend), _arc(d[1], bend)
    hi = tuple((1 + STRETCH) * a + STRETCH_PX for a in (a1, a2, a1 + a2))
    lo1, lo2 = CHORD_MIN * a1 - STRETCH_PX, CHORD_MIN * a2 - STRETCH_PX
    # the shortest base->tip: the shortest chords at the largest bend, or one folded onto the
    # other (BEND_MAX > pi/2 makes the short end the minimum)
    c = math.cos(BEND_MAX)
    bt = min(
        math.sqrt(max(u * u + v * v + 2 * u * v * c, 0.0))
        for u in (CHORD_MIN * a1, (1 + STRETCH) * a1)
        for v in (CHORD_MIN * a2, (1 + STRETCH) * a2)
    )
    return (a1, a2), (max(lo1, 0.0), max(lo2, 0.0), max(bt - STRETCH_PX, 0.0)), hi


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
        fps: float | None = None,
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
            bend = _wrap(dirs[1] - dirs[0])
            self.laminae.append(Lamina(mem, d, dirs, bend, *lamina_bounds(d, bend)))
        grouped = {i for la in self.laminae for i in la.members}
        self.singles = [i for i in range(self.n) if i not in grouped]
        # side of each other lamina relative to lamina A's polyline; its markers must stay on
        # that side, or on it: no more than half a marker radius across (laminae touch, never
        # cross; laminae in contact put the markers on each other's line, and wanting them half
        # a radius clear kept a re-found base invalid, the flexible prototype at 4 m/s)
        self._side: dict[tuple[int, int], float] = {}
        for a, la in enumerate(self.laminae):
            for b, lb in enumerate(self.laminae):
                if a != b:
                    d = [_signed_distance(_poly(la, x, y), (x[m], y[m])) for m in lb.members]
                    d = [v for v in d if math.isfinite(v)]
                    if (
                        d
                        and all(abs(v) > 1.0 for v in d)
                        and len({math.copysign(1, v) for v in d}) == 1
                    ):
                        self._side[(a, b)] = math.copysign(1.0, d[0])
        self.min_sep = 0.5 * radius  # how far across the other lamina a marker may seem
        self.widen_frames = WIDEN_S * fps if fps else WIDEN_FRAMES
        # the distance gates as arrays: the tracker checks them every frame in a kernel
        # (frame_kernels.lamina_breaks)
        self.members = np.array([la.members for la in self.laminae], np.int64).reshape(-1, 3)
        self.d_lo = np.array([la.lo for la in self.laminae], float).reshape(-1, 3)
        self.d_hi = np.array([la.hi for la in self.laminae], float).reshape(-1, 3)
        # each lamina as last seen whole (its three markers valid) and the frames since then;
        # the tracker's finish_frame kernel keeps them up to date
        nl = len(self.laminae)
        self.last_x = np.array([[x[m] for m in la.members] for la in self.laminae], float)
        self.last_y = np.array([[y[m] for m in la.members] for la in self.laminae], float)
        self.last_x, self.last_y = self.last_x.reshape(nl, 3), self.last_y.reshape(nl, 3)
        self.last_since = np.zeros(nl)

    # -- scoring ------------------------------------------------------------------------------
    def _last_shape(self, gi: int):
        """Distances, directions and bend of lamina gi as last seen whole; the widening."""
        la = self.laminae[gi]
        lx, ly = self.last_x[gi], self.last_y[gi]
        d, dirs = [], []
        for a, b in _PAIRS:
            d.append(math.hypot(lx[b] - lx[a], ly[b] - ly[a]))
            dirs.append(math.atan2(ly[b] - ly[a], lx[b] - lx[a]))
        if min(d) < 1.0:  # not seen whole since the reference: the reference
            d, dirs = list(la.d_ref), list(la.dir_ref)
        widen = min(1.0 + float(self.last_since[gi]) / self.widen_frames, WIDEN_MAX)
        return d, dirs, _wrap(dirs[1] - dirs[0]), widen

    def lamina_cost(self, la: Lamina, pts: np.ndarray, gi: int | None = None) -> np.ndarray:
        """pts: (H, 3, 2) positions of base, centre, tip for H hypotheses (NaN = absent).
        Geometry cost per hypothesis; inf where a gate fails (module docstring). gi: the
        lamina's index (its last-seen shape is the reference of the costs)."""
        if gi is None:
            gi = self.laminae.index(la)
        d_last, dir_last, bend_last, widen = self._last_shape(gi)
        cost = np.zeros(pts.shape[0])
        vec, dist = {}, {}
        for q, (a, b) in enumerate(_PAIRS):
            dx = pts[:, b, 0] - pts[:, a, 0]
            dy = pts[:, b, 1] - pts[:, a, 1]
            d = np.hypot(dx, dy)
            vec[q], dist[q] = np.arctan2(dy, dx), d
            ok = np.isfinite(d)
            c = ((d - d_last[q]) / ((0.08 * la.d_ref[q] + 1.5) * widen)) ** 2
            c[(d < la.lo[q]) | (d > la.hi[q])] = np.inf
            cost += np.where(ok, c, 0.0)
        # base -> tip no longer than the path through the centre (it may be, by the noise)
        path = dist[0] + dist[1]
        cost[dist[2] > path + STRETCH_PX] = np.inf
        # direction: base->tip if both there, else whichever pair is; not once the last-seen
        # shape is stale (widened to the cap): the lamina may have swung over since
        done = np.zeros(pts.shape[0], bool) | (widen >= WIDEN_MAX)
        for q in (2, 0, 1):
            dv = np.abs((vec[q] - dir_last[q] + np.pi) % (2 * np.pi) - np.pi)
            use = np.isfinite(dv) & ~done
            c = np.where(dv > 0.9 * widen, np.inf, (dv / (0.3 * widen)) ** 2)
            cost = np.where(use, cost + c, cost)
            done |= use
        bend = (vec[1] - vec[0] + np.pi) % (2 * np.pi) - np.pi
        db = np.abs((bend - bend_last + np.pi) % (2 * np.pi) - np.pi)
        cb = np.where(np.abs(bend) > BEND_MAX, np.inf, (db / (0.12 * widen)) ** 2)
        cost += np.where(np.isfinite(db), cb, 0.0)
        # the centre on the tip's side of the base
        along = (pts[:, 1, 0] - pts[:, 0, 0]) * (pts[:, 2, 0] - pts[:, 0, 0]) + (
            pts[:, 1, 1] - pts[:, 0, 1]
        ) * (pts[:, 2, 1] - pts[:, 0, 1])
        cost[along < 0] = np.inf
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
        dist = {
            k: np.hypot(cand[:, 0] - anchor[k, 0], cand[:, 1] - anchor[k, 1]) for k in lost_set
        }
        opts_of = {}
        for k in lost_set:
            ok = np.flatnonzero(allowed[k] & (dist[k] <= 3.0 * unc[k]))
            opts_of[k] = (ok, (dist[k][ok] / unc[k]) ** 2)
        hyps_per_group = []
        for gi, la in enumerate(self.laminae):
            m = la.members
            if not any(i in lost_set for i in m):
                continue
            hyps_per_group.append(
                (
                    "lamina",
                    gi,
                    self._lamina_hypotheses(gi, la, lost_set, opts_of, cand, x, y, valid),
                )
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

    def _lamina_hypotheses(self, gi, la, lost_set, opts_of, cand, x, y, valid):
        """Every combination of options for the lamina's three markers (vectorised: with 24
        candidates and three markers lost these are 25^3 combinations, a Python loop over
        them cost ~30 ms), its cost, the _TOP cheapest as (cost, ((marker, candidate), ...))."""
        opt_j, opt_c = [], []
        for i in la.members:
            if i in lost_set:
                ok, c = opts_of[i]
                opt_j.append(np.append(np.asarray(ok, np.int64), -1))
                opt_c.append(np.append(np.asarray(c, float), NONE_COST))
            elif valid[i]:
                opt_j.append(np.array([-2]))  # stays where it is
                opt_c.append(np.zeros(1))
            else:
                opt_j.append(np.array([-1]))  # lost, not being assigned now
                opt_c.append(np.zeros(1))
        grid = np.meshgrid(*[np.arange(len(j)) for j in opt_j], indexing="ij")
        J = np.stack([opt_j[s][g.ravel()] for s, g in enumerate(grid)], axis=1)
        unary = sum(opt_c[s][g.ravel()] for s, g in enumerate(grid))
        pts = np.full((len(J), 3, 2), np.nan)
        for s, i in enumerate(la.members):
            js = J[:, s]
            on = js >= 0
            pts[on, s] = cand[js[on]]
            pts[js == -2, s] = (x[i], y[i])
        dup = np.zeros(len(J), bool)
        for a, b in _PAIRS:
            dup |= (J[:, a] >= 0) & (J[:, a] == J[:, b])
        cost = unary + self.lamina_cost(la, pts, gi)
        cost[dup] = np.inf
        order = np.argsort(cost)[:_TOP]
        out = []
        lost_slots = [s for s, i in enumerate(la.members) if i in lost_set]
        for h in order:
            if not math.isfinite(cost[h]):
                break
            pairs = tuple((la.members[s], int(J[h, s])) for s in lost_slots)
            out.append((float(cost[h]), pairs))
        if not out:  # every combination gated: all of them unassigned
            out.append((NONE_COST * 3, tuple((i, -1) for i in la.members if i in lost_set)))
        return out

    def refuse_recovered(self, ks, x, y, valid) -> list[int]:
        """Markers ks were just re-found one by one (each in its own box): those of a lamina
        whose shape with them is not one it can take from its last-seen one (a gate of
        lamina_cost; e.g. base and centre re-found on each other's blobs, which the distance
        gates cannot see) -> their indices, to be invalidated."""
        ks = {int(k) for k in ks if valid[k]}
        out = []
        for gi, la in enumerate(self.laminae):
            mine = [k for k in la.members if k in ks]
            if not mine:
                continue
            pts = np.array([[(x[m], y[m]) if valid[m] else (np.nan, np.nan) for m in la.members]])
            if sum(bool(valid[m]) for m in la.members) >= 2 and not math.isfinite(
                self.lamina_cost(la, pts, gi)[0]
            ):
                out.extend(mine)
        return out

    def mate_reach(self, k: int, x, y, valid):
        """(x, y, reach) of each valid lamina-mate of marker k: k lies within `reach` px of it
        (its lamina's longest chord between them, identity gates)."""
        for la in self.laminae:
            if k in la.members:
                s = la.members.index(k)
                for t, m in enumerate(la.members):
                    if t != s and valid[m]:
                        q = _PAIRS.index(tuple(sorted((s, t))))
                        yield float(x[m]), float(y[m]), la.hi[q]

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
                if not math.isfinite(px[m]):
                    continue
                d = _signed_distance(poly, (px[m], py[m]))
                if math.isfinite(d) and s * d < -self.min_sep:
                    return False
        return True


def _poly(la: Lamina, x, y) -> list[tuple[float, float]]:
    return [(float(x[m]), float(y[m])) for m in la.members if math.isfinite(x[m])]


def _signed_distance(poly: list[tuple[float, float]], p: tuple[float, float]) -> float:
    """Signed distance of p from the polyline: the nearest segment's, positive on the left of
    its direction (image coordinates); NaN where p lies beyond either end of the polyline
    (its projection off the first or last segment). Only there are the sides physical: the
    two bases sit together at the petiole joint, and a leaf swinging round the other's end
    passes it there; beyond the ends (extended as lines before) the sign turned with the
    other lamina's direction (the flexible laminae at 8 m/s: their correct re-assignment was
    refused as "crossed", and the bases were assigned swapped)."""
    best = math.inf
    out = math.nan
    n = len(poly)
    for i in range(n - 1):
        (ax, ay), (bx, by) = poly[i], poly[i + 1]
        ux, uy = bx - ax, by - ay
        L2 = ux * ux + uy * uy
        if L2 <= 0:
            continue
        t = ((p[0] - ax) * ux + (p[1] - ay) * uy) / L2
        if (i == 0 and t < 0) or (i == n - 2 and t > 1):
            continue  # beyond an end
        t = min(max(t, 0.0), 1.0)
        qx, qy = ax + t * ux, ay + t * uy
        d = math.hypot(p[0] - qx, p[1] - qy)
        if d < best:
            best = d
            cross = ux * (p[1] - ay) - uy * (p[0] - ax)
            out = math.copysign(d, cross) if cross != 0 else 0.0
    return out
