"""The samples a comparison works on: model state, tracked leaves, events, electrical samples.

Rows are plain floats in SI units; invalid measurements are NaN. `leaf_lab.compare.ingest` fills
this from messages, tests fill it from synthetic series directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from leaf_lab.compare.series import Series

LEAF_COLUMNS = ("theta_n", "theta_a", "yc_n", "yc_a")
EVENT_COLUMNS = ("kind", "charge", "energy", "load")


@dataclass
class CompareData:
    # model: lamina angles theta_E, centre heights y_c, gap, artificial phi, and the gap the
    # TENG sees (0 in contact, else max(gap, 0): what the virtual electrometer is driven by)
    model: Series = field(
        default_factory=lambda: Series(LEAF_COLUMNS + ("gap", "phi_a", "teng_gap"))
    )
    # measured: tracked lamina angles, y_c, the gap compared with the model's (see
    # CompareConfig.gap_source), artificial phi derived from the pose, the tracker's separation
    measured: Series = field(
        default_factory=lambda: Series(LEAF_COLUMNS + ("sep", "phi_a", "sep_raw"))
    )
    # contact events (kind: 0 impact, 1 separation; charge/energy NaN where not given)
    model_events: Series = field(default_factory=lambda: Series(EVENT_COLUMNS))
    electrical_events: Series = field(default_factory=lambda: Series(EVENT_COLUMNS))
    # the model's predicted transferred charge Q(t) (/model/electrical, quantity charge)
    model_charge: Series = field(default_factory=lambda: Series(("q",)))
    # electrometer samples of `electrical_quantity`, with their sample period
    voltage: Series = field(default_factory=lambda: Series(("v", "dt")))
    # How far the electrometer's events are complete (before compare/window.py's
    # EVENT_LOOKAHEAD_S): the last sample of the newest SampleBlock (any quantity) whose events
    # have all arrived. A block counts the events its publisher sent before it
    # (SampleBlock.events_published; the ones its samples complete go first): it vouches only
    # once the events up to that count are here (ingest.add_sample_block); a block without the
    # count (older bags: events published after their block) vouches for its first sample.
    electrometer_complete_s: float = float("-inf")
    electrometer_blocks: int = 0  # SampleBlocks taken (any quantity): an electrometer publishes
    electrical_next_index: int = 0  # 1 + the highest ContactEvent.index taken from it
    # events_published of the first block taken: the events sent before it (before this node
    # subscribed, or in flight) are not waited for
    electrical_first_count: int | None = None
    electrical_pending_blocks: list = field(default_factory=list)  # (count, vouched stamp)
    # the newest electrical window end a published window used (live) and the events that
    # arrived stamped at or before it: a window published without them (never silent)
    electrical_used_end_s: float = float("-inf")
    late_electrical_events: int = 0
    model_event_messages: int = 0  # 0: derive the model's contacts from its gap instead
    electrical_event_messages: int = 0
    # stamp at which the model's current run began (its latest reset: t_model_s restarted);
    # model samples and events from before it are dropped, the report's time axis starts here
    run_start_s: float = float("nan")
    last_t_model_s: float = float("-inf")
    # header.frame_id of the model's states: /model/electrical blocks of another frame are
    # another sim's (the virtual rig's world published there before its remap) and are dropped
    model_frame: str | None = None
    electrical_pending: list = field(default_factory=list)  # blocks before the first state
    foreign_electrical_blocks: int = 0
    model_invalid_states: int = 0  # HybridState.valid false (outside the model's range)
    # the fallback TENG prediction, extended incrementally (compare/episodes.py teng_prediction)
    teng_cache: dict | None = None
    # final predicted charges per contact onset (compare/episodes.py model_episodes)
    charge_cache: dict = field(default_factory=dict)
