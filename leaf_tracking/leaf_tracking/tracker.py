"""Frame-by-frame tracking of named markers: constant-velocity prediction, a small search box
around it, a thresholded sub-pixel centroid (refine.py), a quality score per marker, loss and
recovery without identity swaps, full-frame re-acquisition of markers lost for long.

Identity is protected by three rules: (1) a pixel nearer to another marker's prediction than to
this marker's belongs to the other marker; (2) a lost marker searches only outside disks around
the markers already found in the frame; (3) two valid markers closer than a radius cannot both be
valid (the weaker is invalidated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import refine as rf
from .config import TrackerConfig
from .detect import detect_blobs
from .errors import TrackingError
from .frames import to_gray

_FAR = 1e9  # coordinate of an inactive Voronoi competitor


@dataclass
class MarkerFrame:
    """Result for one frame; arrays ordered as TrackerConfig.markers."""

    x_px: np.ndarray
    y_px: np.ndarray
    valid: np.ndarray
    quality: np.ndarray


class MarkerTracker:
    """Stateful tracker: call step(frame) once per frame, in order."""

    def __init__(self, config: TrackerConfig) -> None:
        self.config = config
        p = config.params
        self.names = config.names
        n = len(self.names)
        self._r = np.array([m.radius_px for m in config.markers], float)
        self._sign = np.array([-1.0 if m.polarity == "dark" else 1.0 for m in config.markers])
        self._rmask = 1.5 * self._r + 2.0
        self._search = (np.full(n, p.search_px) if p.search_px is not None
                        else np.maximum(2.0 * self._r, 6.0))
        self._x = np.array([m.x_px for m in config.markers], float)
        self._y = np.array([m.y_px for m in config.markers], float)
        self._vx = np.zeros(n)
        self._vy = np.zeros(n)
        self._valid = np.zeros(n, bool)
        self._lost = np.zeros(n, np.int64)
        self._ref_c = np.zeros(n)
        self._ref_a = np.zeros(n)
        self._out = np.zeros((n, rf.N_OUT))
        self.frames = 0
        self.init_failures: list[str] = []
        self._shape: tuple[int, int] | None = None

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
                raise TrackingError(f"frame {self.frames}: size {img.shape[1]}x{img.shape[0]} "
                                    f"differs from the first frame's "
                                    f"{self._shape[1]}x{self._shape[0]}")
            res = self._track(img, int(gap))
        self.frames += 1
        return res

    # -- internals ----------------------------------------------------------------------------
    def _run(self, img, idx, px, py, search, comp_x, comp_y, excl):
        ex, ey, er2 = excl
        rf.refine_markers(img, idx, px, py, search, self._rmask, self._sign, self._ref_c,
                          self.config.params.threshold_frac, comp_x, comp_y, ex, ey, er2,
                          self._out)

    def _initialise(self, img: np.ndarray) -> MarkerFrame:
        p = self.config.params
        n = len(self.names)
        idx = np.arange(n)
        search = np.full(n, float(p.init_search_px))
        self._run(img, idx, self._x, self._y, search, self._x.copy(), self._y.copy(),
                  (rf.EMPTY, rf.EMPTY, rf.EMPTY))
        o = self._out
        found = (o[:, rf.OK] > 0) & (o[:, rf.CONTRAST] >= p.min_snr * np.maximum(o[:, rf.NOISE],
                                                                                 1.0))
        if not found.any():
            raise TrackingError(
                f"first frame: no marker found within init_search_px={p.init_search_px} px of "
                f"its configured position ({', '.join(self._describe(k) for k in idx)}); "
                "check the positions (x = column, y = row), the polarity and radius_px")
        self.init_failures = [self._describe(k) for k in idx if not found[k]]
        self._ref_c[found] = o[found, rf.CONTRAST]
        self._ref_a[found] = o[found, rf.AREA]
        self._ref_c[~found] = np.median(o[found, rf.CONTRAST])
        self._ref_a[~found] = np.median(o[found, rf.AREA])
        self._x[found] = o[found, rf.X]
        self._y[found] = o[found, rf.Y]
        self._valid = found.copy()
        self._lost[~found] = 1
        q = np.where(found, 1.0, 0.0)
        return MarkerFrame(self._x.copy(), self._y.copy(), found.copy(), q)

    def _describe(self, k: int) -> str:
        m = self.config.markers[k]
        o = self._out[k]
        return (f"{m.name} at ({m.x_px:.1f}, {m.y_px:.1f}): {m.polarity} contrast "
                f"{o[rf.CONTRAST]:.1f} vs noise {o[rf.NOISE]:.1f}")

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
        px = self._x + gap * self._vx
        py = self._y + gap * self._vy
        search0 = np.minimum(self._search + 2.0 * (gap - 1), p.max_search_px)
        valid = np.zeros(n, bool)
        quality = np.zeros(n)
        newx = px.copy()
        newy = py.copy()
        tracked = np.flatnonzero(self._valid)
        lost = np.flatnonzero(~self._valid)
        # phase 1: markers valid in the previous frame, pixels split by nearest prediction
        if tracked.size:
            self._run(img, tracked, px, py, search0, px, py, (rf.EMPTY, rf.EMPTY, rf.EMPTY))
            q, c_ratio, a_ratio = self._quality(tracked)
            o = self._out[tracked]
            jump = np.hypot(o[:, rf.X] - px[tracked], o[:, rf.Y] - py[tracked])
            ok = ((o[:, rf.OK] > 0) & (c_ratio >= p.min_contrast) & (a_ratio >= 0.25)
                  & (jump <= 1.5 * search0[tracked]))
            valid[tracked] = ok
            quality[tracked] = q
            newx[tracked[ok]] = o[ok, rf.X]
            newy[tracked[ok]] = o[ok, rf.Y]
        # phase 2: lost markers, in a box growing with the time lost, outside found markers
        if lost.size:
            grow = search0[lost] + 2.0 * self._lost[lost]
            search = search0.copy()
            search[lost] = np.minimum(grow, p.max_search_px)
            self._recover(img, lost, px, py, search, valid, quality, newx, newy)
            due = lost[(self._lost[lost] >= p.reacquire_after)
                       & ((self._lost[lost] - p.reacquire_after) % p.reacquire_every == 0)
                       & ~valid[lost]]
            if due.size:
                self._reacquire(img, due, px, py, valid, quality, newx, newy)
        self._resolve_collisions(valid, newx, newy, gap)
        self._update(valid, newx, newy, gap)
        return MarkerFrame(newx, newy, valid, quality)

    def _exclusions(self, valid, newx, newy):
        v = np.flatnonzero(valid)
        return (newx[v].copy(), newy[v].copy(), (self._rmask[v] ** 2).copy())

    def _accept_recovery(self, k, valid, quality, newx, newy) -> None:
        p = self.config.params
        q, c_ratio, a_ratio = self._quality(k)
        o = self._out[k]
        ok = ((o[:, rf.OK] > 0) & (c_ratio >= p.recover_contrast) & (a_ratio >= 0.4)
              & (o[:, rf.CONTRAST] >= p.min_snr * np.maximum(o[:, rf.NOISE], 1.0)))
        valid[k] = ok
        quality[k] = q
        newx[k[ok]] = o[ok, rf.X]
        newy[k[ok]] = o[ok, rf.Y]

    def _recover(self, img, lost, px, py, search, valid, quality, newx, newy) -> None:
        comp_x = np.full(len(px), _FAR)
        comp_y = np.full(len(px), _FAR)
        comp_x[lost] = px[lost]
        comp_y[lost] = py[lost]
        self._run(img, lost, px, py, search, comp_x, comp_y,
                  self._exclusions(valid, newx, newy))
        self._accept_recovery(lost, valid, quality, newx, newy)

    def _reacquire(self, img, due, px, py, valid, quality, newx, newy) -> None:
        """Full-frame detection; each due marker takes the nearest free candidate."""
        ex, ey, er2 = self._exclusions(valid, newx, newy)
        taken: list[tuple[float, float]] = []
        for k in due:
            m = self.config.markers[k]
            cand = detect_blobs(img, m.polarity, m.radius_px)
            if not len(cand):
                continue
            free = np.ones(len(cand), bool)
            for x, y, r2 in zip(ex, ey, er2):
                free &= (cand[:, 0] - x) ** 2 + (cand[:, 1] - y) ** 2 >= r2
            for x, y in taken:
                free &= np.hypot(cand[:, 0] - x, cand[:, 1] - y) >= self._rmask[k]
            cand = cand[free]
            if not len(cand):
                continue
            best = cand[np.argmin(np.hypot(cand[:, 0] - px[k], cand[:, 1] - py[k]))]
            sx, sy = px.copy(), py.copy()
            sx[k], sy[k] = best[0], best[1]
            kk = np.array([k])
            self._run(img, kk, sx, sy, self._search, np.full(len(px), _FAR),
                      np.full(len(px), _FAR), (ex, ey, er2))
            self._accept_recovery(kk, valid, quality, newx, newy)
            if valid[k]:
                taken.append((newx[k], newy[k]))

    def _resolve_collisions(self, valid, newx, newy, gap) -> None:
        v = np.flatnonzero(valid)
        # one vectorised test first: usually no two markers are that close, and the pairwise
        # loop below cost ~40 us per frame in Python
        d = np.hypot(newx[v, None] - newx[None, v], newy[v, None] - newy[None, v])
        r = np.minimum(self._r[v, None], self._r[None, v])
        np.fill_diagonal(d, np.inf)
        if not (d < r).any():
            return
        for a_i, a in enumerate(v):
            for b in v[a_i + 1:]:
                if not (valid[a] and valid[b]):
                    continue
                if np.hypot(newx[a] - newx[b], newy[a] - newy[b]) < min(self._r[a], self._r[b]):
                    weaker = a if self._out[a, rf.CONTRAST] < self._out[b, rf.CONTRAST] else b
                    valid[weaker] = False
                    newx[weaker] = self._x[weaker] + gap * self._vx[weaker]
                    newy[weaker] = self._y[weaker] + gap * self._vy[weaker]

    def _update(self, valid, newx, newy, gap) -> None:
        both = valid & self._valid
        # velocity in px per frame; a lost marker coasts with a decaying velocity
        self._vx = np.where(both, (newx - self._x) / gap, np.where(valid, 0.0, 0.9 * self._vx))
        self._vy = np.where(both, (newy - self._y) / gap, np.where(valid, 0.0, 0.9 * self._vy))
        self._x = newx.copy()
        self._y = newy.copy()
        self._lost = np.where(valid, 0, self._lost + 1)
        good = valid & (self._out[:, rf.OK] > 0)
        # slow reference update follows illumination drift, not frame-to-frame flicker
        self._ref_c[good] += 0.02 * (self._out[good, rf.CONTRAST] - self._ref_c[good])
        self._ref_a[good] += 0.02 * (self._out[good, rf.AREA] - self._ref_a[good])
        self._valid = valid.copy()


def warm_up(config: TrackerConfig) -> None:
    """Load (or compile) the numba kernel for both frame types the package meets, writable and
    read-only (views on a received message's buffer), so that no node pays it on its first
    camera frame: 0.3-2 s there made a node miss that long of motion and then re-acquire markers
    that had moved by tens of pixels. A blank frame runs the first-frame search and fails."""
    frozen = np.zeros((64, 64), np.uint8)
    frozen.setflags(write=False)
    for blank in (np.zeros((64, 64), np.uint8), frozen):
        try:
            MarkerTracker(config).step(blank)
        except TrackingError:
            pass
