"""What the live comparison took of its inputs, and what it lost.

compare_node counts, per input topic, the messages it took and the ones it can tell it lost:
gaps in the publishers' sequence numbers (the middleware's message info; a history overflowed by
a node seconds behind shows up there too) and the middleware's own message_lost count
(leaf_bag.loss, the recorder's accounting). It writes them into summary.json (`live.inputs`)
and publishes them latched on /compare/intake, which the recorder keeps; analyze reads the last
one back and puts it beside what the bag holds (`live_vs_offline.inputs`), so that a whole run
analyze cannot reproduce is explained by the inputs that differed, never silently.
"""

from __future__ import annotations

import json
import struct

import numpy as np

from leaf_bag.loss import TopicLoss

INTAKE_TOPIC = "/compare/intake"
_STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte CDR encapsulation


def cdr_stamp_ns(raw: bytes) -> int | None:
    """header.stamp [ns] of a serialized message whose first field is a std_msgs/Header (every
    input of the comparison); None for bytes too short to hold one."""
    if len(raw) < 12:
        return None
    sec, nanosec = _STAMP.unpack_from(raw, 4)
    return sec * 1_000_000_000 + nanosec


class Intake:
    """Per-topic TopicLoss of the live node's subscriptions."""

    def __init__(self, topics: list[str]) -> None:
        self.topics = {t: TopicLoss() for t in topics}
        self.publishers = {t: 1 for t in topics}  # refreshed by the node (graph queries)
        self.bad = {t: 0 for t in topics}  # messages that could not be read (raw intake)
        # oldest and newest header stamp taken [ns]: analyze counts the bag's messages before,
        # within and after this span (a subscription that matched late misses the first ones)
        self.span: dict[str, list[int]] = {}
        # electrometer events that arrived after a published window had covered their time
        # (set by the node from CompareData.late_electrical_events)
        self.late_electrical_events = 0

    def observe(self, topic: str, info: dict | None, stamp_ns: int | None = None) -> int:
        """One message taken; returns the sequence gap it reveals (0 if none)."""
        if stamp_ns is not None:
            span = self.span.get(topic)
            if span is None:
                self.span[topic] = [stamp_ns, stamp_ns]
            elif stamp_ns < span[0]:
                span[0] = stamp_ns
            elif stamp_ns > span[1]:
                span[1] = stamp_ns
        seq = info.get("publication_sequence_number", 0) if info else 0
        return self.topics[topic].observe(int(seq or 0), self.publishers[topic])

    def middleware_lost(self, topic: str, total: int) -> None:
        self.topics[topic].middleware_lost = int(total)

    def lost(self) -> int:
        return sum(t.sequence_gaps + t.middleware_lost for t in self.topics.values())

    def as_dict(self) -> dict[str, dict[str, int]]:
        out = {}
        for name, t in sorted(self.topics.items()):
            first, newest = self.span.get(name, (None, None))
            out[name] = dict(
                t.as_dict(),
                unreadable=self.bad[name],
                first_stamp_ns=first,
                newest_stamp_ns=newest,
            )
        return out

    def to_json(self, final: bool) -> str:
        doc = {
            "final": final,
            "inputs": self.as_dict(),
            "late_electrical_events": self.late_electrical_events,
        }
        return json.dumps(doc, sort_keys=True)


def compare_with_bag(
    live: dict | None,
    bag_stamps: dict[str, np.ndarray],
    recorder_loss: dict[str, dict],
    run_start_ns: dict[str, int] | None = None,
) -> tuple[dict, list[str]]:
    """(per topic: the live node's counts beside the bag's, sentences naming each difference).

    live: the last /compare/intake document of the bag (None: the bag has none); bag_stamps:
    the header stamps [ns] of the bag's messages per topic. The bag's messages are counted
    before, within and after the span of stamps the live node took: a message the recorder has
    and the live node did not (or the reverse) means analyze computed from other inputs than
    the live node, said here instead of a silently different result. run_start_ns: per topic,
    a stamp before which both sides drop the messages (the model's topics before its latest
    reset): the bag's messages before it are not counted as missed live."""
    rows: dict[str, dict] = {}
    notes: list[str] = []
    if live is None:
        return rows, ["the bag has no /compare/intake: what the live node took is unknown"]
    final = bool(live.get("final"))
    if not final:
        notes.append(
            "the bag's last /compare/intake is from before the live node's stop (the recorder "
            "stopped first): messages stamped after its newest count are not compared"
        )
    late = live.get("late_electrical_events", 0)
    if late:
        notes.append(
            f"/electrometer/events: {late} event(s) reached the live node after a window it "
            "published had covered their time: those live windows lack them, the bag has them"
        )
    for topic, got in sorted(live.get("inputs", {}).items()):
        rec = recorder_loss.get(topic, {})
        stamps = np.asarray(bag_stamps.get(topic, ()), dtype=np.int64)
        first, newest = got.get("first_stamp_ns"), got.get("newest_stamp_ns")
        received = got.get("received", 0)
        if first is None:
            before, within, after = 0, 0, len(stamps)
        else:
            before = int(np.count_nonzero(stamps < first))
            after = int(np.count_nonzero(stamps > newest))
            within = len(stamps) - before - after
            if run_start_ns and topic in run_start_ns:  # dropped by both: not a difference
                before -= int(np.count_nonzero(stamps < min(first, run_start_ns[topic])))
        row = {
            "live_received": received,
            "live_lost": got.get("sequence_gaps", 0) + got.get("middleware_lost", 0),
            "live_unreadable": got.get("unreadable", 0),
            "bag_messages": len(stamps),
            "bag_before_live": before,
            "bag_within_live": within,
            "bag_after_live": after,
            "recorder_lost": rec.get("sequence_gaps", 0) + rec.get("middleware_lost", 0),
        }
        rows[topic] = row
        if row["live_lost"]:
            notes.append(
                f"{topic}: the live node lost {row['live_lost']} message(s) (sequence gaps, "
                "middleware)"
            )
        if row["recorder_lost"]:
            notes.append(f"{topic}: the recorder lost {row['recorder_lost']} message(s)")
        if row["live_unreadable"]:
            notes.append(f"{topic}: {row['live_unreadable']} message(s) unreadable live")
        if before:
            notes.append(
                f"{topic}: the bag holds {before} message(s) stamped before the first the live "
                "node took (its subscription had not yet matched): the windows over that time "
                "and the whole run were computed live without them"
            )
        if within != received and first is not None:
            diff = within - received
            notes.append(
                f"{topic}: within the stamps the live node took, the bag holds {abs(diff)} "
                + ("message(s) it did not take" if diff > 0 else "message(s) fewer than it took")
            )
        if after and final:
            notes.append(
                f"{topic}: the bag holds {after} message(s) stamped after the newest the live "
                "node took"
            )
    return rows, notes
