"""Contact episodes: one meaning of "a contact" for the model, the tracker and the electrometer.

A contact episode is the interval in which the two laminae touch: it begins at its onset (the
impact) and ends at its release (the separation). The three sources see it differently:

* the model reports impact and separation events (``/model/contacts``) at the zero crossings of
  its gap;
* the tracker gives a gap, which enters contact when it falls to ``contact_gap_m`` or below and is
  apart again once it exceeds ``contact_gap_m + hysteresis_m`` (:func:`gap_transitions`);
* the electrometer shows a spike at the impact and one of the opposite sign at the release; the
  detector names them by polarity (impact / separation events).

All three become a time-ordered list of transitions ``(t, kind)`` and then episodes by the very
same rule (:func:`episodes`): a release followed by a new onset less than ``merge_gap_s`` later
is a bounce, and the two touches are one episode (the model's rebound 10-13 ms after an impact,
which the electrical signal shows as one spike, is the case that made this rule necessary). An
onset while already in contact (a release not seen) or a release while apart (an onset not
seen) is handled the same way on every source, see :func:`episodes`.

Episodes are matched one to one, onset to onset and release to release, within a tolerance
(:func:`match_times`, :func:`match_episodes`), after removing each source's own delay (the median
offset of a first matching, estimated separately for onsets and releases: a gap threshold above
zero sees the onset early and the release late).

No rclpy, no message types: leaf_lab's comparison, leaf_sim and leaf_electrometer can all use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from leaf_common.errors import CommonError

IMPACT, SEPARATION = "impact", "separation"
# A release followed by a re-contact within this time is a bounce of one episode [s]. The
# model's rebound re-contacts 10-13 ms after the impact; the laminae's own flapping (5-7 Hz)
# parts them for >= 70 ms: 30 ms separates the two with margin on both sides.
MERGE_GAP_S = 0.03


@dataclass(frozen=True)
class Episode:
    onset_s: float  # NaN: the data began in contact (onset not seen)
    release_s: float  # NaN: still in contact at the end of the data (release not seen)
    bounces: int = 0  # re-contacts merged into this episode
    onset_index: int = -1  # index of the onset transition in the input (-1: none)
    release_index: int = -1  # index of the release transition in the input (-1: none)

    @property
    def dwell_s(self) -> float:
        """Time in contact (NaN when onset or release was not seen)."""
        return self.release_s - self.onset_s


def gap_transitions(
    t: np.ndarray, gap: np.ndarray, contact_gap_m: float, hysteresis_m: float
) -> list[tuple[float, str]]:
    """(time, kind) of the gap entering contact and leaving it.

    The hysteresis decides *that* a transition happened: contact once the gap is at or below
    contact_gap_m after having been above contact_gap_m + hysteresis_m, apart once it exceeds
    contact_gap_m + hysteresis_m after contact (tracking noise around one level is no event).
    The *time* is where the gap crosses contact_gap_m (linear interpolation between the samples
    around it): for the onset the crossing just before the first sample in contact, for the
    release the crossing just after the last sample in contact, so that an opening gap is not
    dated when it has already opened by the hysteresis. Non-finite gaps (invalid frames) are
    skipped. The state is unknown until the gap is clearly on one side, so a series that starts
    in contact has no onset (and one that starts apart no release)."""
    if contact_gap_m < 0 or hysteresis_m < 0:
        raise CommonError(
            f"contact_gap_m={contact_gap_m}, hysteresis_m={hysteresis_m}: both must be >= 0"
        )
    t = np.asarray(t, float)
    gap = np.asarray(gap, float)
    ok = np.isfinite(gap) & np.isfinite(t)
    t, gap = t[ok], gap[ok]
    release = contact_gap_m + hysteresis_m
    state = np.where(gap <= contact_gap_m, 1, np.where(gap > release, 0, -1))  # -1: in between
    known = np.flatnonzero(state >= 0)
    if len(known) < 2:
        return []
    s = state[known]
    out = []
    for i in np.flatnonzero(s[1:] != s[:-1]) + 1:
        k = known[i]
        if s[i] == 1:  # first sample in contact is k; the level was crossed in (k-1, k]
            out.append((_crossing(t, gap, k - 1, contact_gap_m), IMPACT))
        else:  # last sample in contact is known[i-1]; crossed in [j, j+1)
            out.append((_crossing(t, gap, known[i - 1], contact_gap_m), SEPARATION))
    return out


def _crossing(t: np.ndarray, gap: np.ndarray, j: int, level: float) -> float:
    """Time at which the gap passes `level` between samples j and j+1 (linear)."""
    g0, g1 = gap[j], gap[j + 1]
    frac = 0.0 if g0 == g1 else float(np.clip((level - g0) / (g1 - g0), 0.0, 1.0))
    return float(t[j] + frac * (t[j + 1] - t[j]))


def episodes(
    transitions: list[tuple[float, str]], merge_gap_s: float = MERGE_GAP_S
) -> list[Episode]:
    """Contact episodes from time-ordered (time, kind) transitions of one source.

    Rules (the same for every source):
    * impact while apart: an onset; separation while in contact: the release;
    * an onset less than merge_gap_s after the previous release: a bounce, the episode goes on;
    * a separation while apart (its impact not seen): if the previous release is less than
      merge_gap_s earlier, the contact went on (the bounce's re-contact was not seen) and this is
      the episode's release; otherwise an episode whose onset is unknown (NaN);
    * an impact while in contact (a release not seen): less than merge_gap_s after the onset it
      is a bounce; otherwise the open episode ends with an unknown release and a new one begins.
    """
    if merge_gap_s < 0:
        raise CommonError(f"merge_gap_s={merge_gap_s} must be >= 0")
    out: list[Episode] = []
    onset = math.nan
    onset_i = -1
    bounces = 0
    in_contact = False
    last_onset_t = -math.inf
    for i, (t, kind) in enumerate(transitions):
        if kind == IMPACT:
            if in_contact:
                if t - last_onset_t < merge_gap_s:
                    bounces += 1
                else:
                    out.append(Episode(onset, math.nan, bounces, onset_i, -1))
                    onset, onset_i, bounces = t, i, 0
                last_onset_t = t
                continue
            if out and math.isfinite(out[-1].release_s) and t - out[-1].release_s < merge_gap_s:
                prev = out.pop()  # a bounce: re-open the previous episode
                onset, onset_i, bounces = prev.onset_s, prev.onset_index, prev.bounces + 1
            else:
                onset, onset_i, bounces = t, i, 0
            in_contact, last_onset_t = True, t
        elif kind == SEPARATION:
            if in_contact:
                out.append(Episode(onset, t, bounces, onset_i, i))
                in_contact = False
                continue
            if out and math.isfinite(out[-1].release_s) and t - out[-1].release_s < merge_gap_s:
                prev = out.pop()
                out.append(Episode(prev.onset_s, t, prev.bounces + 1, prev.onset_index, i))
            else:
                out.append(Episode(math.nan, t, 0, -1, i))
        else:
            raise CommonError(f"transition kind {kind!r}: expected {IMPACT!r} or {SEPARATION!r}")
    if in_contact:
        out.append(Episode(onset, math.nan, bounces, onset_i, -1))
    return out


def match_times(a: np.ndarray, b: np.ndarray, tolerance_s: float) -> list[tuple[int, int]]:
    """Pairs (i, j) with |a[i] - b[j]| <= tolerance_s, each time used at most once: the largest
    possible number of pairs, and among those the smallest total time difference (min-cost
    assignment, an out-of-tolerance pair costing more than all in-tolerance pairs together).
    Solved per cluster of times closer than the tolerance. NaN times never match."""
    if not tolerance_s > 0:
        raise CommonError(f"match tolerance {tolerance_s} s must be > 0")
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    # plain Python for the sort and the clusters: the live comparison matches four lists of a
    # few times per window, 20 windows a second, where numpy's per-call cost was the whole cost
    # (the same order: a stable sort of a's finite times followed by b's)
    items = [(t, 0, i) for i, t in enumerate(a.tolist()) if math.isfinite(t)]
    n_a = len(items)
    items += [(t, 1, j) for j, t in enumerate(b.tolist()) if math.isfinite(t)]
    if n_a == 0 or n_a == len(items):
        return []
    items.sort(key=lambda it: it[0])
    pairs: list[tuple[int, int]] = []
    c0 = 0
    for c1 in range(1, len(items) + 1):
        if c1 < len(items) and items[c1][0] - items[c1 - 1][0] <= tolerance_s:
            continue
        cluster = items[c0:c1]
        c0 = c1
        n_b = sum(it[1] for it in cluster)
        if n_b == 0 or n_b == len(cluster):
            continue  # one side only
        if len(cluster) == 2:
            # one time of each side (the usual cluster): the assignment is that pair, if close
            (ta, _, i), (tb, _, j) = cluster if cluster[0][1] == 0 else cluster[::-1]
            if abs(ta - tb) <= tolerance_s:
                pairs.append((i, j))
            continue
        ia = np.array([it[2] for it in cluster if it[1] == 0])
        ib = np.array([it[2] for it in cluster if it[1] == 1])
        dist = np.abs(a[ia][:, None] - b[ib][None, :])
        big = 1.0 + tolerance_s * (len(ia) + len(ib))
        rows, cols = linear_sum_assignment(np.where(dist <= tolerance_s, dist, big))
        pairs += [
            (int(ia[r]), int(ib[c])) for r, c in zip(rows, cols) if dist[r, c] <= tolerance_s
        ]
    return sorted(pairs)


@dataclass
class EpisodeMatch:
    """Result of matching a measured source's episodes against the model's."""

    onset_pairs: list[tuple[int, int]]  # (model episode, measured episode) by onset
    release_pairs: list[tuple[int, int]]  # the same by release
    onset_offset_s: float  # measured onset - model onset, removed before matching (median)
    release_offset_s: float

    def matched_model(self) -> set[int]:
        return {i for i, _ in self.onset_pairs} | {i for i, _ in self.release_pairs}


def _median_offset(a: np.ndarray, b: np.ndarray, search_s: float) -> float:
    pairs = match_times(a, b, search_s)
    if not pairs:
        return 0.0
    return float(np.median([b[j] - a[i] for i, j in pairs]))


def match_episodes(
    model: list[Episode], measured: list[Episode], tolerance_s: float, offset_search_s: float = 0.0
) -> EpisodeMatch:
    """Onsets matched to onsets and releases to releases, one to one within tolerance_s.

    With offset_search_s > 0, a first matching within that wider range gives the measured
    source's median delay (onsets and releases separately: a spike at the gap's opening, a gap
    threshold above zero, a camera's exposure each date an event differently); the final
    matching is done with that delay removed, within tolerance_s. The offsets are returned."""
    return match_episode_times(
        np.array([e.onset_s for e in model], float),
        np.array([e.release_s for e in model], float),
        np.array([e.onset_s for e in measured], float),
        np.array([e.release_s for e in measured], float),
        tolerance_s,
        offset_search_s,
    )


def match_episode_times(
    mo: np.ndarray,
    mr: np.ndarray,
    so: np.ndarray,
    sr: np.ndarray,
    tolerance_s: float,
    offset_search_s: float = 0.0,
) -> EpisodeMatch:
    """match_episodes on the episodes' onset and release times (model mo, mr; measured so, sr;
    NaN for a missing one), for callers that hold them as arrays."""
    if not (tolerance_s > 0 and offset_search_s >= 0):
        raise CommonError(
            f"tolerance_s={tolerance_s} must be > 0, offset_search_s={offset_search_s} >= 0"
        )
    off_o = _median_offset(mo, so, offset_search_s) if offset_search_s > 0 else 0.0
    off_r = _median_offset(mr, sr, offset_search_s) if offset_search_s > 0 else 0.0
    return EpisodeMatch(
        match_times(mo, so - off_o, tolerance_s),
        match_times(mr, sr - off_r, tolerance_s),
        off_o,
        off_r,
    )
