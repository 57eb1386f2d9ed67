"""Frame-by-frame tracking of named markers: constant-velocity prediction, a small search box
around it, a thresholded sub-pixel centroid (refine.py), a quality score per marker, loss and
recovery without identity swaps, full-frame re-acquisition of markers lost for long.

Identity is protected by these rules: (1) a pixel nearer to another tracked marker's
prediction than to this marker's belongs to the other marker; (2) a lost marker searches only
outside disks around the markers already found in the frame; (3) two valid markers closer than
a radius cannot both be valid (the weaker is invalidated); (4) base, centre and tip of a lamina
keep a shape the lamina can take (identity.py): a marker breaking it is invalid, and after a
gap of more than reacquire_gap frames, or once markers have been lost for reacquire_after
frames, the lost ones are assigned to full-frame candidates jointly under that geometry and
the lamina's last-seen shape; (5) a marker whose disc leaves the frame is invalid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import frame_kernels as fk
from . import refine as rf
from .config import TrackerConfig
from .detect import detect_blobs
from .errors import TrackingError
from .frames import to_gray
from .identity import LeafGeometry
from .profile import NB, S_DEFAULT, fit_profile, tables

_FAR = 1e9  # coordinate of an inactive Voronoi competitor
_NOISE_FLOOR = 0.5  # grey levels: a noise-free synthetic frame still needs some contrast
_NO_LAMINAE = (np.zeros((0, 3), np.int64), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))


@dataclass
class MarkerFrame:
    """Result for one frame; arrays ordered as TrackerConfig.markers."""

    x_px: np.ndarray
    y_px: np.ndarray
    valid: np.ndarray
    quality: np.ndarray


class MarkerTracker:
    """Stateful tracker: call step(frame) once per frame, in order."""

    # full-frame detection only where the lost markers can be (_search_region); False = the
    # whole frame, as before (bench/tracking.py compares the two in one process)
    detect_in_region = True

    def __init__(self, config: TrackerConfig) -> None:
        self.config = config
        p = config.params
        self.names = config.names
        n = len(self.names)
        self._r = np.array([m.radius_px for m in config.markers], float)
        self._sign = np.array([-1.0 if m.polarity == "dark" else 1.0 for m in config.markers])
        self._rmask = 1.5 * self._r + 2.0
        self._search = (
            np.full(n, p.search_px) if p.search_px is not None else np.maximum(2.0 * self._r, 6.0)
        )
        self._x = np.array([m.x_px for m in config.markers], float)
        self._y = np.array([m.y_px for m in config.markers], float)
        self._vx = np.zeros(n)
        self._vy = np.zeros(n)
        self._valid = np.zeros(n, bool)
        self._lost = np.zeros(n, np.int64)
        self._ref_c = np.zeros(n)
        self._ref_a = np.zeros(n)
        self._out = np.zeros((n, rf.N_OUT))
        self._seen_x = self._x.copy()  # where each marker was last valid
        self._seen_y = self._y.copy()
        self._since = np.zeros(n)  # frames elapsed since then
        self._geom: LeafGeometry | None = None
        self.profile_rs = np.column_stack([self._r, np.full(n, S_DEFAULT)])  # R, s per marker
        self._prof, self._dprof, self._d2max = rf.NO_PROFILE  # until the first frame
        self._next_joint = 0  # frame of the next joint re-acquisition
        self.frames = 0
        self.init_failures: list[str] = []
        self._shape: tuple[int, int] | None = None
        # per-frame workspaces of the bookkeeping kernels (frame_kernels.py)
        self._px, self._py, self._search0 = np.zeros(n), np.zeros(n), np.zeros(n)
        self._tracked = np.zeros(n, np.int64)
        self._bad = np.zeros(n, bool)

    # -- public -------------------------------------------------------------------------------
    def step(self, frame: np.ndarray, gap: int = 1) -> MarkerFrame:
        """Track one frame. gap: frames elapsed since the previous call (1 + frames dropped
        in between), so that the prediction and the search box follow the missed motion."""
        if gap < 1:
            raise TrackingError(f"gap={gap}: frames since the previous frame must be >= 1")
        img = to_gray(frame)
        if self._shape is None:
            self._shape = img.shape
            res = self._initialise(img)
        else:
            if img.shape != self._shape:
                raise TrackingError(
                    f"frame {self.frames}: size {img.shape[1]}x{img.shape[0]} "
                    f"differs from the first frame's "
                    f"{self._shape[1]}x{self._shape[0]}"
                )
            res = self._track(img, int(gap))
        self.frames += 1
        return res

    # -- internals ----------------------------------------------------------------------------
    def _run(self, img, idx, px, py, search, comp_x, comp_y, excl, want_noise=False):
        ex, ey, er2 = excl
        rf.refine_markers(
            img,
            idx,
            px,
            py,
            search,
            self._rmask,
            self._sign,
            self._ref_c,
            self.config.params.threshold_frac,
            comp_x,
            comp_y,
            ex,
            ey,
            er2,
            self._out,
            want_noise,
            self._prof,
            self._dprof,
            self._d2max,
        )

    def _snr_ok(self, o: np.ndarray) -> np.ndarray:
        return o[..., rf.CONTRAST] >= self.config.params.min_snr * np.maximum(
            o[..., rf.NOISE], _NOISE_FLOOR
        )

    def _initialise(self, img: np.ndarray) -> MarkerFrame:
        p = self.config.params
        n = len(self.names)
        idx = np.arange(n)
        search = np.full(n, float(p.init_search_px))
        self._run(
            img,
            idx,
            self._x,
            self._y,
            search,
            self._x.copy(),
            self._y.copy(),
            (rf.EMPTY, rf.EMPTY, rf.EMPTY),
            want_noise=True,
        )
        o = self._out
        found = (o[:, rf.OK] > 0) & self._snr_ok(o) & self._in_frame(o)
        if not found.any():
            raise TrackingError(
                f"first frame: no marker found within init_search_px={p.init_search_px} px of "
                f"its configured position: {'; '.join(self._describe(k) for k in idx)}"
            )
        self.init_failures = [self._describe(k) for k in idx if not found[k]]
        self._ref_c[found] = o[found, rf.CONTRAST]
        self._ref_a[found] = o[found, rf.AREA]
        self._ref_c[~found] = np.median(o[found, rf.CONTRAST])
        self._ref_a[~found] = np.median(o[found, rf.AREA])
        self._x[found] = o[found, rf.X]
        self._y[found] = o[found, rf.Y]
        self._fit_profiles(img, found)
        # the first frame's positions from the profile fit too (noise estimate kept)
        ok = np.flatnonzero(found)
        noise = o[:, rf.NOISE].copy()
        self._run(
            img,
            ok,
            self._x,
            self._y,
            np.full(n, 2.0),
            self._x.copy(),
            self._y.copy(),
            (rf.EMPTY, rf.EMPTY, rf.EMPTY),
        )
        self._out[:, rf.NOISE] = noise
        self._x[found] = self._out[found, rf.X]
        self._y[found] = self._out[found, rf.Y]
        self._valid = found.copy()
        self._lost[~found] = 1
        self._seen_x, self._seen_y = self._x.copy(), self._y.copy()
        self._geom = LeafGeometry(
            self.names, self._x, self._y, found, float(self._r.min()), self.config.fps
        )
        q = np.where(found, 1.0, 0.0)
        return MarkerFrame(self._x.copy(), self._y.copy(), found.copy(), q)

    def _fit_profiles(self, img: np.ndarray, found: np.ndarray) -> None:
        """Each found marker's edge profile (R, s); markers not found take the median of the
        found ones of the same radius, else their configured radius and S_DEFAULT."""
        n = len(self.names)
        rs = self.profile_rs
        for k in np.flatnonzero(found):
            rs[k] = fit_profile(
                img, float(self._x[k]), float(self._y[k]), float(self._r[k]), float(self._sign[k])
            )
        for k in np.flatnonzero(~found):
            same = found & (self._r == self._r[k])
            if same.any():
                rs[k] = np.median(rs[same], axis=0)
        self._prof = np.zeros((n, NB + 1))
        self._dprof = np.zeros((n, NB + 1))
        self._d2max = np.zeros(n)
        for k in range(n):
            self._prof[k], self._dprof[k], self._d2max[k] = tables(*rs[k])

    def _in_frame(self, o: np.ndarray, r: np.ndarray | float | None = None) -> np.ndarray:
        """Kernel rows whose marker disc lies wholly in the frame: the measured centre at
        least radius + 1 px from the edges (pixel centres at integers, edges at -0.5). The
        extra pixel because a cut disc's centroid moves inwards (by < 1 px while the cut is
        under 2 px, by 0.42 r when half the disc is gone)."""
        h, w = self._shape
        r = (self._r if r is None else r) + 1.0
        x, y = o[..., rf.X], o[..., rf.Y]
        return (x - r >= -0.5) & (y - r >= -0.5) & (x + r <= w - 0.5) & (y + r <= h - 0.5)

    def _describe(self, k: int) -> str:
        """What the first-frame search saw for marker k, and what to do about it."""
        m = self.config.markers[k]
        o = self._out[k]
        p = self.config.params
        where = f"{m.name} at ({m.x_px:.1f}, {m.y_px:.1f})"
        c, noise = o[rf.CONTRAST], max(o[rf.NOISE], _NOISE_FLOOR)
        if o[rf.OK] <= 0 or c <= 0:
            return (
                f"{where}: nothing {m.polarity}er than its surroundings there; check the "
                "position (x = column, y = row, px) and the polarity"
            )
        if not self._in_frame(o, self._r[k]):
            return f"{where}: its disc (radius_px={m.radius_px:g}) is not wholly inside the frame"
        if c < p.min_snr * noise:
            return (
                f"{where}: {m.polarity} contrast {c:.1f} is only {c / noise:.2f} x the "
                f"pixel noise {noise:.1f}, below min_snr={p.min_snr:g}; if the marker is "
                "there, lower min_snr (--min-snr, or tracking: {min_snr: ...}); a start on "
                "empty background measures ~0.5"
            )
        return f"{where}: {m.polarity} contrast {c:.1f}, noise {noise:.1f}"

    def _quality(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        o = self._out[k]
        c_ratio = o[:, rf.CONTRAST] / self._ref_c[k]
        a = np.maximum(o[:, rf.AREA], 1e-9)
        a_ratio = np.minimum(a / self._ref_a[k], self._ref_a[k] / a)
        q = np.where(o[:, rf.OK] > 0, np.clip(c_ratio, 0, 1) * np.clip(a_ratio, 0, 1), 0.0)
        return q, c_ratio, a_ratio

    def _track(self, img: np.ndarray, gap: int) -> MarkerFrame:
        p = self.config.params
        n = len(self.names)
        px, py, search0 = self._px, self._py, self._search0
        nt = fk.begin_frame(
            gap,
            int(p.reacquire_gap),
            float(p.max_search_px),
            self._search,
            self._x,
            self._y,
            self._vx,
            self._vy,
            self._valid,
            self._since,
            px,
            py,
            search0,
            self._tracked,
        )
        tracked = self._tracked[:nt]
        # fresh arrays: the caller keeps the result
        valid = np.empty(n, bool)
        quality = np.empty(n)
        newx = np.empty(n)
        newy = np.empty(n)
        # phase 1: markers valid in the previous frame, pixels split by nearest prediction
        # among them: a lost marker's coasting prediction is no evidence of where it is, and
        # as a competitor it handed a tracked marker's own blob to it (the flexible lamina at
        # 8 m/s: the natural centre then jumped onto the artificial one's blob)
        if nt:
            cx = np.full(n, _FAR)
            cy = np.full(n, _FAR)
            cx[tracked] = px[tracked]
            cy[tracked] = py[tracked]
            self._run(img, tracked, px, py, search0, cx, cy, (rf.EMPTY, rf.EMPTY, rf.EMPTY))
        fk.accept_tracked(
            tracked,
            self._out,
            px,
            py,
            search0,
            self._ref_c,
            self._ref_a,
            float(p.min_contrast),
            valid,
            quality,
            newx,
            newy,
        )
        # phase 2: lost markers seen recently, in a box growing with the time lost, outside
        # found markers; markers unseen for more than reacquire_gap frames (a long gap, or lost
        # long) only by the joint full-frame assignment
        if nt < n:
            lost = np.flatnonzero(~self._valid)
            recent = lost[self._since[lost] <= p.reacquire_gap]
            if recent.size:
                grow = search0[recent] + 2.0 * self._lost[recent]
                search = search0.copy()
                search[recent] = np.minimum(grow, p.max_search_px)
                self._recover(img, recent, px, py, search, valid, quality, newx, newy)
            due = (self._since[lost] > p.reacquire_gap) | (self._lost[lost] >= p.reacquire_after)
            if (due & ~valid[lost]).any() and self.frames >= self._next_joint:
                # every marker still lost takes part, so that none takes another's blob
                self._next_joint = self.frames + p.reacquire_every
                self._reacquire(
                    img, lost[~valid[lost]], px, py, search0, valid, quality, newx, newy
                )
        g = self._geom
        members, d_lo, d_hi, last_since = (
            (g.members, g.d_lo, g.d_hi, g.last_since) if g is not None else _NO_LAMINAE
        )
        last_x, last_y = (g.last_x, g.last_y) if g is not None else (d_lo, d_lo)
        fk.finish_frame(
            gap,
            members,
            d_lo,
            d_hi,
            self._r,
            self._shape[0],
            self._shape[1],
            self._out,
            px,
            py,
            valid,
            newx,
            newy,
            self._valid,
            self._x,
            self._y,
            self._vx,
            self._vy,
            self._lost,
            self._seen_x,
            self._seen_y,
            self._since,
            self._ref_c,
            self._ref_a,
            self._bad,
            last_x,
            last_y,
            last_since,
        )
        return MarkerFrame(newx, newy, valid, quality)

    def _exclusions(self, valid, newx, newy):
        v = np.flatnonzero(valid)
        return (newx[v].copy(), newy[v].copy(), (self._rmask[v] ** 2).copy())

    def _accept_recovery(self, k, valid, quality, newx, newy) -> None:
        p = self.config.params
        q, c_ratio, a_ratio = self._quality(k)
        o = self._out[k]
        ok = (
            (o[:, rf.OK] > 0)
            & (c_ratio >= p.recover_contrast)
            & (a_ratio >= 0.4)
            & self._snr_ok(o)
        )
        valid[k] = ok
        quality[k] = q
        newx[k[ok]] = o[ok, rf.X]
        newy[k[ok]] = o[ok, rf.Y]

    def _recover(self, img, lost, px, py, search, valid, quality, newx, newy) -> None:
        comp_x = np.full(len(px), _FAR)
        comp_y = np.full(len(px), _FAR)
        comp_x[lost] = px[lost]
        comp_y[lost] = py[lost]
        self._run(
            img,
            lost,
            px,
            py,
            search,
            comp_x,
            comp_y,
            self._exclusions(valid, newx, newy),
            want_noise=True,
        )
        self._accept_recovery(lost, valid, quality, newx, newy)
        if self._geom is not None:
            for k in self._geom.refuse_recovered(lost, newx, newy, valid):
                valid[k] = False
                newx[k], newy[k] = px[k], py[k]

    def _search_region(self, ks, anchor, unc, valid, newx, newy):
        """(x0, y0, x1, y1) [px, inclusive-exclusive] holding every place where the markers ks
        can be: within 3 unc of where each was last seen (the assignment takes no candidate
        beyond) and within its lamina's longest chord of each valid lamina-mate (the gates
        refuse anything beyond); the whole frame if no marker narrows it."""
        h, w = self._shape
        bx0, by0, bx1, by1 = float(w), float(h), 0.0, 0.0
        for k in ks:
            reach = 3.0 * unc[k]
            x0, x1 = anchor[k, 0] - reach, anchor[k, 0] + reach
            y0, y1 = anchor[k, 1] - reach, anchor[k, 1] + reach
            if self._geom is not None:
                for mx, my, d in self._geom.mate_reach(int(k), newx, newy, valid):
                    x0, x1 = max(x0, mx - d), min(x1, mx + d)
                    y0, y1 = max(y0, my - d), min(y1, my + d)
            bx0, by0, bx1, by1 = min(bx0, x0), min(by0, y0), max(bx1, x1), max(by1, y1)
        box = (bx0, by0, bx1, by1)
        x0, y0 = max(int(box[0]), 0), max(int(box[1]), 0)
        x1, y1 = min(int(math.ceil(box[2])) + 1, w), min(int(math.ceil(box[3])) + 1, h)
        return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else (0, 0, 0, 0)

    def _detect(self, img, region, pol, r, floor):
        """detect_blobs in the region (+ a margin of the top-hat's element, so that the
        response inside is the whole frame's), in frame coordinates."""
        h, w = self._shape
        x0, y0, x1, y1 = region
        if not self.detect_in_region or (x1 - x0) * (y1 - y0) > 0.6 * h * w:
            return detect_blobs(img, pol, r, min_contrast=floor)
        if x1 <= x0:
            return np.zeros((0, 4))
        m = 2 * int(math.ceil(2.0 * r)) + 4
        cx0, cy0, cx1, cy1 = max(x0 - m, 0), max(y0 - m, 0), min(x1 + m, w), min(y1 + m, h)
        blobs = detect_blobs(img[cy0:cy1, cx0:cx1], pol, r, min_contrast=floor)
        blobs[:, 0] += cx0
        blobs[:, 1] += cy0
        inside = (blobs[:, 0] >= x0) & (blobs[:, 0] < x1) & (blobs[:, 1] >= y0)
        return blobs[inside & (blobs[:, 1] < y1)]

    def _candidates(
        self, img, ks, valid, newx, newy, region=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Candidates for markers ks in the region (None: the whole frame), refined by the
        kernel outside the valid markers: (N, 2) positions and (N, N_OUT) kernel rows; kinds
        by polarity and radius."""
        ex, ey, er2 = self._exclusions(valid, newx, newy)
        pos, rows = [], []
        kinds = {(self.config.markers[k].polarity, self._r[k]) for k in ks}
        h, w = self._shape
        for pol, r in kinds:
            same = [k for k in ks if (self.config.markers[k].polarity, self._r[k]) == (pol, r)]
            floor = 0.5 * self.config.params.recover_contrast * float(self._ref_c[same].min())
            blobs = self._detect(img, region or (0, 0, w, h), pol, r, floor)[:24]
            if not len(blobs):
                continue
            m = len(blobs)
            out = np.zeros((m, rf.N_OUT))
            sign = np.full(m, -1.0 if pol == "dark" else 1.0)
            rep = same[0]
            rf.refine_markers(
                img,
                np.arange(m),
                blobs[:, 0].copy(),
                blobs[:, 1].copy(),
                np.full(m, max(r, 3.0)),
                np.full(m, 1.5 * r + 2.0),
                sign,
                np.full(m, float(self._ref_c[same].mean())),
                self.config.params.threshold_frac,
                np.full(m, _FAR),
                np.full(m, _FAR),
                ex,
                ey,
                er2,
                out,
                True,
                np.repeat(self._prof[rep : rep + 1], m, axis=0),
                np.repeat(self._dprof[rep : rep + 1], m, axis=0),
                np.full(m, self._d2max[rep]),
            )
            for o in out:
                if o[rf.OK] > 0:
                    pos.append((o[rf.X], o[rf.Y], pol, r))
                    rows.append(o)
        if not rows:
            return np.zeros((0, 2)), np.zeros((0, rf.N_OUT))
        rows = np.array(rows)
        keep = np.ones(len(rows), bool)
        xy = np.array([(x, y) for x, y, _, _ in pos])
        for i in range(len(rows)):  # the same blob refined twice (two kinds): keep one
            if keep[i]:
                dup = np.hypot(xy[i + 1 :, 0] - xy[i, 0], xy[i + 1 :, 1] - xy[i, 1]) < 1.0
                keep[i + 1 :][dup] = False
        self._cand_kind = [pos[i][2:] for i in np.flatnonzero(keep)]
        return xy[keep], rows[keep]

    def _reacquire(self, img, ks, px, py, search0, valid, quality, newx, newy) -> None:
        """Full-frame detection; the lost markers ks are assigned to the candidates jointly
        under the leaves' geometry (identity.py)."""
        p = self.config.params
        anchor = np.column_stack([self._seen_x, self._seen_y])
        unc = np.minimum(search0 + 3.0 * self._since, 2.0 * p.max_search_px)
        region = self._search_region(ks, anchor, unc, valid, newx, newy)
        cand, rows = self._candidates(img, ks, valid, newx, newy, region)
        if not len(cand):
            return
        n = len(self.names)
        allowed = np.zeros((n, len(cand)), bool)
        inside = self._in_frame(rows, float(self._r[list(ks)].max()))
        snr_ok = self._snr_ok(rows)
        for k in ks:
            kind = (self.config.markers[k].polarity, self._r[k])
            a = np.maximum(rows[:, rf.AREA], 1e-9)
            a_ratio = np.minimum(a / self._ref_a[k], self._ref_a[k] / a)
            c_ratio = rows[:, rf.CONTRAST] / self._ref_c[k]
            allowed[k] = (
                np.array([ck == kind for ck in self._cand_kind])
                & inside
                & snr_ok
                & (c_ratio >= p.recover_contrast)
                & (a_ratio >= 0.4)
            )
        got = self._geom.assign(np.asarray(ks), cand, anchor, unc, newx, newy, valid, allowed)
        for k, j in got.items():
            if j < 0:
                continue
            self._out[k] = rows[j]
            q, _c, _a = self._quality(np.array([k]))
            valid[k] = True
            quality[k] = q[0]
            newx[k], newy[k] = cand[j]


def _one_profile() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    e, de, d2max = tables(4.0, S_DEFAULT)
    return e[None, :].copy(), de[None, :].copy(), np.array([d2max])


def warm_up(config: TrackerConfig) -> None:
    """Load (or compile) the numba kernels: refine_markers for the frame types the package
    meets (8 and 16 bit, writable and read-only: views on a received message's buffer), and the
    bookkeeping kernels (frame_kernels.py), so that no node pays it on its first camera frames:
    0.3-2 s there (tens of s on a loaded machine) made a node miss that long of motion and then
    re-acquire markers that had moved by tens of pixels."""
    one = np.ones(1)
    _warm_bookkeeping()
    for dtype in (np.uint8, np.uint16):
        frozen = np.zeros((64, 64), dtype)
        frozen.setflags(write=False)
        for blank in (np.zeros((64, 64), dtype), frozen):
            rf.refine_markers(
                blank,
                np.zeros(1, np.int64),
                one * 32,
                one * 32,
                one * 6,
                one * 8,
                -one,
                one * 50,
                0.3,
                one * _FAR,
                one * _FAR,
                rf.EMPTY,
                rf.EMPTY,
                rf.EMPTY,
                np.zeros((1, rf.N_OUT)),
                True,
                *_one_profile(),
            )


def _warm_bookkeeping() -> None:
    """One call of each bookkeeping kernel with the argument types MarkerTracker passes."""
    z = np.zeros(1)
    no = np.zeros(1, bool)
    idx = np.zeros(1, np.int64)
    out = np.zeros((1, rf.N_OUT))
    fk.begin_frame(1, 20, 80.0, z + 8, z, z, z, z, no, z, z, z, z, idx)
    fk.accept_tracked(idx, out, z, z, z + 8, z + 1, z + 1, 0.4, no, z, z, z)
    members, d_lo, d_hi, since = _NO_LAMINAE
    fk.finish_frame(
        1, members, d_lo, d_hi, z + 4, 64, 64, out, z, z, no, z, z, no, z, z, z, z, idx, z, z,
        z, z + 1, z + 1, no, d_lo, d_lo, since,
    )  # fmt: skip
