"""The tracker's per-frame bookkeeping as numba kernels: prediction, the validity tests of the
markers tracked by continuity, the lamina distance gates, the frame-edge test, collisions and
the state update (velocity, last seen, slowly followed references).

Why kernels: the same steps in numpy on six-element arrays were ~60 small array operations per
frame, and their call overhead (~2-4 us each on this machine) cost ~3x the refinement kernel
itself (bench/tracking.py, docs/tracking.md). The rules are those of tracker.py's docstring;
the rare paths (recovery of lost markers, joint re-acquisition) stay in Python.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .refine import AREA, CONTRAST, OK, X, Y


@numba.njit(cache=True, nogil=True)
def begin_frame(
    gap, reacquire_gap, max_search, search, x, y, vx, vy, valid, since, px, py, search0, tracked
):
    """Prediction of every marker (px, py), its search box (search0) and the indices of the
    markers valid in the previous frame (tracked[:count]); -> count. A gap of more than
    reacquire_gap frames invalidates every marker first (the motion in it is unknown)."""
    reset = gap > reacquire_gap
    nt = 0
    for k in range(x.shape[0]):
        since[k] += gap
        if reset:
            valid[k] = False
            vx[k] = 0.0
            vy[k] = 0.0
        px[k] = x[k] + gap * vx[k]
        py[k] = y[k] + gap * vy[k]
        search0[k] = min(search[k] + 2.0 * (gap - 1), max_search)
        if valid[k]:
            tracked[nt] = k
            nt += 1
    return nt


@numba.njit(cache=True, nogil=True, inline="always")
def _ratios(o, ref_c, ref_a):
    """(quality, contrast ratio, area ratio) of one kernel row against the references."""
    c_ratio = o[CONTRAST] / ref_c
    a = max(o[AREA], 1e-9)
    a_ratio = min(a / ref_a, ref_a / a)
    q = 0.0
    if o[OK] > 0:
        q = min(max(c_ratio, 0.0), 1.0) * min(max(a_ratio, 0.0), 1.0)
    return q, c_ratio, a_ratio


@numba.njit(cache=True, nogil=True)
def accept_tracked(
    tracked, out, px, py, search0, ref_c, ref_a, min_contrast, valid, quality, newx, newy
):
    """Validity of the markers tracked by continuity (contrast >= min_contrast x reference,
    area >= 1/4 of it, jump from the prediction <= 1.5 x the box); every other marker starts
    the frame invalid at its prediction."""
    for k in range(px.shape[0]):
        valid[k] = False
        quality[k] = 0.0
        newx[k] = px[k]
        newy[k] = py[k]
    for n in range(tracked.shape[0]):
        k = tracked[n]
        o = out[k]
        q, c_ratio, a_ratio = _ratios(o, ref_c[k], ref_a[k])
        jump = math.hypot(o[X] - px[k], o[Y] - py[k])
        quality[k] = q
        if o[OK] > 0 and c_ratio >= min_contrast and a_ratio >= 0.25 and jump <= 1.5 * search0[k]:
            valid[k] = True
            newx[k] = o[X]
            newy[k] = o[Y]


@numba.njit(cache=True, nogil=True)
def lamina_breaks(members, d_lo, d_hi, x, y, valid, new, bad):
    """bad[k] = True for valid markers that break their lamina's distance gates (d outside
    [d_lo, d_hi]: the shapes a lamina can take, identity.py): a member whose two pairs both
    fail; when a single pair fails between two present members, the newly found one (else
    both); when every pair fails, the newly found ones (else all three). members: (L, 3) base,
    centre, tip; d_lo, d_hi: (L, 3) the gates of the pairs (b, c), (c, t), (b, t)."""
    fail = np.zeros(3, np.bool_)
    for la in range(members.shape[0]):
        m0, m1, m2 = members[la, 0], members[la, 1], members[la, 2]
        v0, v1, v2 = valid[m0], valid[m1], valid[m2]
        if int(v0) + int(v1) + int(v2) < 2:
            continue
        any_fail = False
        for q in range(3):
            a = m0 if q != 1 else m1
            b = m1 if q == 0 else m2
            fail[q] = False
            if valid[a] and valid[b]:
                d = math.hypot(x[b] - x[a], y[b] - y[a])
                fail[q] = d < d_lo[la, q] or d > d_hi[la, q]
                any_fail = any_fail or fail[q]
        if not any_fail:
            continue
        # failed pairs per member: base in pairs 0, 2; centre in 0, 1; tip in 1, 2
        per0 = int(fail[0]) + int(fail[2])
        per1 = int(fail[0]) + int(fail[1])
        per2 = int(fail[1]) + int(fail[2])
        w0, w1, w2 = v0 and per0 >= 2, v1 and per1 >= 2, v2 and per2 >= 2
        nw = int(w0) + int(w1) + int(w2)
        if nw == 0:  # two present, their one pair fails: drop the new one, else both
            w0, w1, w2 = v0, v1, v2
            nw = 3  # "every present one", narrowed to the new ones below
        if nw == 3:
            n0, n1, n2 = w0 and new[m0], w1 and new[m1], w2 and new[m2]
            if n0 or n1 or n2:
                w0, w1, w2 = n0, n1, n2
        if w0:
            bad[m0] = True
        if w1:
            bad[m1] = True
        if w2:
            bad[m2] = True


@numba.njit(cache=True, nogil=True)
def finish_frame(
    gap,
    members,
    d_lo,
    d_hi,
    radius,
    height,
    width,
    out,
    px,
    py,
    valid,
    newx,
    newy,
    was_valid,
    x,
    y,
    vx,
    vy,
    lost,
    seen_x,
    seen_y,
    since,
    ref_c,
    ref_a,
    bad,
    last_x,
    last_y,
    last_since,
):
    """The frame's last checks, in this order: lamina distance gates (markers newly valid in
    this frame are the suspects), the disc wholly inside the frame (centre >= radius + 1 px from
    the edges: a cut disc's centroid moves inwards), two valid markers closer than the smaller
    radius (the weaker contrast is invalidated); a marker invalidated here is reported at its
    prediction. Then the state update: velocity from two valid frames (a lost marker coasts
    with a decaying velocity), lost counters, last seen, references followed by 2 % per frame
    (illumination drift, not flicker). was_valid (the previous frame's flags) becomes valid.
    last_x, last_y (L, 3), last_since (L): each lamina as last seen whole, frames since."""
    n = x.shape[0]
    for k in range(n):
        bad[k] = False
    if members.shape[0]:
        new = np.empty(n, np.bool_)
        for k in range(n):
            new[k] = valid[k] and not was_valid[k]
        lamina_breaks(members, d_lo, d_hi, newx, newy, valid, new, bad)
    for k in range(n):
        if not valid[k]:
            continue
        r = radius[k] + 1.0
        ox, oy = out[k, X], out[k, Y]
        inside = ox - r >= -0.5 and oy - r >= -0.5 and ox + r <= width - 0.5
        inside = inside and oy + r <= height - 0.5
        if bad[k] or not inside:
            valid[k] = False
            newx[k] = px[k]
            newy[k] = py[k]
    for a in range(n):
        for b in range(a + 1, n):
            if not (valid[a] and valid[b]):
                continue
            if math.hypot(newx[a] - newx[b], newy[a] - newy[b]) < min(radius[a], radius[b]):
                weaker = a if out[a, CONTRAST] < out[b, CONTRAST] else b
                valid[weaker] = False
                newx[weaker] = px[weaker]
                newy[weaker] = py[weaker]
    for k in range(n):
        if valid[k]:
            if was_valid[k]:
                vx[k] = (newx[k] - x[k]) / gap
                vy[k] = (newy[k] - y[k]) / gap
            else:
                vx[k] = 0.0
                vy[k] = 0.0
            lost[k] = 0
            seen_x[k] = newx[k]
            seen_y[k] = newy[k]
            since[k] = 0.0
            if out[k, OK] > 0:
                ref_c[k] += 0.02 * (out[k, CONTRAST] - ref_c[k])
                ref_a[k] += 0.02 * (out[k, AREA] - ref_a[k])
        else:
            vx[k] *= 0.9
            vy[k] *= 0.9
            lost[k] += 1
        x[k] = newx[k]
        y[k] = newy[k]
        was_valid[k] = valid[k]
    for la in range(members.shape[0]):
        whole = True
        for j in range(3):
            whole = whole and valid[members[la, j]]
        if whole:
            for j in range(3):
                last_x[la, j] = newx[members[la, j]]
                last_y[la, j] = newy[members[la, j]]
            last_since[la] = 0.0
        else:
            last_since[la] += gap
