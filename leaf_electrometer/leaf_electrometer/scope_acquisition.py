"""Oscilloscope acquisition loop (no rclpy): repeated :DIGitize + waveform transfer per channel.

Shares the reconnect/backoff/counters machinery of ``Acquisition``; one block per channel and
record. Stamps: host time of :DIGitize plus the preamble's x origin (the driver puts the trigger
at the left edge, so with an immediate/auto trigger the error is the trigger latency).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig, SampleBlockData
from leaf_electrometer.detection import EventDetector
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.infiniivision import InfiniiVision7000
from leaf_electrometer.readings import FLAG_INTERPOLATED, FLAG_OK


@dataclass
class ScopeConfig(AcquisitionConfig):
    channels: tuple[str, ...] = ("CHAN1",)
    waveform_format: str = "WORD"
    points_mode: str = "RAW"
    timebase_s_per_div: float = 0.05
    detect_channel: str = "CHAN1"
    # a scope captures one waveform per run: the 6517B's continuous ring does not apply
    buffer_mode: str = "runs"


class ScopeAcquisition(Acquisition):
    def __init__(self, config: ScopeConfig, transport_factory=None, **kw) -> None:
        config.function = "voltage"
        super().__init__(config, transport_factory, **kw)
        self.cfg: ScopeConfig = config
        self.detector = None  # made at the first record, when the sample period is known
        self._index = dict.fromkeys(config.channels, 0)
        if not config.resource.startswith("file:"):
            self.source = "scope:" + config.resource

    def _connect(self) -> InfiniiVision7000:  # type: ignore[override]
        scope = InfiniiVision7000(
            self._factory() if self._factory else self.cfg.resource,
            None if self._factory else self.cfg.visa,
        )
        try:
            scope.configure(self.cfg.waveform_format, self.cfg.points, self.cfg.points_mode)
            scope.timebase_scale = self.cfg.timebase_s_per_div
            reply = scope.ask(":SYST:ERR?").strip()
            if not reply.lstrip("+").startswith("0"):
                raise InstrumentError(f"scope reported {reply!r} after configuration")
        except InstrumentError:
            scope.close()
            raise
        if self._ever_connected:
            self.stats.reconnects += 1
            if self.detector is not None:
                self.detector.reset()
        self._ever_connected = True
        self.stats.connected = True
        return scope

    def _anchors(self, scope: InfiniiVision7000) -> None:  # type: ignore[override]
        """The scope stamps each capture itself; the 6517B's :READ? clock anchors do not apply."""

    def _one_run(self, scope: InfiniiVision7000) -> None:  # type: ignore[override]
        t_dig = self.clock()
        scope.digitize(self.cfg.channels)
        records = [(ch, *scope.read_waveform(ch)) for ch in self.cfg.channels]
        now = self.clock()
        st = self.stats
        if st.outage_since is not None:
            st.link_gap_s = t_dig - st.outage_since
            st.outage_total_s += st.link_gap_s
            st.outage_since = None
        self._last_good = now
        for ch, pre, volts in records:
            finite = np.isfinite(volts)
            flags = (
                None
                if finite.all()
                else np.where(finite, FLAG_OK, FLAG_INTERPOLATED).astype(np.uint8)
            )
            t0 = t_dig + pre.x_origin - pre.x_reference * pre.x_increment
            block = SampleBlockData(
                t0,
                pre.x_increment,
                self._index[ch],
                volts,
                flags,
                "voltage",
                "V",
                f"{self.source}:{ch}",
            )
            self._index[ch] += volts.size
            events = []
            if ch == self.cfg.detect_channel:
                if self.detector is None or abs(self.detector.dt - pre.x_increment) > 1e-12:
                    self.detector = EventDetector("voltage", pre.x_increment, **self.cfg.detector)
                events = self.detector.process(volts, t0)
            st.readings += volts.size
            st.events += len(events)
            st.recent.append((now, volts.size))
            self.blocks.put((block, events))
