"""Loss accounting for a recording: sequence gaps and middleware-reported losses per topic.

DDS numbers each publisher's samples 1, 2, 3, ...; a gap in the numbers a subscription receives
is a message that was published and not recorded. rclpy's message info carries the publication
sequence number but not the publisher's identity, so with several publishers on one topic the
numbers are attributed to the stream they continue (exact for one publisher per topic, a
close estimate for several: see docs/bags.md).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

CUSTOM_DATA_KEY = "leaf_lab.loss"


@dataclass
class TopicLoss:
    received: int = 0
    sequence_gaps: int = 0  # messages missing between received sequence numbers
    middleware_lost: int = 0  # total reported by the rmw's message_lost event
    _streams: list[int] = field(default_factory=list)  # last sequence number per publisher

    def observe(self, sequence: int, publishers: int = 1) -> int:
        """Account one received message; returns the gap it reveals (0 if none).

        ``sequence`` <= 0 means the middleware does not provide numbers (nothing is counted).
        """
        self.received += 1
        streams = self._streams
        if streams and sequence == streams[0] + 1:  # the usual case, first
            streams[0] = sequence
            return 0
        if sequence <= 0:
            return 0
        for i, last in enumerate(streams):
            if sequence == last + 1:
                streams[i] = sequence
                return 0
        below = [i for i, last in enumerate(streams) if last < sequence]
        if len(streams) < max(1, publishers) or not below:
            # a publisher we have not heard from yet (or one that restarted its numbering)
            if len(streams) >= max(1, publishers) and streams:
                streams.pop(streams.index(max(streams)))
            streams.append(sequence)
            return 0
        i = max(below, key=lambda j: streams[j])
        gap = sequence - streams[i] - 1
        streams[i] = sequence
        self.sequence_gaps += gap
        return gap

    def restart(self) -> None:
        """Forget the streams (after a pause: the messages skipped then are not losses)."""
        self._streams.clear()

    def as_dict(self) -> dict[str, int]:
        return {
            "received": self.received,
            "sequence_gaps": self.sequence_gaps,
            "middleware_lost": self.middleware_lost,
        }


def to_custom_data(losses: dict[str, TopicLoss]) -> str:
    """JSON text stored under ``custom_data[leaf_lab.loss]`` of metadata.yaml."""
    return json.dumps({t: v.as_dict() for t, v in sorted(losses.items())}, sort_keys=True)


def from_custom_data(custom_data: dict[str, str]) -> dict[str, dict[str, int]]:
    return json.loads(custom_data.get(CUSTOM_DATA_KEY, "{}"))
