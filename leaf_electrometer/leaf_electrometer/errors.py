"""The one exception type of leaf_electrometer (drivers, parsers, virtual instrument, sources)."""

from __future__ import annotations


class InstrumentError(ValueError):
    """A bad setting, an unparseable reply, an instrument error, or a lost link.

    ``link_lost`` is True when the transport failed (cable pulled, adapter reset, socket closed):
    the acquisition loop reconnects on those and reports everything else. ``fatal`` is True when
    retrying cannot help (a malformed resource string, another instrument answering).
    """

    def __init__(self, message: str, *, link_lost: bool = False, fatal: bool = False) -> None:
        super().__init__(message)
        self.link_lost = link_lost
        self.fatal = fatal
