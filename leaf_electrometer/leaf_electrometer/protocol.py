"""A replaying transport for protocol tests (PyMeasure's ``expected_protocol`` idea).

Each pair is (command written, reply or None). A command that differs from the next expected
one fails at once; pairs left unused fail in ``assert_all_used`` (called by the context manager).
"""

from __future__ import annotations

from collections.abc import Sequence

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.transport import parse_block


class ProtocolAdapter:
    def __init__(self, pairs: Sequence[tuple[str, str | bytes | None]]) -> None:
        self.pairs = list(pairs)
        self.pos = 0

    def _next(self, command: str) -> str | bytes | None:
        if self.pos >= len(self.pairs):
            raise AssertionError(f"unexpected command {command!r}: all pairs already used")
        want, reply = self.pairs[self.pos]
        if command != want:
            raise AssertionError(f"pair {self.pos}: expected {want!r}, got {command!r}")
        self.pos += 1
        return reply

    def write(self, command: str) -> None:
        reply = self._next(command)
        if reply is not None:
            raise AssertionError(f"{command!r} was written, but a reply {reply!r} is expected")

    def query(self, command: str) -> str:
        reply = self._next(command)
        if not isinstance(reply, str):
            raise AssertionError(f"{command!r} was queried but its pair has no text reply")
        return reply

    def query_block(self, command: str) -> bytes:
        reply = self._next(command)
        if not isinstance(reply, bytes):
            raise AssertionError(f"{command!r} was queried as a block but its reply is not bytes")
        return parse_block(reply)

    def close(self) -> None:
        pass

    def assert_all_used(self) -> None:
        if self.pos != len(self.pairs):
            raise AssertionError(
                f"{len(self.pairs) - self.pos} pair(s) unused, first {self.pairs[self.pos]!r}"
            )

    def __enter__(self) -> ProtocolAdapter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.assert_all_used()


class DeadTransport:
    """A transport whose link is gone (for tests of the error path)."""

    def write(self, command: str) -> None:
        raise InstrumentError("link down", link_lost=True)

    query = write  # type: ignore[assignment]
    query_block = write  # type: ignore[assignment]

    def close(self) -> None:
        pass
