"""Local sub-pixel marker refinement in small windows (the inner loop of the tracker).

Written as a numba kernel rather than with cv2.moments on ROI copies because the tracker must
(a) split pixels between markers that come close (a per-pixel nearest-marker test that OpenCV has
no primitive for) and (b) stay under ~50 us per marker: numpy on six 20x20 windows costs more in
per-call overhead than the arithmetic itself.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# columns of the kernel's output rows
OK, X, Y, CONTRAST, NOISE, AREA = range(6)
N_OUT = 6


# inline='always' (numba IR inlining): as a called function, passing its five arrays per pixel
# cost ~10x the arithmetic (480 vs 40 us per 6-marker frame at r = 8 px)
@numba.njit(cache=True, nogil=True, inline="always")
def _excluded(j, i, rx, ry, comp_x, comp_y, excl_x, excl_y, excl_r2):
    """Pixel (i, j) belongs to another marker: nearer to a competitor's point than to the own
    reference (rx, ry), or inside an exclusion disk around an already-found marker."""
    d_own = (j - rx) ** 2 + (i - ry) ** 2
    for c in range(comp_x.shape[0]):
        if (j - comp_x[c]) ** 2 + (i - comp_y[c]) ** 2 < d_own:
            return True
    for e in range(excl_x.shape[0]):
        if (j - excl_x[e]) ** 2 + (i - excl_y[e]) ** 2 < excl_r2[e]:
            return True
    return False


@numba.njit(cache=True, nogil=True, inline="always")
def _contested(rx, ry, cx, cy, rad, comp_x, comp_y, excl_x, excl_y, excl_r2):
    """Whether _excluded(j, i, rx, ry, ...) can be true for any pixel within rad of (cx, cy):
    a competitor farther than 2 (|c - r| + rad) from the reference, or an exclusion disk
    farther than rad + its radius from (cx, cy), claims none of them (1 px margin). Usually
    none can, and the per-pixel test (most of the profile fit's time) is skipped."""
    reach = math.hypot(cx - rx, cy - ry) + rad + 1.0
    for c in range(comp_x.shape[0]):
        if math.hypot(comp_x[c] - rx, comp_y[c] - ry) <= 2.0 * reach:
            return True
    for e in range(excl_x.shape[0]):
        if math.hypot(excl_x[e] - cx, excl_y[e] - cy) <= rad + 1.0 + math.sqrt(excl_r2[e]):
            return True
    return False


@numba.njit(cache=True, nogil=True, inline="always")
def _span(c, dy, r2, lo, hi):
    """Columns lo..hi of a row at dy from a disc of squared radius r2 centred at column c that
    may lie inside it (a superset by up to a pixel: callers keep their exact test). Looping over
    the disc's bounding square visited 1.3-16x the pixels used (the inner-contrast disc)."""
    rest = r2 - dy * dy
    if rest < 0.0:
        return lo, lo - 1
    half = math.sqrt(rest)
    return max(int(math.floor(c - half)), lo), min(int(math.ceil(c + half)), hi)


@numba.njit(cache=True, nogil=True)
def refine_markers(
    img,
    idx,
    px,
    py,
    search,
    rmask,
    sign,
    ref_contrast,
    thr_frac,
    comp_x,
    comp_y,
    excl_x,
    excl_y,
    excl_r2,
    out,
    want_noise,
    prof,
    dprof,
    d2max,
):
    """For each marker k in idx: search the signal peak (3x3 mean of sign*img, minus a small
    penalty growing with the distance to the prediction, so that of two similar blobs the nearer
    wins) within +-search[k] of (px[k], py[k]); take the background as the mean of a ring around
    it; then iterate a thresholded intensity centroid in a disk of radius rmask[k].

    comp_x/comp_y: Voronoi competitors (index k is the marker itself and is skipped);
    excl_*: disks whose pixels are never used. out[k] = ok, x, y, contrast, noise, area.
    prof/dprof/d2max: the marker's edge profile E and dE/d(d^2) tabulated over d^2 in
    [0, d2max[k]] (profile.py); the centroid is then refined by a Gauss-Newton fit of
    bg + A E(|p - c|) (d2max[k] <= 0: centroid only).
    want_noise: also the robust pixel noise (first
    frame, recovery; it costs a median per marker).
    """
    h, w = img.shape
    ncomp = comp_x.shape[0]
    nexcl = excl_x.shape[0]
    lcx = np.empty(ncomp)
    lcy = np.empty(ncomp)
    lex = np.empty(nexcl)
    ley = np.empty(nexcl)
    ler = np.empty(nexcl)
    sec_s = np.empty(8)
    sec_n = np.empty(8)
    gn_m = np.empty((4, 4))  # the profile fit's normal equations
    gn_b = np.empty(4)
    diffs = (
        np.empty(4 * int(math.ceil(np.max(rmask) + 3.5)) ** 2 + 16)
        if idx.shape[0]
        else np.empty(1)
    )
    for n in range(idx.shape[0]):
        k = idx[n]
        out[k, OK] = 0.0
        cx, cy, s, rm, sg = px[k], py[k], search[k], rmask[k], sign[k]
        # Only competitors / exclusion disks that can reach this marker's pixels are checked per
        # pixel; usually none are, which keeps the per-pixel loops short.
        reach = s + 2.0 * rm + 4.0
        nc = 0
        for c in range(ncomp):
            if c != k and abs(comp_x[c] - cx) < 2 * reach and abs(comp_y[c] - cy) < 2 * reach:
                lcx[nc] = comp_x[c]
                lcy[nc] = comp_y[c]
                nc += 1
        ne = 0
        for e in range(nexcl):
            lim = reach + math.sqrt(excl_r2[e])
            if abs(excl_x[e] - cx) < lim and abs(excl_y[e] - cy) < lim:
                lex[ne] = excl_x[e]
                ley[ne] = excl_y[e]
                ler[ne] = excl_r2[e]
                ne += 1
        c_x = lcx[:nc]
        c_y = lcy[:nc]
        e_x = lex[:ne]
        e_y = ley[:ne]
        e_r = ler[:ne]
        x0 = max(int(math.floor(cx - s)), 1)
        x1 = min(int(math.ceil(cx + s)), w - 2)
        y0 = max(int(math.floor(cy - s)), 1)
        y1 = min(int(math.ceil(cy + s)), h - 2)
        pen = 0.25 * ref_contrast[k] / max(s, 1.0)
        best = -1e30
        bi = -1
        bj = -1
        # markers are >= 2 px wide: a 2-px stride still lands on the blob, the centroid refines
        stride = 2 if rm >= 5.0 else 1
        chk = _contested(cx, cy, cx, cy, 1.415 * s + 1.0, c_x, c_y, e_x, e_y, e_r)
        for i in range(y0, y1 + 1, stride):
            for j in range(x0, x1 + 1, stride):
                if chk and _excluded(j, i, cx, cy, c_x, c_y, e_x, e_y, e_r):
                    continue
                acc = 0.0
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        acc += img[i + di, j + dj]
                score = sg * acc / 9.0 - pen * math.sqrt((j - cx) ** 2 + (i - cy) ** 2)
                if score > best:
                    best = score
                    bi = i
                    bj = j
        if bi < 0:
            continue
        peak = 0.0
        for di in range(-1, 2):
            for dj in range(-1, 2):
                peak += img[bi + di, bj + dj]
        peak = sg * peak / 9.0
        # background: ring just outside the centroid disk, in 8 sectors. The background is the
        # second most marker-like sector mean: a bright leaf strip through the marker (or a
        # dark gap beside it) then neither inflates the contrast nor passes for one, and a
        # dark spot beside a bright strip has no contrast against its other side.
        r_in2 = rm * rm
        r_out = rm + 2.5
        r_out2 = r_out * r_out
        ri = int(math.ceil(r_out))
        for q in range(8):
            sec_s[q] = 0.0
            sec_n[q] = 0.0
        nd = 0
        nb = 0
        chk = _contested(bj, bi, bj, bi, r_out, c_x, c_y, e_x, e_y, e_r)
        for i in range(max(bi - ri, 0), min(bi + ri + 1, h)):
            di = i - bi
            ja, jb = _span(bj, di, r_out2, max(bj - ri, 0), min(bj + ri, w - 1))
            # the inner disc's chord (|dj| <= skip) holds no ring pixel
            rest = r_in2 - di * di
            skip = int(math.sqrt(rest)) - 1 if rest >= 1.0 else -1
            if skip >= 0:
                n_left = max(min(jb, bj - skip - 1) - ja + 1, 0)
                right0 = max(ja, bj + skip + 1)
            else:
                n_left = max(jb - ja + 1, 0)
                right0 = jb + 1
            for u in range(n_left + max(jb - right0 + 1, 0)):
                j = ja + u if u < n_left else right0 + u - n_left
                dj = j - bj
                d2 = dj * dj + di * di
                if d2 <= r_in2 or d2 > r_out2:
                    continue
                if chk and _excluded(j, i, bj, bi, c_x, c_y, e_x, e_y, e_r):
                    continue
                v = sg * img[i, j]
                q = (4 if di < 0 else 0) + (2 if dj < 0 else 0) + (1 if abs(dj) > abs(di) else 0)
                sec_s[q] += v
                sec_n[q] += 1.0
                nb += 1
                if want_noise and j + 1 < w:
                    d2n = (dj + 1) * (dj + 1) + di * di
                    if r_in2 < d2n <= r_out2:
                        diffs[nd] = sg * img[i, j + 1] - v
                        nd += 1
        if nb < 6:
            continue
        first = -1e30
        second = -1e30
        for q in range(8):
            if sec_n[q] >= 3.0:
                m = sec_s[q] / sec_n[q]
                if m > first:
                    second = first
                    first = m
                elif m > second:
                    second = m
        bg = second if second > -1e29 else first
        noise = 0.0
        if want_noise and nd >= 8:
            # robust pixel noise: MAD of neighbour differences (structure cancels, edges are
            # a few outliers), / sqrt(2) for the difference of two pixels
            dd = diffs[:nd]
            med = np.median(dd)
            for u in range(nd):
                dd[u] = abs(dd[u] - med)
            noise = 1.4826 * np.median(dd) / math.sqrt(2.0)
        contrast = peak - bg
        if contrast <= 0.0:
            out[k, CONTRAST] = 0.0
            out[k, NOISE] = noise
            out[k, X] = cx
            out[k, Y] = cy
            continue
        t = bg + thr_frac * contrast
        ex = float(bj)
        ey = float(bi)
        area = 0.0
        ri = int(math.ceil(rm)) + 1
        for _it in range(5):
            m00 = 0.0
            m10 = 0.0
            m01 = 0.0
            area = 0.0
            ci = int(round(ey))
            cj = int(round(ex))
            chk = _contested(ex, ey, ex, ey, rm, c_x, c_y, e_x, e_y, e_r)
            for i in range(max(ci - ri, 0), min(ci + ri + 1, h)):
                ja, jb = _span(ex, i - ey, r_in2, max(cj - ri, 0), min(cj + ri, w - 1))
                for j in range(ja, jb + 1):
                    if (j - ex) ** 2 + (i - ey) ** 2 > r_in2:
                        continue
                    wv = sg * img[i, j] - t
                    if wv <= 0.0:
                        continue
                    if chk and _excluded(j, i, ex, ey, c_x, c_y, e_x, e_y, e_r):
                        continue
                    m00 += wv
                    m10 += wv * j
                    m01 += wv * i
                    area += 1.0
            if m00 <= 0.0:
                break
            nx = m10 / m00
            ny = m01 / m00
            shift = (nx - ex) ** 2 + (ny - ey) ** 2
            ex = nx
            ey = ny
            if shift < 1e-4:  # 0.01 px: the thresholded centroid barely depends on the disk
                break
        if d2max[k] > 0.0 and area > 0:
            fx, fy = _fit_profile(
                img,
                ex,
                ey,
                sg,
                contrast,
                bg,
                prof[k],
                dprof[k],
                d2max[k],
                c_x,
                c_y,
                e_x,
                e_y,
                e_r,
                gn_m,
                gn_b,
            )
            if (fx - ex) ** 2 + (fy - ey) ** 2 < 2.25:  # a fit that ran away: keep centroid
                ex = fx
                ey = fy
        # reported contrast: mean over the inner disc (0.6 r) at the centre found minus the
        # background; averaging ~25 px instead of the 3x3 peak keeps a noise peak on empty
        # background from passing for a faint marker
        rc2 = (0.6 * (rm - 2.0) / 1.5) ** 2
        rc2 = max(rc2, 1.0)
        si = 0.0
        ni = 0
        for i in range(max(int(ey) - ri, 0), min(int(ey) + ri + 2, h)):
            ja, jb = _span(ex, i - ey, rc2, max(int(ex) - ri, 0), min(int(ex) + ri + 1, w - 1))
            for j in range(ja, jb + 1):
                if (j - ex) ** 2 + (i - ey) ** 2 <= rc2:
                    si += sg * img[i, j]
                    ni += 1
        if ni > 0:
            contrast = si / ni - bg
        out[k, X] = ex
        out[k, Y] = ey
        out[k, CONTRAST] = contrast
        out[k, NOISE] = noise
        out[k, AREA] = area
        out[k, OK] = 1.0 if area > 0 else 0.0


EMPTY = np.zeros(0, np.float64)
NO_PROFILE = (np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))  # centroid only


@numba.njit(cache=True, nogil=True, inline="always")
def _solve4(m, b):
    """Solve the 4x4 system m x = b in place (Gaussian elimination, partial pivoting);
    returns False when singular."""
    for c in range(4):
        piv = c
        for r in range(c + 1, 4):
            if abs(m[r, c]) > abs(m[piv, c]):
                piv = r
        if abs(m[piv, c]) < 1e-12:
            return False
        if piv != c:
            for q in range(4):
                m[c, q], m[piv, q] = m[piv, q], m[c, q]
            b[c], b[piv] = b[piv], b[c]
        for r in range(c + 1, 4):
            f = m[r, c] / m[c, c]
            for q in range(c, 4):
                m[r, q] -= f * m[c, q]
            b[r] -= f * b[c]
    for c in range(3, -1, -1):
        acc = b[c]
        for q in range(c + 1, 4):
            acc -= m[c, q] * b[q]
        b[c] = acc / m[c, c]
    return True


@numba.njit(cache=True, nogil=True)
def _fit_profile(img, cx, cy, sg, amp, bg, tab, dtab, d2max, c_x, c_y, e_x, e_y, e_r, m, b):
    """Gauss-Newton on (cx, cy, A, B) of sg*img = B + A E(d^2) over the pixels within d2max
    (tables over d^2, linear interpolation: no erfc/exp per pixel). At most 2 iterations from
    the centroid (it starts < 0.5 px off; a third moved the RMS by < 0.005 px).
    m (4x4), b (4): the caller's workspace (no allocation per marker)."""
    h, w = img.shape
    nb = tab.shape[0] - 1
    inv = nb / d2max
    rr = math.sqrt(d2max)
    ocx = cx
    ocy = cy
    for _it in range(2):
        # upper triangle of J^T J (J = [gx, gy, e, 1]) and J^T r
        sxx = sxy = sxe = sx1 = syy = sye = sy1 = see = se1 = s11 = 0.0
        bx = by = be = b1 = 0.0
        i0 = max(int(math.floor(cy - rr)), 0)
        i1 = min(int(math.ceil(cy + rr)), h - 1)
        j0 = max(int(math.floor(cx - rr)), 0)
        j1 = min(int(math.ceil(cx + rr)), w - 1)
        npx = 0
        chk = _contested(ocx, ocy, cx, cy, rr, c_x, c_y, e_x, e_y, e_r)
        for i in range(i0, i1 + 1):
            dy = i - cy
            ja, jb = _span(cx, dy, d2max, j0, j1)
            for j in range(ja, jb + 1):
                dx = j - cx
                d2 = dx * dx + dy * dy
                if d2 >= d2max:
                    continue
                if chk and _excluded(j, i, ocx, ocy, c_x, c_y, e_x, e_y, e_r):
                    continue
                u = d2 * inv
                t = int(u)
                f = u - t
                e = tab[t] * (1.0 - f) + tab[t + 1] * f
                de = dtab[t] * (1.0 - f) + dtab[t + 1] * f
                r = sg * img[i, j] - (bg + amp * e)
                gx = -2.0 * amp * de * dx  # d model / d cx
                gy = -2.0 * amp * de * dy
                sxx += gx * gx
                sxy += gx * gy
                sxe += gx * e
                sx1 += gx
                syy += gy * gy
                sye += gy * e
                sy1 += gy
                see += e * e
                se1 += e
                s11 += 1.0
                bx += gx * r
                by += gy * r
                be += e * r
                b1 += r
                npx += 1
        if npx < 12:
            return ocx, ocy
        m[0, 0], m[0, 1], m[0, 2], m[0, 3] = sxx, sxy, sxe, sx1
        m[1, 0], m[1, 1], m[1, 2], m[1, 3] = sxy, syy, sye, sy1
        m[2, 0], m[2, 1], m[2, 2], m[2, 3] = sxe, sye, see, se1
        m[3, 0], m[3, 1], m[3, 2], m[3, 3] = sx1, sy1, se1, s11
        b[0], b[1], b[2], b[3] = bx, by, be, b1
        if not _solve4(m, b):
            return ocx, ocy
        cx += b[0]
        cy += b[1]
        amp += b[2]
        bg += b[3]
        if amp <= 0.0:
            return ocx, ocy
        # after a step under 0.05 px the next one moves the centre by ~0.001 px (Gauss-Newton
        # converges quadratically here): the second iteration only where the centroid was off
        # (low contrast/noise). RMS unchanged to 1e-5 px on bench/tracking.py's four scenes;
        # half the fit's cost on clean frames.
        if b[0] * b[0] + b[1] * b[1] < 2.5e-3:
            break
    return cx, cy
