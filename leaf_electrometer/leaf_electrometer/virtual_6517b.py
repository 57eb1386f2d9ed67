"""The 6517B dialect of the virtual electrometer: SCPI state machine over a VirtualSignal.

Speaks what the driver and a lab user send: long/short mnemonics, optional nodes ([:SENSe],
[:UPPer], :DC), compound commands with ';', zero check ON at power-up (readings +9.91E37 with
status Z), overflow +9.9E37 (status O) beyond 1.05 x the fixed range, FORM:ELEM reading formats,
NPLC-dependent reading time (nplc / line frequency), the timer-triggered buffer (TRAC), charge
auto-discharge, and the error queue (-113 undefined header, -222 out of range, -224 illegal value).
Binary data formats are not emulated (:FORM:DATA accepts ASCii only, as RS-232 does).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from leaf_electrometer.scpi_dialect import (
    ScpiError,
    normalise,
    parse_bool,
    parse_number,
    short_form,
)
from leaf_electrometer.virtual_signal import VirtualSignal

IDN = "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,0000001,A13/700x (Leafwind virtual)"
ROW = {"VOLT": 2, "CURR": 1, "CHAR": 0, "RES": 2}
UNIT = {"VOLT": "VDC", "CURR": "ADC", "CHAR": "COUL", "RES": "OHM"}
RANGES = {
    "VOLT": [2.0, 20.0, 200.0],
    "CURR": [2e-11 * 10**k for k in range(10)],
    "CHAR": [2e-9, 2e-8, 2e-7, 2e-6],
    "RES": [2e5 * 10**k for k in range(12)],
}
ELEMENTS = ("READ", "CHAN", "RNUM", "UNIT", "TST", "STAT", "HUM", "ETEM", "VSO")


@dataclass
class _State:
    func: str = "VOLT"
    rng: dict = field(
        default_factory=lambda: {"VOLT": 200.0, "CURR": 2e-2, "CHAR": 2e-6, "RES": 2e16}
    )
    auto: dict = field(default_factory=lambda: dict.fromkeys(ROW, True))
    nplc: dict = field(default_factory=lambda: dict.fromkeys(ROW, 1.0))
    zch: bool = True
    zcor: bool = False
    adis: bool = False
    adis_level: float = 2e-6
    elements: tuple = ("READ", "UNIT", "TST", "RNUM", "STAT")
    trig_source: str = "IMM"
    trig_timer: float = 0.1
    trig_count: float = 1  # math.inf for :TRIG:COUN INF
    points: int = 100
    feed: str = "SENS"
    feed_cont: str = "NEV"
    tst_form: str = "ABS"


class Virtual6517B:
    """Handles one line of SCPI and returns the reply (None when there is none)."""

    def __init__(
        self,
        signal: VirtualSignal,
        *,
        line_hz: float = 60.0,
        noise: dict[str, float] | None = None,
        seed: int = 0,
    ) -> None:
        self.signal = signal
        self.line_hz = line_hz
        self.noise = {"VOLT": 5e-3, "CURR": 5e-10, "CHAR": 2e-12, "RES": 1e3}
        self.noise.update(noise or {})
        self.rng = np.random.default_rng(seed)
        self._peek_rng = np.random.default_rng(seed + 7919)  # provisional :FETC? values
        self.lock = threading.Lock()
        self.reset()

    def reset(self) -> None:
        self.s = _State()
        self.errors: list[tuple[int, str]] = []
        self.q_zero = self.signal.mean(0, max(self.signal.now() - 1e-3, 0), self.signal.now())
        self.t_zero = self.signal.now()
        self.rnum = 0
        self.buffer: list[str] = []
        self.taken = 0  # readings of the current run so far
        self.arm: tuple[float, int] | None = None  # (t of first trigger, count) of a run

    # --- dispatch --------------------------------------------------------------------------
    def handle(self, line: str) -> str | None:
        replies, prefix = [], ""
        with self.lock:
            for part in (p.strip() for p in line.split(";")):
                if not part:
                    continue
                header, _, arg = part.partition(" ")
                if not header.startswith((":", "*")) and prefix:
                    header = prefix + ":" + header  # SCPI: relative to the previous command
                if not header.startswith("*"):
                    prefix = ":".join(header.strip(":").split(":")[:-1])
                try:
                    reply = self._one(header, arg.strip())
                except ScpiError as exc:
                    self.errors.append((exc.code, exc.text))
                    continue
                if reply is not None:
                    replies.append(reply)
        return ";".join(replies) if replies else None

    def _one(self, header: str, arg: str) -> str | None:
        query = header.endswith("?")
        key = normalise(header.rstrip("?"))
        if key.startswith("*"):
            return self._common(key, query)
        parts = key.split(":")
        if parts[0] in ROW and len(parts) >= 2:
            return self._function_setting(parts[0], parts[1:], arg, query)
        name = "_" + key.replace(":", "_").lower() + ("_q" if query else "")
        fn = getattr(self, name, None)
        if fn is None:
            raise ScpiError(-113, "Undefined header")
        return fn(arg) if not query else fn()

    def _common(self, key: str, query: bool) -> str | None:
        if key == "*IDN" and query:
            return IDN
        if key == "*RST" and not query:
            self.reset()
            return None
        if key == "*CLS" and not query:
            self.errors.clear()
            return None
        if key == "*OPC" and query:
            return "1"
        raise ScpiError(-113, "Undefined header")

    def _function_setting(self, f: str, rest: list[str], arg: str, query: bool) -> str | None:
        what = ":".join(rest)
        if what == "RANG":
            if query:
                return f"{self.s.rng[f]:E}"
            self.s.rng[f] = parse_number(arg, 0.0, RANGES[f][-1] * 1.05)
            self.s.auto[f] = False
        elif what == "RANG:AUTO":
            if query:
                return "1" if self.s.auto[f] else "0"
            self.s.auto[f] = parse_bool(arg)
        elif what == "NPLC":
            if query:
                return f"{self.s.nplc[f]:g}"
            self.s.nplc[f] = parse_number(arg, 0.01, 10.0)
        elif f == "CHAR" and what == "ADIS":
            if query:
                return "1" if self.s.adis else "0"
            self.s.adis = parse_bool(arg)
        elif f == "CHAR" and what == "ADIS:LEV":
            if query:
                return f"{self.s.adis_level:E}"
            self.s.adis_level = parse_number(arg, -2.1e-6, 2.1e-6)
        elif what in ("AVER", "MED", "DIG", "AVER:STAT", "MED:STAT", "REF:STAT"):
            if not query:
                parse_bool(arg)  # filters are accepted and ignored: the model has its own noise
            return None if not query else "0"
        else:
            raise ScpiError(-113, "Undefined header")
        return None

    # --- readings --------------------------------------------------------------------------
    def _integrate(self, t_end: float, provisional: bool = False) -> float:
        f = self.s.func
        t_int = self.s.nplc[f] / self.line_hz
        raw = self.signal.mean(ROW[f], max(t_end - t_int, 0.0), t_end, force=not provisional)
        if provisional:  # no state changes: not the discharge, not the noise stream
            raw -= self.q_zero if f == "CHAR" else 0.0
            return raw + self._peek_rng.normal(0.0, self.noise[f])
        if f == "CHAR":
            raw -= self.q_zero
            if self.s.adis and abs(raw) >= abs(self.s.adis_level):
                self.q_zero += raw  # the integrator is discharged to zero at the level
                raw = 0.0
        elif f == "RES":
            raw = 1e14  # an open input: the model has no resistance to show
        return raw + self.rng.normal(0.0, self.noise[f])

    def _integrate_many(self, t_end: np.ndarray) -> np.ndarray:
        """``_integrate`` of readings ending at each of ``t_end`` (in order), in one pass: the
        same values (to a few ulp of the mean) and the same noise stream."""
        f = self.s.func
        t_int = self.s.nplc[f] / self.line_hz
        raw = self.signal.means(ROW[f], np.maximum(t_end - t_int, 0.0), t_end)
        if f == "CHAR":
            if self.s.adis:  # each discharge moves the zero of the readings after it
                out = raw.tolist()
                for i, x in enumerate(out):
                    x -= self.q_zero
                    if abs(x) >= abs(self.s.adis_level):
                        self.q_zero += x
                        x = 0.0
                    out[i] = x
                raw = np.array(out)
            else:
                raw = raw - self.q_zero
        elif f == "RES":
            raw = np.full(raw.size, 1e14)
        return raw + self.rng.normal(0.0, self.noise[f], size=raw.size)

    def _format(self, value: float, t_s: float, number: int) -> str:
        return self._format_many(np.array([value]), np.array([t_s]), number)[0]

    def _format_many(self, values: np.ndarray, t_s: np.ndarray, first: int) -> list[str]:
        """The reading strings of ``values`` taken at ``t_s``, numbered from ``first`` on."""
        f = self.s.func
        el = self.s.elements
        n = len(values)
        if self.s.zch:
            values, status = np.full(n, 9.91e37), ["Z"] * n
        else:
            limit = (
                RANGES[f][-1]
                if self.s.auto[f]
                else next((r for r in RANGES[f] if r >= self.s.rng[f]), RANGES[f][-1])
            )
            over = np.abs(values) > 1.05 * limit
            values = np.where(over, 9.9e37, values)
            status = np.where(over, "O", "N").tolist()
        template = "{0:+.6E}" + ("{1}" if "STAT" in el else "") + (UNIT[f] if "UNIT" in el else "")
        if "TST" in el:
            template += ",{2:+012.3f}secs"
        if "RNUM" in el:
            template += ",{3:+06d}RDNG#"
        if "VSO" in el:
            template += ",+0000.000Vsrc"
        fmt = template.format
        times = (np.asarray(t_s, dtype=float) - self.t_zero).tolist()
        return [
            fmt(v, s, t, k)
            for v, s, t, k in zip(values.tolist(), status, times, range(first, first + n))
        ]

    def _take(self) -> str:
        # triggered on arrival; the A/D integrates for NPLC line cycles and the reading is
        # stamped at the end of that, as every buffered reading is. The time comes from the
        # instrument's own timing, not from when this thread wakes up again: a sleep that
        # overshoots (a loaded host) must not move the stamp off the reading
        t = self.signal.now() + self.s.nplc[self.s.func] / self.line_hz
        time.sleep(max(0.0, t - self.signal.now()))
        value = self._integrate(t)
        self.rnum += 1
        return self._format(value, t, self.rnum)

    def _read_q(self) -> str:
        if self.arm is not None:
            raise ScpiError(-213, "Init ignored")
        return self._take()

    def _fetc_q(self) -> str:
        if self.arm is not None and self.s.feed_cont == "ALW":
            now = self.signal.now()  # on arrival: computing the buffer takes time
            t_first, count = self.arm
            self._fill_buffer()  # the newest reading of the running ring, nothing triggered
            # the newest reading *taken*, as on the instrument -- also when the buffer does not
            # show it yet (its gap input not final): its number and time are what the driver's
            # clock bounds use; its value is provisional (the gap known so far), the buffer's
            # copy is the final one
            period = self._period()
            k = min(int((now - t_first) / period), int(min(count, 1e12)) - 1)
            if k >= self.taken:
                t_k = t_first + k * period
                return self._format(self._integrate(t_k, provisional=True), t_k, k)
            if 0 <= k and self.taken - k <= len(self.buffer):
                return self.buffer[k - self.taken]
        return self._read_q()

    _meas_q = _read_q

    def _meas_volt_q(self) -> str:
        self.s.func = "VOLT"
        return self._take()

    def _meas_curr_q(self) -> str:
        self.s.func = "CURR"
        return self._take()

    def _meas_char_q(self) -> str:
        self.s.func = "CHAR"
        return self._take()

    # --- trigger and buffer ----------------------------------------------------------------
    def _fill_buffer(self) -> None:
        if self.arm is None:
            return
        t_first, count = self.arm
        now = self.signal.final_until()  # readings whose gap input is final
        period = self._period()
        if self.s.feed_cont == "ALW":
            # continuous: a ring of `points`, the oldest overwritten; numbered on from :INIT
            self.taken += self._take_due(self.taken, count, t_first, period, now)
            if len(self.buffer) > self.s.points:
                del self.buffer[: len(self.buffer) - self.s.points]
            if self.taken >= count:
                self.arm = None
            return
        room = self.s.points if self.s.feed_cont == "NEXT" else 0
        k = len(self.buffer)
        if k < min(count, room):
            self._take_due(k, min(count, room), t_first, period, now)
        if len(self.buffer) >= min(count, room):
            self.arm = None  # trigger count reached (or the buffer is full): back to idle

    def _take_due(self, k: int, end: float, t_first: float, period: float, now: float) -> int:
        """Append the readings k, k+1, ... (before ``end``) whose time has come by ``now``, all
        in one pass; how many."""
        due = int(math.floor((now - t_first) / period)) + 2 - k  # one more than can be due
        last = k + max(0, due) if math.isinf(end) else min(int(end), k + max(0, due))
        t = t_first + np.arange(k, last) * period
        t = t[t <= now]  # the times ascend: the due ones are a prefix
        if t.size:
            self.buffer += self._format_many(self._integrate_many(t), t, k)
        return int(t.size)

    def _period(self) -> float:
        return max(self.s.trig_timer, self.s.nplc[self.s.func] / self.line_hz)

    def _init(self, arg: str) -> None:
        if self.s.trig_source not in ("IMM", "TIM"):
            raise ScpiError(-221, "Settings conflict")  # only timer/immediate are emulated
        # the first timer trigger is the :INIT's arrival; like every reading it is stamped at
        # the end of its integration (and is in the buffer from then on)
        self.arm = (self.signal.now() + self.s.nplc[self.s.func] / self.line_hz, self.s.trig_count)
        self.taken = 0

    def _abor(self, arg: str) -> None:
        self._fill_buffer()
        self.arm = None

    def _trac_cle(self, arg: str) -> None:
        self.buffer.clear()
        self.s.feed_cont = "NEV"

    def _trac_poin(self, arg: str) -> None:
        self.s.points = int(parse_number(arg, 1, 50000))
        self.s.feed_cont = "NEV"

    def _trac_poin_q(self) -> str:
        return str(self.s.points)

    def _trac_poin_act_q(self) -> str:
        self._fill_buffer()
        return str(len(self.buffer))

    def _trac_feed(self, arg: str) -> None:
        self.s.feed = self._choice(arg, ("SENS", "CALC", "NONE"))

    def _trac_feed_cont(self, arg: str) -> None:
        self.s.feed_cont = self._choice(arg, ("NEXT", "ALW", "NEV", "PRET"))

    def _trac_data_q(self) -> str:
        self._fill_buffer()
        return ",".join(self.buffer)

    def _trac_tst_form(self, arg: str) -> None:
        self.s.tst_form = self._choice(arg, ("ABS", "DELT"))

    def _trig_sour(self, arg: str) -> None:
        self.s.trig_source = self._choice(arg, ("IMM", "TIM", "MAN", "BUS", "TLIN", "EXT"))

    def _trig_sour_q(self) -> str:
        return self.s.trig_source

    def _trig_tim(self, arg: str) -> None:
        self.s.trig_timer = parse_number(arg, 0.001, 999999.999)

    def _trig_tim_q(self) -> str:
        return f"{self.s.trig_timer:g}"

    def _trig_coun(self, arg: str) -> None:
        infinite = arg.upper().startswith("INF")
        self.s.trig_count = math.inf if infinite else int(parse_number(arg, 1, 99999))

    def _trig_coun_q(self) -> str:
        return "+9.900000E+37" if math.isinf(self.s.trig_count) else str(self.s.trig_count)

    def _trig_del(self, arg: str) -> None:
        parse_number(arg, 0.0, 999999.999)

    def _arm_sour(self, arg: str) -> None:
        self._choice(arg, ("IMM", "TIM", "BUS", "TLIN", "STES", "PST", "NST", "MAN"))

    def _arm_coun(self, arg: str) -> None:
        parse_number(arg, 1, 99999)

    _arm_lay2_sour = _arm_sour
    _arm_lay2_coun = _arm_coun
    _arm_lay2_del = _trig_del

    def _init_cont(self, arg: str) -> None:
        if parse_bool(arg):
            raise ScpiError(-221, "Settings conflict")  # continuous mode is not emulated

    # --- system, format, function -----------------------------------------------------------
    def _syst_err_q(self) -> str:
        if not self.errors:
            return '0,"No error"'
        code, text = self.errors.pop(0)
        return f'{code},"{text}"'

    def _syst_zch(self, arg: str) -> None:
        on = parse_bool(arg)
        if self.s.zch and not on:
            # leaving zero check: the charge integrator starts from zero here
            t = self.signal.now()
            self.q_zero = self.signal.mean(0, max(t - 1e-3, 0.0), t)
        self.s.zch = on

    def _syst_zch_q(self) -> str:
        return "1" if self.s.zch else "0"

    def _syst_zcor(self, arg: str) -> None:
        self.s.zcor = parse_bool(arg)

    def _syst_zcor_q(self) -> str:
        return "1" if self.s.zcor else "0"

    def _syst_zcor_acq(self, arg: str) -> None:
        if not self.s.zch:
            raise ScpiError(-221, "Settings conflict")  # needs zero check on (manual)

    def _syst_tst_rel_res(self, arg: str) -> None:
        self.t_zero = self.signal.now()

    def _syst_rnum_res(self, arg: str) -> None:
        self.rnum = 0

    def _syst_lsyn_stat(self, arg: str) -> None:
        parse_bool(arg)

    def _disp_enab(self, arg: str) -> None:
        parse_bool(arg)

    def _form_elem(self, arg: str) -> None:
        items = [short_form(a.strip()) for a in arg.split(",") if a.strip()]
        if not items or any(i not in ELEMENTS for i in items):
            raise ScpiError(-224, "Illegal parameter value")
        self.s.elements = tuple(items)

    def _form_elem_q(self) -> str:
        return ",".join(e for e in ELEMENTS if e in self.s.elements)

    def _form_data(self, arg: str) -> None:
        self._choice(arg, ("ASC",))

    def _form_data_q(self) -> str:
        return "ASC"

    def _func(self, arg: str) -> None:
        name = short_form(arg.strip().strip("'\"").split(":")[0])
        if name not in ROW:
            raise ScpiError(-224, "Illegal parameter value")
        self.s.func = name

    def _func_q(self) -> str:
        return f'"{self.s.func}:DC"' if self.s.func in ("VOLT", "CURR") else f'"{self.s.func}"'

    @staticmethod
    def _choice(arg: str, allowed: tuple[str, ...]) -> str:
        a = short_form(arg.strip())
        if a not in allowed:
            raise ScpiError(-224, "Illegal parameter value")
        return a
