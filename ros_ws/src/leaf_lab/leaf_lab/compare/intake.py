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

from leaf_bag.loss import TopicLoss

INTAKE_TOPIC = "/compare/intake"


class Intake:
    """Per-topic TopicLoss of the live node's subscriptions."""

    def __init__(self, topics: list[str]) -> None:
        self.topics = {t: TopicLoss() for t in topics}
        self.publishers = {t: 1 for t in topics}  # refreshed by the node (graph queries)
        self.bad = {t: 0 for t in topics}  # messages that could not be read (raw intake)

    def observe(self, topic: str, info: dict | None) -> int:
        """One message taken; returns the sequence gap it reveals (0 if none)."""
        seq = info.get("publication_sequence_number", 0) if info else 0
        return self.topics[topic].observe(int(seq or 0), self.publishers[topic])

    def middleware_lost(self, topic: str, total: int) -> None:
        self.topics[topic].middleware_lost = int(total)

    def lost(self) -> int:
        return sum(t.sequence_gaps + t.middleware_lost for t in self.topics.values())

    def as_dict(self) -> dict[str, dict[str, int]]:
        return {
            name: dict(t.as_dict(), unreadable=self.bad[name])
            for name, t in sorted(self.topics.items())
        }

    def to_json(self, final: bool) -> str:
        return json.dumps({"final": final, "inputs": self.as_dict()}, sort_keys=True)


def compare_with_bag(
    live: dict | None, bag_counts: dict[str, int], recorder_loss: dict[str, dict]
) -> tuple[dict, list[str]]:
    """(per topic: the live node's counts beside the bag's, sentences naming each difference).

    live: the last /compare/intake document of the bag (None: the bag has none). A message the
    recorder has and the live node did not (or the reverse) means analyze computed from other
    inputs than the live node: said here instead of a silently different whole run."""
    rows: dict[str, dict] = {}
    notes: list[str] = []
    if live is None:
        return rows, ["the bag has no /compare/intake: what the live node took is unknown"]
    if not live.get("final"):
        notes.append(
            "the bag's last /compare/intake is from before the live node's stop (the recorder "
            "stopped first): its counts miss the messages of the run's last moments"
        )
    for topic, got in sorted(live.get("inputs", {}).items()):
        rec = recorder_loss.get(topic, {})
        row = {
            "live_received": got.get("received", 0),
            "live_lost": got.get("sequence_gaps", 0) + got.get("middleware_lost", 0),
            "live_unreadable": got.get("unreadable", 0),
            "bag_messages": bag_counts.get(topic, 0),
            "recorder_lost": rec.get("sequence_gaps", 0) + rec.get("middleware_lost", 0),
        }
        rows[topic] = row
        if row["live_lost"]:
            notes.append(
                f"{topic}: the live node lost {row['live_lost']} message(s) (sequence gaps, "
                "middleware); the bag may hold samples it did not have"
            )
        if row["recorder_lost"]:
            notes.append(
                f"{topic}: the recorder lost {row['recorder_lost']} message(s); the live node "
                "may have had samples the bag lacks"
            )
        if row["live_unreadable"]:
            notes.append(f"{topic}: {row['live_unreadable']} message(s) unreadable live")
        diff = row["bag_messages"] - row["live_received"]
        if diff and live.get("final"):
            more = "more" if diff > 0 else "fewer"
            notes.append(
                f"{topic}: the bag holds {abs(diff)} message(s) {more} than the live node took"
            )
    return rows, notes
