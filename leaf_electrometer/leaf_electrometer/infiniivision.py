"""Agilent/Keysight InfiniiVision 7000 (MSO7014A) driver: channels, acquisition, waveforms.

Transfer sequence and preamble after python-ivi ``agilentBaseScope`` and the InfiniiVision
programmer's guides (notes §2): ``:WAV:SOUR``, ``:WAV:FORM BYTE|WORD``, ``:WAV:BYT``,
``:WAV:UNS``, ``:WAV:PRE?`` (10 fields), ``:WAV:DATA?`` (IEEE definite-length block).
volts = (code - yreference) * yincrement + yorigin; t = (i - xreference) * xincrement + xorigin.
Written here because PyMeasure has no 7000-series driver and its DSOX1102G one forces ASCII.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.scpi import (
    Instrument,
    control,
    measurement,
    strict_discrete_set,
    strict_range,
)

CHANNELS = ("CHAN1", "CHAN2", "CHAN3", "CHAN4")
FORMATS = {0: "BYTE", 1: "WORD", 4: "ASCII"}
TYPES = {0: "NORMAL", 1: "PEAK", 2: "AVERAGE", 3: "HRESOLUTION"}


@dataclass(frozen=True)
class Preamble:
    format: int
    type: int
    points: int
    count: int
    x_increment: float
    x_origin: float
    x_reference: float
    y_increment: float
    y_origin: float
    y_reference: float

    @classmethod
    def parse(cls, text: str) -> Preamble:
        fields = [f.strip() for f in text.strip().split(",")]
        if len(fields) != 10:
            raise InstrumentError(
                f"waveform preamble must have 10 fields, got {len(fields)}: {text.strip()[:80]!r}"
            )
        try:
            return cls(
                int(float(fields[0])),
                int(float(fields[1])),
                int(float(fields[2])),
                int(float(fields[3])),
                *(float(f) for f in fields[4:]),
            )
        except ValueError:
            raise InstrumentError(
                f"waveform preamble {text.strip()[:80]!r} has a field that is not a number"
            ) from None


def convert(
    payload: bytes, pre: Preamble, *, big_endian: bool = True, unsigned: bool = True
) -> np.ndarray:
    """Codes of a BYTE/WORD block to volts (float64). Holes (code 0) become NaN."""
    if pre.type == 1:
        raise InstrumentError(
            "PEAK-detect waveforms (preamble type 1, min/max pairs) are not "
            "supported; acquire in NORMal, AVERage or HRESolution"
        )
    if pre.format == 0:
        dtype = np.dtype("u1" if unsigned else "i1")
    elif pre.format == 1:
        dtype = np.dtype("u2" if unsigned else "i2").newbyteorder(">" if big_endian else "<")
    else:
        raise InstrumentError(
            f"waveform format {pre.format} ({FORMATS.get(pre.format, '?')})"
            " is not a binary format; use BYTE (0) or WORD (1)"
        )
    if len(payload) % dtype.itemsize:
        raise InstrumentError(
            f"block of {len(payload)} bytes is not a whole number of {dtype.itemsize}-byte points"
        )
    codes = np.frombuffer(payload, dtype=dtype)
    volts = (codes.astype(np.float64) - pre.y_reference) * pre.y_increment + pre.y_origin
    if unsigned:
        volts[codes == 0] = np.nan  # the scope marks points it has no data for with 0
    return volts


class InfiniiVision7000(Instrument):
    id = measurement("*IDN?", "identification string")
    waveform_source = control(
        ":WAV:SOUR?",
        ":WAV:SOUR {}",
        "channel transferred",
        validator=strict_discrete_set,
        values=CHANNELS,
    )
    waveform_format = control(
        ":WAV:FORM?",
        ":WAV:FORM {}",
        "transfer format",
        validator=strict_discrete_set,
        values=("BYTE", "WORD"),
    )
    byte_order = control(
        ":WAV:BYT?",
        ":WAV:BYT {}",
        "WORD byte order",
        validator=strict_discrete_set,
        values=("MSBF", "LSBF"),
    )
    unsigned = control(
        ":WAV:UNS?", ":WAV:UNS {}", "unsigned codes", validator=strict_discrete_set, values=(0, 1)
    )
    points_mode = control(
        ":WAV:POIN:MODE?",
        ":WAV:POIN:MODE {}",
        "points mode",
        validator=strict_discrete_set,
        values=("NORM", "MAX", "RAW"),
    )
    points = control(
        ":WAV:POIN?",
        ":WAV:POIN {:d}",
        "points to transfer",
        validator=lambda v, vals, n: int(strict_range(v, vals, n)),
        values=(100, 8_000_000),
        get_process=lambda r: int(float(r)),
    )
    timebase_scale = control(
        ":TIM:SCAL?",
        ":TIM:SCAL {:g}",
        "horizontal scale [s/div]",
        validator=strict_range,
        values=(1e-9, 50.0),
        get_process=float,
    )
    timebase_reference = control(
        ":TIM:REF?",
        ":TIM:REF {}",
        "trigger position on screen",
        validator=strict_discrete_set,
        values=("LEFT", "CENT", "RIGH"),
    )

    def configure(self, fmt: str = "WORD", points: int = 100_000, mode: str = "RAW") -> None:
        self.waveform_format = fmt
        self.byte_order = "MSBF"
        self.unsigned = 1
        self.points_mode = mode
        self.points = points
        self.timebase_reference = "LEFT"  # first sample at the trigger: stamps need no guess

    def digitize(self, channels: tuple[str, ...] = ("CHAN1",)) -> None:
        """Acquire one record on ``channels`` (blocks in the scope until complete)."""
        for ch in channels:
            strict_discrete_set(ch, CHANNELS, "channel")
        self.write(":DIG " + ",".join(channels))

    def single(self) -> None:
        self.write(":SING")

    def run(self) -> None:
        self.write(":RUN")

    def stop(self) -> None:
        self.write(":STOP")

    def preamble(self) -> Preamble:
        return Preamble.parse(self.ask(":WAV:PRE?"))

    def read_waveform(self, channel: str = "CHAN1") -> tuple[Preamble, np.ndarray]:
        """(preamble, volts) of the last acquisition on ``channel``."""
        self.waveform_source = channel
        pre = self.preamble()
        payload = self.adapter.query_block(":WAV:DATA?")
        volts = convert(payload, pre, big_endian=True, unsigned=True)
        if volts.size != pre.points:
            raise InstrumentError(
                f"{channel}: preamble announced {pre.points} points, the block holds {volts.size}"
            )
        return pre, volts
