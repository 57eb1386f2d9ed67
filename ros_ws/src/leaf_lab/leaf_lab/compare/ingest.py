"""Messages -> CompareData rows. Duck-typed (attribute access only): no message imports, so the
live node, `analyze` (deserialised bag messages) and tests share this exact translation."""

from __future__ import annotations

import math

import numpy as np

from leaf_lab.compare import raw_state
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData

IMPACT = 0  # leaf_interfaces/ContactEvent.IMPACT
SEPARATION = 1
SOURCE_ELECTRICAL = 2
# t_model_s falling by more than this between two states: the model was reset (a new run)
RESET_DROP_S = 0.1


def stamp_s(header) -> float:
    """Stamp in seconds, computed from integer nanoseconds so that a window end written into a
    header and read back (live node -> bag -> analyze) is bit-identical."""
    return (header.stamp.sec * 1_000_000_000 + header.stamp.nanosec) / 1e9


def round_to_stamp(t_s: float) -> float:
    """The float a header stamp of t_s reads back as (see stamp_s); NaN stays NaN."""
    return round(t_s * 1e9) / 1e9 if math.isfinite(t_s) else t_s


def measured_phi(pose, lever_m: float) -> float:
    """Chord angle phi of O->P from a tracked pose: P = C - l (cos theta, sin theta)."""
    xp = pose.x_c_m - lever_m * math.cos(pose.lamina_angle_rad)
    yp = pose.y_c_m - lever_m * math.sin(pose.lamina_angle_rad)
    return math.atan2(yp, xp)


def add_model_state(data: CompareData, msg) -> None:
    """leaf_interfaces/HybridState (a deserialized message); see add_model_fields."""
    add_model_fields(data, raw_state.fields_of(msg))


def add_model_raw(data: CompareData, raw: bytes) -> None:
    """A HybridState as CDR bytes (compare_node's raw subscription, analyze's bag): the same
    fields as add_model_state without building the message (compare/raw_state.py)."""
    add_model_fields(data, raw_state.read_hybrid_state(raw))


def add_model_fields(data: CompareData, s: raw_state.StateFields) -> None:
    """One model state. A state whose t_model_s went back (the model was reset: the virtual
    rig resets it twice at start-up) starts a new run: earlier model samples and events are
    another run's and are dropped, and the run's start (stamp - t_model_s) is kept as the
    report's time zero. States the model marks invalid are counted (summary.json inputs)."""
    t = s.stamp_ns / 1e9  # as stamp_s: from integer nanoseconds
    if not math.isfinite(data.run_start_s) or s.t_model_s < data.last_t_model_s - RESET_DROP_S:
        data.run_start_s = round_to_stamp(t - s.t_model_s)
        data.model.drop_before(data.run_start_s)
        data.model_events.drop_before(data.run_start_s)
        data.model_charge.drop_before(data.run_start_s)
    data.last_t_model_s = s.t_model_s
    if data.model_frame is None:
        data.model_frame = s.frame_id
        pending, data.electrical_pending = data.electrical_pending, []
        for block in pending:
            add_model_electrical(data, block)
    if not s.valid:
        data.model_invalid_states += 1
    gap = s.gap_m
    teng_gap = 0.0 if s.in_contact else max(gap, 0.0)
    data.model.append(
        t,
        s.natural_theta_e_rad,
        s.artificial_theta_e_rad,
        s.natural_y_c_m,
        s.artificial_y_c_m,
        gap,
        s.artificial_phi_rad,
        teng_gap,
    )


def _event_row(msg) -> tuple[float, float, float, float]:
    kind = 0.0 if msg.kind == IMPACT else 1.0
    return kind, msg.charge_c, msg.energy_j, msg.load_ohm


def add_model_contact(data: CompareData, msg) -> None:
    """leaf_interfaces/ContactEvent from the model. Events marked invalid (outside the model's
    validity) are counted as messages but are not contacts."""
    data.model_event_messages += 1
    t = stamp_s(msg.header)
    if not getattr(msg, "valid", True) or msg.kind not in (IMPACT, SEPARATION):
        return
    if math.isfinite(data.run_start_s) and t < data.run_start_s:
        return  # from the run before the latest reset
    data.model_events.append(t, *_event_row(msg))


def add_tracked_leaves(data: CompareData, msg, cfg: CompareConfig) -> None:
    """leaf_interfaces/TrackedLeaves; invalid poses / separation become NaN."""
    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    _add_tracked(
        data, stamp, msg.natural, msg.artificial, msg.separation_m, msg.separation_valid, cfg
    )


def add_tracked_leaves_raw(data: CompareData, raw: bytes, cfg: CompareConfig) -> None:
    """A TrackedLeaves as CDR bytes (compare_node's raw subscription, analyze's bag): the same
    row as add_tracked_leaves without building the message (compare/raw_state.py)."""
    f = raw_state.read_tracked_leaves(raw)
    _add_tracked(
        data, f.stamp_ns, f.natural, f.artificial, f.separation_m, f.separation_valid, cfg
    )


def _add_tracked(
    data: CompareData,
    stamp_ns: int,
    n,
    a,
    separation_m: float,
    separation_valid: bool,
    cfg: CompareConfig,
) -> None:
    nan = math.nan
    sep = separation_m if separation_valid else nan
    if cfg.gap_source == "pose":
        # the model's gap definition (leaf_sim assemble: (gamma_A - gamma_N) * r_ref)
        gap = (
            (a.chord_angle_rad - n.chord_angle_rad) * cfg.gap_ref_m
            if (a.valid and n.valid)
            else nan
        )
    else:
        gap = sep
    data.measured.append(
        stamp_ns / 1e9,  # as stamp_s: from the integer nanoseconds
        n.lamina_angle_rad if n.valid else nan,
        a.lamina_angle_rad if a.valid else nan,
        n.y_c_m if n.valid else nan,
        a.y_c_m if a.valid else nan,
        gap,
        measured_phi(a, cfg.lever_artificial_m) if a.valid else nan,
        sep,
    )


def add_electrical_event(data: CompareData, msg) -> None:
    """leaf_interfaces/ContactEvent from the electrometer. Its index (the publisher's running
    number) releases the blocks that waited for it (add_sample_block); an event stamped at or
    before an electrical window end already published is counted as late."""
    data.electrical_event_messages += 1
    t = stamp_s(msg.header)
    if t <= data.electrical_used_end_s:
        data.late_electrical_events += 1
    if msg.kind in (IMPACT, SEPARATION):
        data.electrical_events.append(t, *_event_row(msg))
    index = getattr(msg, "index", None)
    if index is not None and int(index) + 1 > data.electrical_next_index:
        data.electrical_next_index = int(index) + 1
        _release_blocks(data)


def _release_blocks(data: CompareData) -> None:
    """Blocks whose events have all arrived vouch for their samples (in order: one publisher's
    counts only grow)."""
    pending = data.electrical_pending_blocks
    have = max(data.electrical_next_index, data.electrical_first_count or 0)
    while pending and pending[0][0] <= have:
        _, vouched = pending.pop(0)
        data.electrometer_complete_s = max(data.electrometer_complete_s, vouched)


def add_model_electrical(data: CompareData, msg) -> None:
    """leaf_interfaces/SampleBlock on /model/electrical: the model's predicted TENG output; the
    charge blocks are kept (the predicted charge per contact and energy are read from them).
    Only blocks in the frame of the model's states: another sim publishing there (the virtual
    rig's world did, before its remap) would interleave a second Q(t) with the model's."""
    if msg.quantity != "charge" or not len(msg.values):
        return
    if data.model_frame is None:
        data.electrical_pending.append(msg)  # decided by the first model state
        return
    if getattr(msg.header, "frame_id", "") != data.model_frame:
        data.foreign_electrical_blocks += 1
        return
    q = np.asarray(msg.values, float)
    t = stamp_s(msg.header) + msg.sample_period_s * np.arange(len(q))
    if math.isfinite(data.run_start_s):
        keep = t >= data.run_start_s
        t, q = t[keep], q[keep]
    if len(t):
        data.model_charge.extend(t, q)


def add_sample_block(data: CompareData, msg, quantity: str = "voltage") -> None:
    """leaf_interfaces/SampleBlock of the given quantity (others are ignored). Every block
    (any quantity) dates how far the electrometer's events are complete
    (CompareData.electrometer_complete_s): its last sample, once the events_published events
    sent before it have arrived (one publisher, one reliable topic, in order: the event with
    index count - 1 here means every earlier one arrived or was lost, which the intake counts).
    The first block taken only sets where the count starts (the events sent before it may have
    gone out before this node subscribed: they never come). A block without the count (bags
    from before it existed, whose electrometer published a block's events after it) vouches
    for its first sample."""
    if len(msg.values):
        t0 = stamp_s(msg.header)
        data.electrometer_blocks += 1
        count = getattr(msg, "events_published", None)
        if count is None:
            data.electrometer_complete_s = max(data.electrometer_complete_s, t0)
        else:
            count = int(count)
            if data.electrical_first_count is None:
                # it vouches for nothing itself: events sent just before it may still be in
                # flight, and which of them will ever come is unknown
                data.electrical_first_count = count
            else:
                last = t0 + msg.sample_period_s * (len(msg.values) - 1)
                data.electrical_pending_blocks.append((count, last))
                _release_blocks(data)
    if msg.quantity != quantity or not len(msg.values):
        return
    v = np.asarray(msg.values, float)
    t = stamp_s(msg.header) + msg.sample_period_s * np.arange(len(v))
    data.voltage.extend(t, v, np.full(len(v), float(msg.sample_period_s)))
