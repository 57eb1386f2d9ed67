"""One-to-one matching of predicted and measured event times within a tolerance."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from leaf_lab.compare.errors import CompareError


def match_events(model_t: np.ndarray, measured_t: np.ndarray, tolerance_s: float
                 ) -> list[tuple[int, int]]:
    """Pairs (i_model, j_measured) with |model_t[i] - measured_t[j]| <= tolerance_s, each event
    used at most once: the largest possible number of pairs, and among those the smallest total
    time difference (min-cost assignment where an out-of-tolerance pair costs more than all
    in-tolerance pairs together). Solved per cluster of events closer than the tolerance."""
    if not tolerance_s > 0:
        raise CompareError(f"event tolerance {tolerance_s} s must be > 0")
    a = np.asarray(model_t, float)
    b = np.asarray(measured_t, float)
    if not len(a) or not len(b):
        return []
    times = np.concatenate([a, b])
    side = np.concatenate([np.zeros(len(a), int), np.ones(len(b), int)])
    index = np.concatenate([np.arange(len(a)), np.arange(len(b))])
    order = np.argsort(times, kind="stable")
    # a new cluster starts where consecutive events are further apart than the tolerance
    breaks = np.flatnonzero(np.diff(times[order]) > tolerance_s) + 1
    pairs: list[tuple[int, int]] = []
    for cluster in np.split(order, breaks):
        ia = index[cluster][side[cluster] == 0]
        ib = index[cluster][side[cluster] == 1]
        if not len(ia) or not len(ib):
            continue
        dist = np.abs(a[ia][:, None] - b[ib][None, :])
        big = 1.0 + tolerance_s * (len(ia) + len(ib))
        rows, cols = linear_sum_assignment(np.where(dist <= tolerance_s, dist, big))
        pairs += [(int(ia[r]), int(ib[c])) for r, c in zip(rows, cols)
                  if dist[r, c] <= tolerance_s]
    return sorted(pairs)


def precision_recall(model_t: np.ndarray, measured_t: np.ndarray, tolerance_s: float,
                     t0: float = -np.inf, t1: float = np.inf) -> tuple[float, float, int]:
    """(precision, recall, n_matched) of the events inside [t0, t1].

    Events up to one tolerance outside the window take part in the matching, so that a pair that
    straddles the window edge is not counted as a miss; only events inside are counted.
    precision = matched measured / measured, recall = matched model / model (NaN when the
    denominator is 0)."""
    a = np.asarray(model_t, float)
    b = np.asarray(measured_t, float)
    a = a[(a >= t0 - tolerance_s) & (a <= t1 + tolerance_s)]
    b = b[(b >= t0 - tolerance_s) & (b <= t1 + tolerance_s)]
    pairs = match_events(a, b, tolerance_s)
    a_in = (a >= t0) & (a <= t1)
    b_in = (b >= t0) & (b <= t1)
    matched_a = np.zeros(len(a), bool)
    matched_b = np.zeros(len(b), bool)
    for i, j in pairs:
        matched_a[i] = True
        matched_b[j] = True
    n_a, n_b = int(a_in.sum()), int(b_in.sum())
    precision = float((matched_b & b_in).sum() / n_b) if n_b else np.nan
    recall = float((matched_a & a_in).sum() / n_a) if n_a else np.nan
    return precision, recall, int((matched_b & b_in).sum())
