"""A virtual 6517B on a free loopback port, in-process (no ROS)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from leaf_electrometer.gap_sources import flapping_gap
from leaf_electrometer.scpi_server import ScpiServer
from leaf_electrometer.virtual_6517b import Virtual6517B
from leaf_electrometer.virtual_signal import SignalThread, VirtualSignal


class Rig:
    def __init__(self, gap=None, params=None, handler_wrap=None) -> None:
        self.truth = []
        self.signal = VirtualSignal(gap or flapping_gap(), params, on_truth=self.truth.append)
        self.instrument = Virtual6517B(self.signal, seed=1)
        handler = self.instrument.handle
        if handler_wrap is not None:
            handler = handler_wrap(handler)
        self.server = ScpiServer(handler, port=0).start()
        self.thread = SignalThread(self.signal).start()
        self.resource = f"TCPIP::127.0.0.1::{self.server.port}::SOCKET"

    def stop(self) -> None:
        self.thread.stop()
        self.server.stop()


@pytest.fixture
def make_rig() -> Iterator:
    rigs = []

    def make(**kwargs) -> Rig:
        rig = Rig(**kwargs)
        rigs.append(rig)
        return rig

    yield make
    for rig in rigs:
        rig.stop()
