"""Core results -> ROS messages and diagnostics (node side: message types, no rclpy node
logic)."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

from leaf_electrometer.acquisition import SampleBlockData
from leaf_electrometer.detection import Event
from leaf_interfaces.msg import ContactEvent, SampleBlock

TERMINATORS = {"LF": "\n", "CR": "\r", "CRLF": "\r\n"}


def stamp(t: float) -> Time:
    sec = math.floor(t)
    return Time(sec=int(sec), nanosec=min(int((t - sec) * 1e9), 999_999_999))


def block_msg(block: SampleBlockData, events_published: int = 0) -> SampleBlock:
    msg = SampleBlock(
        source=block.source,
        quantity=block.quantity,
        unit=block.unit,
        sample_period_s=float(block.period_s),
        first_index=int(block.first_index),
        events_published=int(events_published),
    )
    msg.header.stamp = stamp(block.t0_s)
    msg.values = block.values.tolist()
    msg.flags = [] if block.flags is None else block.flags.tolist()
    return msg


def event_msg(ev: Event, index: int) -> ContactEvent:
    kind = ContactEvent.IMPACT if ev.kind == "impact" else ContactEvent.SEPARATION
    out = ContactEvent(
        kind=kind,
        source=ContactEvent.SOURCE_ELECTRICAL,
        index=index,
        relative_velocity_rad_s=math.nan,
        relative_velocity_mps=math.nan,
        charge_c=float(ev.charge_c),
        peak_value=float(ev.peak_value),
        peak_unit=ev.peak_unit,
        energy_j=float(ev.energy_j),
        load_ohm=float(ev.load_ohm),
        valid=bool(ev.measured),
    )
    out.header.stamp = stamp(ev.time_s)
    return out


def acquisition_status(acq) -> tuple[str, str, dict]:
    """Health of an acquisition for Diagnostics.publish: (level, message, values) --
    connected, rate, malformed/overflow counts, reconnects, gap."""
    st = acq.stats
    level = "ok" if st.connected else "error"
    if st.connected and (
        st.malformed or st.overflow or st.zero_check or st.zero_check_on or st.stamps_early
    ):
        level = "warn"
    outage = 0.0 if st.outage_since is None else acq.clock() - st.outage_since
    message = "connected" if st.connected else f"disconnected: {st.last_error}"
    if st.connected and (st.zero_check_on or st.zero_check):
        message = (
            f"zero check {'ON' if st.zero_check_on else 'was on'}: "
            f"{st.zero_check} readings flagged"
        )
    values = {
        "connected": st.connected,
        "readings_per_s": round(st.rate(), 2),
        "readings": st.readings,
        "malformed": st.malformed,
        "overflow": st.overflow,
        "zero_check": st.zero_check,
        "zero_check_on": st.zero_check_on,
        "identity": st.identity,
        "reconnects": st.reconnects,
        "link_gap_s": round(st.link_gap_s, 3),
        "outage_s": round(outage, 3),
        "outage_total_s": round(st.outage_total_s, 3),
        "events": st.events,
        "unmeasured": st.unmeasured,
        "sampled_fraction": round(st.sampled_fraction(), 4),
        "stamps_early": st.stamps_early,
        "stamp_early_max_ms": round(st.stamp_early_max_s * 1e3, 2),
        "last_error": st.last_error,
    }
    return level, message, values
