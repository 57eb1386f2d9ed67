"""A virtual InfiniiVision 7000 for tests and the virtual rig: the TENG voltage on CHAN1.

Speaks the subset the driver uses (waveform source/format/byte order/points, timebase,
:DIGitize, :WAV:PRE?, :WAV:DATA? as an IEEE block, :SYST:ERR?). :DIGitize records forward from
the moment it arrives (trigger at the left edge, as the driver sets :TIM:REF LEFT) and returns
when the record is complete. CHAN2..4 carry only noise.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from leaf_electrometer.scpi_dialect import ScpiError, normalise
from leaf_electrometer.virtual_signal import VirtualSignal

IDN = "AGILENT TECHNOLOGIES,MSO7014A,MY00000001,06.17.0001 (Leafwind virtual)"


class VirtualScope:
    def __init__(self, signal: VirtualSignal, *, noise_v: float = 0.05, seed: int = 0) -> None:
        self.signal = signal
        self.noise_v = noise_v
        self.rng = np.random.default_rng(seed)
        self.lock = threading.Lock()
        self.source, self.fmt, self.order, self.unsigned = "CHAN1", "WORD", "MSBF", 1
        self.points, self.mode, self.scale_s, self.ref = 100_000, "RAW", 0.05, "LEFT"
        self.volts_per_div = {f"CHAN{k}": 5.0 for k in range(1, 5)}
        self.records: dict[str, tuple[float, np.ndarray]] = {}
        self.errors: list[tuple[int, str]] = []

    def handle(self, line: str) -> str | bytes | None:
        with self.lock:
            header, _, arg = line.strip().partition(" ")
            try:
                return self._one(header, arg.strip())
            except ScpiError as exc:
                self.errors.append((exc.code, exc.text))
                return None

    def _one(self, header: str, arg: str) -> str | bytes | None:
        q = header.endswith("?")
        key = normalise(header.rstrip("?")) if not header.startswith("*") else header.rstrip("?")
        simple = {
            "WAV:SOUR": "source",
            "WAV:FORM": "fmt",
            "WAV:BYT": "order",
            "WAV:POIN:MODE": "mode",
            "TIM:REF": "ref",
        }
        if key == "*IDN" and q:
            return IDN
        if key in ("*RST", "*CLS", "RUN", "STOP", "SING") and not q:
            return None
        if key in simple:
            if q:
                return str(getattr(self, simple[key]))
            setattr(self, simple[key], arg.upper()[:5].rstrip())
            return None
        if key == "WAV:UNS":
            if q:
                return str(self.unsigned)
            self.unsigned = int(arg)
            return None
        if key == "WAV:POIN":
            if q:
                return str(self.points)
            self.points = int(float(arg))
            return None
        if key == "TIM:SCAL":
            if q:
                return f"{self.scale_s:E}"
            self.scale_s = float(arg)
            return None
        if key.startswith("CHAN") and key.endswith(":SCAL") and not q:
            self.volts_per_div[key.split(":")[0]] = float(arg)
            return None
        if key == "DIG" and not q:
            return self._digitize(tuple(c.strip().upper() for c in (arg or "CHAN1").split(",")))
        if key == "WAV:PRE" and q:
            return self._preamble()
        if key == "WAV:DATA" and q:
            return self._data()
        if key == "SYST:ERR" and q:
            if not self.errors:
                return '+0,"No error"'
            code, text = self.errors.pop(0)
            return f'{code:+d},"{text}"'
        raise ScpiError(-113, "Undefined header")

    def _digitize(self, channels: tuple[str, ...]) -> None:
        record = 10.0 * self.scale_s
        t0 = self.signal.now()
        time.sleep(record)  # the acquisition itself
        t = t0 + np.arange(self.points) * (record / self.points)
        self.signal.advance(t[-1])
        with self.signal._lock:  # a consistent slice of the model's ring buffer
            n = self.signal.n
            k = np.arange(max(n - self.signal.n_ring + 1, 0), n)
            ring_t = k * self.signal.dt
            ring_v = self.signal.ring[2, k % self.signal.n_ring]
        for ch in channels:
            v = np.interp(t, ring_t, ring_v) if ch == "CHAN1" else np.zeros_like(t)
            self.records[ch] = (t0, v + self.rng.normal(0.0, self.noise_v, t.size))
        return None

    def _scaling(self) -> tuple[float, float, int]:
        full = 8.0 * self.volts_per_div[self.source]
        if self.fmt == "BYTE":
            return full / 256.0, 0.0, 128
        return full / 65536.0, 0.0, 32768

    def _preamble(self) -> str:
        if self.source not in self.records:
            raise ScpiError(-221, "Settings conflict")
        _, v = self.records[self.source]
        yinc, yorig, yref = self._scaling()
        xinc = 10.0 * self.scale_s / self.points
        fmt = 0 if self.fmt == "BYTE" else 1
        return f"{fmt},0,{v.size},1,{xinc:E},0.000000E+00,0,{yinc:E},{yorig:E},{yref}"

    def _data(self) -> bytes:
        if self.source not in self.records:
            raise ScpiError(-221, "Settings conflict")
        _, v = self.records[self.source]
        yinc, yorig, yref = self._scaling()
        top = 255 if self.fmt == "BYTE" else 65535
        codes = np.clip(np.round((v - yorig) / yinc + yref), 1, top)  # 0 is a hole
        if self.fmt == "BYTE":
            payload = codes.astype(np.uint8).tobytes()
        else:
            payload = codes.astype(">u2" if self.order == "MSBF" else "<u2").tobytes()
        return b"#8" + f"{len(payload):08d}".encode() + payload
