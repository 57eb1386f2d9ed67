"""Keithley 6517B electrometer driver: commands as data, transport injected, no rclpy.

SCPI facts: ../shared/reference/instruments_tracking_notes.md §1 (6517B reference manual).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.readings import Reading, parse_reading, parse_readings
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
BUFFER_MAX = 50_000          # front-panel data store (manual p.8); PyMeasure's 6.875 M is wrong
TIMER_LIMITS = (0.001, 999999.999)
ELEMENTS = ("READ", "CHAN", "RNUM", "UNIT", "TST", "STAT", "HUM", "ETEM", "VSO")
DEFAULT_ELEMENTS = ("READ", "STAT", "UNIT", "TST", "RNUM")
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
    return control(f":SENS:{mnemonic}:RANG?", f":SENS:{mnemonic}:RANG {{:g}}",
                   f"{mnemonic} range (expected reading, 0..{hi:g})",
                   validator=strict_range, values=(0.0, hi), get_process=float)


def _auto(mnemonic: str) -> control:
    return control(f":SENS:{mnemonic}:RANG:AUTO?", f":SENS:{mnemonic}:RANG:AUTO {{}}",
                   f"{mnemonic} autorange", validator=truthy, map_values=_ON_OFF,
                   get_process=on_off)


def _nplc(mnemonic: str) -> control:
    return control(f":SENS:{mnemonic}:NPLC?", f":SENS:{mnemonic}:NPLC {{:g}}",
                   f"{mnemonic} integration time in power-line cycles",
                   validator=strict_range, values=NPLC_LIMITS, get_process=float)


class Keithley6517B(Instrument):
    """A 6517B on any transport (VISA resource string or an adapter object)."""

    id = measurement("*IDN?", "identification string")
    function = control(":SENS:FUNC?", ":SENS:FUNC '{}'", "measurement function",
                       validator=strict_discrete_set, values=tuple(FUNCTIONS),
                       map_values=FUNCTIONS, get_process=_func_reply)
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
    zero_check = control(":SYST:ZCH?", ":SYST:ZCH {}", "zero check (on at power-up)",
                         validator=truthy, map_values=_ON_OFF, get_process=on_off)
    zero_correct = control(":SYST:ZCOR?", ":SYST:ZCOR {}", "zero correct",
                           validator=truthy, map_values=_ON_OFF, get_process=on_off)
    charge_auto_discharge = control(":SENS:CHAR:ADIS?", ":SENS:CHAR:ADIS {}",
                                    "reset the charge integrator at the discharge level",
                                    validator=truthy, map_values=_ON_OFF, get_process=on_off)
    charge_discharge_level = control(":SENS:CHAR:ADIS:LEV?", ":SENS:CHAR:ADIS:LEV {:g}",
                                     "auto-discharge level [C]", validator=strict_range,
                                     values=(-2.1e-6, 2.1e-6), get_process=float)
    elements = control(":FORM:ELEM?", ":FORM:ELEM {}", "reading elements sent",
                       validator=_elements, values=ELEMENTS)
    data_format = control(":FORM:DATA?", ":FORM:DATA {}", "data format (ASCII only here)",
                          validator=strict_discrete_set, values=("ASC",))
    trigger_source = control(":TRIG:SOUR?", ":TRIG:SOUR {}", "trigger source",
                             validator=strict_discrete_set,
                             values=("IMM", "TIM", "MAN", "BUS", "TLIN", "EXT"))
    trigger_timer = control(":TRIG:TIM?", ":TRIG:TIM {:g}", "timer trigger interval [s]",
                            validator=strict_range, values=TIMER_LIMITS, get_process=float)
    trigger_count = control(":TRIG:COUN?", ":TRIG:COUN {:d}", "readings per INIT",
                            validator=lambda v, vals, n: int(strict_range(v, vals, n)),
                            values=(1, 99999), get_process=lambda r: int(float(r)))
    buffer_points = control(":TRAC:POIN?", ":TRAC:POIN {:d}", "buffer size",
                            validator=lambda v, vals, n: int(strict_range(v, vals, n)),
                            values=(1, BUFFER_MAX), get_process=lambda r: int(float(r)))
    buffer_count = measurement(":TRAC:POIN:ACT?", "readings stored in the buffer",
                               get_process=lambda r: int(float(r)))

    def __init__(self, adapter: Transport | str, options: VisaOptions | None = None) -> None:
        super().__init__(adapter, options)
        self.resource = adapter if isinstance(adapter, str) else type(adapter).__name__

    # --- procedures ------------------------------------------------------------------------
    def check_errors(self, limit: int = 20) -> None:
        """Drain ``:SYST:ERR?``; raise InstrumentError listing every error found."""
        errors = []
        for _ in range(limit):
            reply = self.ask(":SYST:ERR?").strip()
            m = re.match(r'^([+-]?\d+)\s*,\s*"?(.*?)"?$', reply)
            if not m:
                raise InstrumentError(f"unparseable reply {reply!r} to :SYST:ERR?")
            if int(m.group(1)) == 0:
                break
            errors.append(f"{int(m.group(1))} {m.group(2)}")
        if errors:
            raise InstrumentError("6517B reported errors after configuration: "
                                  + "; ".join(errors))

    def configure(self, function: str, *, range_value: float | None = None,
                  nplc: float = 1.0, elements: Sequence[str] = DEFAULT_ELEMENTS,
                  zero_correct: bool = False, auto_discharge: bool = False) -> None:
        """Set up one function; ``range_value`` None means autorange. Checks the error queue."""
        name = strict_discrete_set(function, tuple(FUNCTIONS), "function")
        self.write("*CLS")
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
        self.check_errors()
        self._function = name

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

    def buffer_data(self, strict: bool = False) -> tuple[list[Reading], int]:
        """The stored readings and the number of malformed elements skipped."""
        return parse_readings(self.ask(":TRAC:DATA?"), strict=strict)
