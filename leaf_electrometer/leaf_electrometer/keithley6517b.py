"""Keithley 6517B electrometer driver: commands as data, transport injected, no rclpy.

SCPI facts: ../shared/reference/instruments_tracking_notes.md §1 (6517B reference manual).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.readings import Layout, Reading, parse_buffer, parse_reading
from leaf_electrometer.scpi import (
    Instrument,
    control,
    measurement,
    on_off,
    strict_discrete_set,
    strict_range,
    truthy,
)
from leaf_electrometer.transport import Transport, VisaOptions

FUNCTIONS = {"voltage": "VOLT", "current": "CURR", "charge": "CHAR", "resistance": "RES"}
UNIT_OF = {"voltage": "V", "current": "A", "charge": "C", "resistance": "Ohm"}
# Upper range limits [unit of the function] (manual p.14-63): the instrument picks the most
# sensitive range that holds the value given.
RANGE_MAX = {"voltage": 210.0, "current": 21e-3, "charge": 2.1e-6, "resistance": 210e15}
NPLC_LIMITS = (0.01, 10.0)
BUFFER_MAX = 50_000  # front-panel data store (manual p.8); PyMeasure's 6.875 M is wrong
TIMER_LIMITS = (0.001, 999999.999)
ELEMENTS = ("READ", "CHAN", "RNUM", "UNIT", "TST", "STAT", "HUM", "ETEM", "VSO")
DEFAULT_ELEMENTS = ("READ", "STAT", "UNIT", "TST", "RNUM")
MODEL = "6517B"
_ON_OFF = {True: "ON", False: "OFF"}


def _func_reply(reply: str) -> str:
    text = reply.strip().strip("\"'").upper()
    for name, mnemonic in FUNCTIONS.items():
        if text.split(":")[0] == mnemonic:
            return name
    raise ValueError(reply)


def _elements(value: Sequence[str], values: Sequence[str], name: str) -> str:
    items = [value] if isinstance(value, str) else list(value)
    out = []
    for item in items:
        out.append(strict_discrete_set(str(item).strip(), values, name))
    if "READ" not in out:
        raise InstrumentError(f"{name}={value!r} must contain READ (the reading itself)")
    return ",".join(out)


def _range(mnemonic: str, hi: float) -> control:
    return control(
        f":SENS:{mnemonic}:RANG?",
        f":SENS:{mnemonic}:RANG {{:g}}",
        f"{mnemonic} range (expected reading, 0..{hi:g})",
        validator=strict_range,
        values=(0.0, hi),
        get_process=float,
    )


def _auto(mnemonic: str) -> control:
    return control(
        f":SENS:{mnemonic}:RANG:AUTO?",
        f":SENS:{mnemonic}:RANG:AUTO {{}}",
        f"{mnemonic} autorange",
        validator=truthy,
        map_values=_ON_OFF,
        get_process=on_off,
    )


def _nplc(mnemonic: str) -> control:
    return control(
        f":SENS:{mnemonic}:NPLC?",
        f":SENS:{mnemonic}:NPLC {{:g}}",
        f"{mnemonic} integration time in power-line cycles",
        validator=strict_range,
        values=NPLC_LIMITS,
        get_process=float,
    )


class Keithley6517B(Instrument):
    """A 6517B on any transport (VISA resource string or an adapter object)."""

    id = measurement("*IDN?", "identification string")
    function = control(
        ":SENS:FUNC?",
        ":SENS:FUNC '{}'",
        "measurement function",
        validator=strict_discrete_set,
        values=tuple(FUNCTIONS),
        map_values=FUNCTIONS,
        get_process=_func_reply,
    )
    voltage_range = _range("VOLT", RANGE_MAX["voltage"])
    current_range = _range("CURR", RANGE_MAX["current"])
    charge_range = _range("CHAR", RANGE_MAX["charge"])
    resistance_range = _range("RES", RANGE_MAX["resistance"])
    voltage_autorange = _auto("VOLT")
    current_autorange = _auto("CURR")
    charge_autorange = _auto("CHAR")
    resistance_autorange = _auto("RES")
    voltage_nplc = _nplc("VOLT")
    current_nplc = _nplc("CURR")
    charge_nplc = _nplc("CHAR")
    resistance_nplc = _nplc("RES")
    zero_check = control(
        ":SYST:ZCH?",
        ":SYST:ZCH {}",
        "zero check (on at power-up)",
        validator=truthy,
        map_values=_ON_OFF,
        get_process=on_off,
    )
    zero_correct = control(
        ":SYST:ZCOR?",
        ":SYST:ZCOR {}",
        "zero correct",
        validator=truthy,
        map_values=_ON_OFF,
        get_process=on_off,
    )
    charge_auto_discharge = control(
        ":SENS:CHAR:ADIS?",
        ":SENS:CHAR:ADIS {}",
        "reset the charge integrator at the discharge level",
        validator=truthy,
        map_values=_ON_OFF,
        get_process=on_off,
    )
    charge_discharge_level = control(
        ":SENS:CHAR:ADIS:LEV?",
        ":SENS:CHAR:ADIS:LEV {:g}",
        "auto-discharge level [C]",
        validator=strict_range,
        values=(-2.1e-6, 2.1e-6),
        get_process=float,
    )
    elements = control(
        ":FORM:ELEM?",
        ":FORM:ELEM {}",
        "reading elements sent",
        validator=_elements,
        values=ELEMENTS,
    )
    data_format = control(
        ":FORM:DATA?",
        ":FORM:DATA {}",
        "data format (ASCII only here)",
        validator=strict_discrete_set,
        values=("ASC",),
    )
    trigger_source = control(
        ":TRIG:SOUR?",
        ":TRIG:SOUR {}",
        "trigger source",
        validator=strict_discrete_set,
        values=("IMM", "TIM", "MAN", "BUS", "TLIN", "EXT"),
    )
    trigger_timer = control(
        ":TRIG:TIM?",
        ":TRIG:TIM {:g}",
        "timer trigger interval [s]",
        validator=strict_range,
        values=TIMER_LIMITS,
        get_process=float,
    )
    trigger_count = control(
        ":TRIG:COUN?",
        ":TRIG:COUN {:d}",
        "readings per INIT",
        validator=lambda v, vals, n: int(strict_range(v, vals, n)),
        values=(1, 99999),
        get_process=lambda r: int(float(r)),
    )
    buffer_points = control(
        ":TRAC:POIN?",
        ":TRAC:POIN {:d}",
        "buffer size",
        validator=lambda v, vals, n: int(strict_range(v, vals, n)),
        values=(1, BUFFER_MAX),
        get_process=lambda r: int(float(r)),
    )
    buffer_count = measurement(
        ":TRAC:POIN:ACT?", "readings stored in the buffer", get_process=lambda r: int(float(r))
    )

    def __init__(self, adapter: Transport | str, options: VisaOptions | None = None) -> None:
        super().__init__(adapter, options)
        self.resource = adapter if isinstance(adapter, str) else type(adapter).__name__
        self._record: list[str] | None = None
        self.layout = Layout.of(DEFAULT_ELEMENTS)
        self.identity = ""

    def check_identity(self, allow_other_model: bool = False) -> str:
        """``*IDN?`` must name a 6517B; anything else is refused (fatal) unless allowed."""
        reply = self.ask("*IDN?").strip()
        self.identity = reply
        fields = [f.strip() for f in reply.split(",")]
        model = fields[1] if len(fields) > 1 else reply
        if MODEL not in model.upper().replace(" ", "") and not allow_other_model:
            raise InstrumentError(
                f"{self.resource} answered *IDN? with {reply!r}: not a Keithley {MODEL}; "
                "check the resource, or set allow_other_model:=true to use it anyway",
                fatal=True,
            )
        return reply

    # --- procedures ------------------------------------------------------------------------
    def write(self, command: str) -> None:
        if self._record is not None:
            self._record.append(command)
        super().write(command)

    def drain_errors(self, limit: int = 20) -> list[str]:
        """Empty ``:SYST:ERR?``; the errors found, as '<code> <text>'."""
        errors = []
        for _ in range(limit):
            reply = self.ask(":SYST:ERR?").strip()
            m = re.match(r'^([+-]?\d+)\s*,\s*"?(.*?)"?$', reply)
            if not m:
                raise InstrumentError(f"unparseable reply {reply!r} to :SYST:ERR?")
            if int(m.group(1)) == 0:
                break
            errors.append(f"{int(m.group(1))} {m.group(2)}")
        return errors

    def check_errors(self, limit: int = 20) -> None:
        """Drain ``:SYST:ERR?``; raise InstrumentError listing every error found."""
        errors = self.drain_errors(limit)
        if errors:
            raise InstrumentError(
                "6517B reported errors after configuration: " + "; ".join(errors)
            )

    def _name_refused(self, commands: list[str], errors: list[str]) -> InstrumentError:
        """Send ``commands`` again one by one, each followed by the error queue, to say which
        the instrument refused (the queue holds numbers, not commands). Only on the error path:
        a good configuration costs no extra queries."""
        refused = []
        for cmd in commands:
            super().write(cmd)
            errs = self.drain_errors()
            if errs:
                refused.append(f"{cmd!r} -> {'; '.join(errs)}")
        what = (
            "; ".join(refused)
            if refused
            else ("; ".join(errors) + " (no single command reproduces it)")
        )
        return InstrumentError(f"6517B refused the configuration: {what}")

    def configure(
        self,
        function: str,
        *,
        range_value: float | None = None,
        nplc: float = 1.0,
        elements: Sequence[str] = DEFAULT_ELEMENTS,
        zero_correct: bool = False,
        auto_discharge: bool = False,
    ) -> None:
        """Set up one function; ``range_value`` None means autorange.

        The error queue is read once at the end; when it holds errors the commands are replayed
        one by one so that the refusal names the command, not only the error number.
        """
        name = strict_discrete_set(function, tuple(FUNCTIONS), "function")
        Layout.of(elements)  # refuse an element list the buffer parser cannot check
        super().write("*CLS")
        self._record = []
        try:
            self._configure(name, range_value, nplc, elements, zero_correct, auto_discharge)
        finally:
            sent, self._record = self._record, None
        errors = self.drain_errors()
        if errors:
            raise self._name_refused(sent, errors)
        self.layout = Layout.of(elements)
        self._function = name

    def _configure(
        self,
        name: str,
        range_value: float | None,
        nplc: float,
        elements: Sequence[str],
        zero_correct: bool,
        auto_discharge: bool,
    ) -> None:
        self.zero_check = True  # measure nothing while the input is being reconfigured
        self.function = name
        if range_value is None:
            setattr(self, f"{name}_autorange", True)
        else:
            setattr(self, f"{name}_range", range_value)  # sets the range, autorange goes off
        setattr(self, f"{name}_nplc", nplc)
        if name == "charge":
            self.charge_auto_discharge = bool(auto_discharge)
        if zero_correct:
            self.write(":SYST:ZCOR:ACQ")
            self.zero_correct = True
        self.data_format = "ASC"
        self.elements = elements
        self.write(":SYST:TST:REL:RES")
        self.zero_check = False

    def read(self) -> Reading:
        """One triggered reading (``:READ?``)."""
        return parse_reading(self.ask(":READ?"))

    def start_buffer(self, points: int, interval_s: float) -> None:
        """Arm a timer-triggered buffer run of ``points`` readings, ``interval_s`` apart."""
        self.prepare_buffer(points, interval_s)
        self.initiate()

    def prepare_buffer(self, points: int, interval_s: float) -> None:
        """Everything of a buffer run except the :INIT that starts it."""
        self.write(":ABOR")
        self.write(":TRAC:CLE")
        self.buffer_points = points  # coupled: send before FEED:CONT (manual, §1.3 notes)
        self.write(":TRAC:FEED SENS")
        self.write(":TRAC:FEED:CONT NEXT")
        self.trigger_source = "TIM"
        self.trigger_timer = interval_s
        self.trigger_count = points

    def initiate(self) -> None:
        """Start the armed run: the first timer trigger follows at once."""
        self.write(":INIT")

    def triggered_reading(self) -> Reading:
        """One ``:READ?`` with the trigger model set to a single immediate reading (the
        instrument may still hold a timer run's settings): taken on arrival of the command."""
        readings, _ = parse_buffer(self.ask(":READ?"), self.layout)
        if len(readings) != 1:
            raise InstrumentError("reply to :READ? is not one complete reading")
        return readings[0]

    def latest(self) -> Reading:
        """``:FETC?``: the newest reading, triggering nothing (a running ring keeps sampling)."""
        readings, _ = parse_buffer(self.ask(":FETC?"), self.layout)
        if len(readings) != 1:
            raise InstrumentError("reply to :FETC? is not one complete reading")
        return readings[0]

    def single_trigger(self) -> None:
        """Idle, no buffer, one immediate reading per :READ? (for clock anchors)."""
        self.write(":ABOR")
        self.write(":TRAC:FEED:CONT NEV")
        self.trigger_source = "IMM"
        self.trigger_count = 1

    def prepare_continuous(self, ring_points: int, interval_s: float) -> None:
        """Timer-triggered readings without end into a ring of ``ring_points`` (``:TRAC:FEED:CONT
        ALW``: after the buffer fills, new readings overwrite the oldest; manual p.14-142),
        everything but the :INIT. The host reads the ring while it fills, so the instrument
        never stops sampling between reads."""
        self.write(":ABOR")
        self.write(":TRAC:CLE")
        self.buffer_points = ring_points  # coupled: send before FEED:CONT (manual, §1.3 notes)
        self.write(":TRAC:FEED SENS")
        self.write(":TRAC:FEED:CONT ALW")
        self.trigger_source = "TIM"
        self.trigger_timer = interval_s
        self.write(":TRIG:COUN INF")

    def buffer_data(self, want=None, floor: int | None = None) -> tuple[list[Reading], int]:
        """The stored readings (each complete in every configured element) and the number of
        malformed ones skipped; ``want(numbers) -> mask``: only those; ``floor``: a running
        ring's reply, none numbered below it wanted (``parse_buffer``)."""
        return parse_buffer(self.ask(":TRAC:DATA?"), self.layout, want, floor)
