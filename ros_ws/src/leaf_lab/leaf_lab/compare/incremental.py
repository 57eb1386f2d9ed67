"""Contact transitions of a growing gap series, extended by the new rows only.

The live node builds the episodes of the whole run at every tick (compare/episodes.py: a window
must see the episodes the whole run has); leaf_common.contacts.gap_transitions over the whole
run made that tick O(run length), Python per crossing included. A transition at a sample whose
state (contact / apart) is known depends only on the samples up to it, so the transitions found
up to the last known-state sample of one call are final: the next call runs gap_transitions
from that sample on, over the new rows, and appends. The result is the very list the one pass
over the whole series gives (same samples, same arithmetic): tests/unit/leaf_lab/compare
/test_compare_incremental.py checks it against the one pass on cuts anywhere.
"""

from __future__ import annotations

import math

import numpy as np

from leaf_common.contacts import Episode, episodes, gap_transitions


def transitions(
    cache: dict, t: np.ndarray, gap: np.ndarray, contact_gap_m: float, hysteresis_m: float
) -> list[tuple[float, str]]:
    """gap_transitions(t, gap, ...) of the whole series, reusing `cache` (a dict kept by the
    caller per series, empty at first) when the series only grew since the last call."""
    key = (contact_gap_m, hysteresis_m)
    n = len(t)
    j0 = cache.get("j0")
    if not (
        j0 is not None
        and cache["key"] == key
        and cache["n"] <= n
        and t[0] == cache["t_first"]
        and t[j0] == cache["t_j0"]
        and t[cache["n"] - 1] == cache["t_last"]
    ):
        # first call, other thresholds, or the rows before the cached end changed (a restarted
        # run, a row inserted out of order): from the start (a new generation: what was built
        # on the old transitions, episodes_of's cut, no longer holds)
        j0, done = 0, []
        cache["gen"] = cache.get("gen", 0) + 1
    else:
        done = cache["trans"]
    new = gap_transitions(t[j0:], gap[j0:], contact_gap_m, hysteresis_m)
    out = done + new
    if n:
        # the next call starts at the last sample of known state: everything up to it is final
        release = contact_gap_m + hysteresis_m
        g, tt = gap[j0:], t[j0:]
        known = np.flatnonzero(
            np.isfinite(g) & np.isfinite(tt) & ((g <= contact_gap_m) | (g > release))
        )
        j_next = j0 + int(known[-1]) if len(known) else j0
        cache.update(
            key=key,
            j0=j_next,
            n=n,
            t_first=t[0],
            t_j0=t[j_next],
            t_last=t[n - 1],
            trans=out,
        )
    return list(out)


def episodes_of(
    cache: dict, trans: list[tuple[float, str]], merge_gap_s: float, stamp: object
) -> list[Episode]:
    """leaf_common.contacts.episodes(trans, merge_gap_s) of a growing transition list, reusing
    `cache` (a dict per source, empty at first). `stamp` identifies the list's prefix: equal
    stamps promise that the transitions before the cached cut are unchanged (the caller's
    generation of its transitions).

    The cut: the transition after a closed episode (release seen) that this pass kept. Only
    the transition right after a release can re-open its episode (a bounce less than
    merge_gap_s later pops it); an episode that survived it is final, the rule's state there is
    "apart" with nothing before looked at again, so episodes() over the transitions from the
    cut on, indices shifted, gives the rest: the very list of one pass
    (tests/unit/leaf_lab/compare/test_compare_incremental.py checks it on random transition
    sequences)."""
    k = cache.get("k", 0)
    if not (
        cache.get("key") == (merge_gap_s, stamp)
        and k <= len(trans)
        and (k == 0 or trans[k - 1] == cache["before_cut"])
    ):
        cache.clear()
        cache.update(key=(merge_gap_s, stamp), k=0, final=[], before_cut=None)
        k = 0
    tail = episodes(trans[k:], merge_gap_s)
    if k:
        tail = [
            Episode(
                e.onset_s,
                e.release_s,
                e.bounces,
                e.onset_index + k if e.onset_index >= 0 else -1,
                e.release_index + k if e.release_index >= 0 else -1,
            )
            for e in tail
        ]
    out = cache["final"] + tail
    # the latest cut in the tail
    cut, n_final = -1, 0
    for j, e in enumerate(tail):
        r = e.release_index
        if r >= 0 and math.isfinite(e.release_s) and r + 1 < len(trans):
            cut, n_final = r + 1, j + 1
    if cut > 0:
        cache["final"] = cache["final"] + tail[:n_final]
        cache["k"], cache["before_cut"] = cut, trans[cut - 1]
    return out
