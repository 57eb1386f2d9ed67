"""SCPI commands declared as data, in the style of PyMeasure's ``Instrument.control``.

PyMeasure is not a dependency of this project (requirements.txt is pinned) and its 6517B driver
mis-parses charge readings, so this module re-creates the small part of its idea we need: a
class attribute declares the command, its validator and its reply conversion; the transport is
whatever object with ``write(str)`` / ``query(str) -> str`` the instrument was given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.transport import Transport, VisaOptions, open_transport


def strict_range(value: Any, values: Sequence[float], name: str) -> float:
    """Accept a number within [values[0], values[1]]; otherwise say which and why."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InstrumentError(f"{name}={value!r} is not a number") from None
    lo, hi = values[0], values[1]
    if not lo <= v <= hi:
        raise InstrumentError(f"{name}={value!r} is outside the allowed range {lo:g}..{hi:g}")
    return v


def strict_discrete_set(value: Any, values: Sequence[Any], name: str) -> Any:
    """Accept one of ``values`` exactly (strings case-insensitively)."""
    for allowed in values:
        if isinstance(allowed, str) and isinstance(value, str):
            if allowed.lower() == value.lower():
                return allowed
        elif value == allowed and type(value) is type(allowed):
            return allowed
    raise InstrumentError(f"{name}={value!r} is not allowed; choose one of {list(values)}")


def truthy(value: Any, values: Sequence[Any], name: str) -> bool:
    if isinstance(value, bool):
        return value
    raise InstrumentError(f"{name}={value!r} must be True or False")


class control:  # noqa: N801 - named like PyMeasure's so the declarations read the same
    """A settable and queryable instrument property.

    ``set_command`` is formatted with the validated (and optionally mapped) value; ``get_command``
    is sent as a query and its reply converted by ``get_process``.
    """

    def __init__(
        self,
        get_command: str | None,
        set_command: str | None,
        doc: str,
        *,
        validator: Callable[[Any, Sequence[Any], str], Any] | None = None,
        values: Sequence[Any] = (),
        map_values: dict[Any, str] | None = None,
        get_process: Callable[[str], Any] = str.strip,
    ) -> None:
        self.get_command = get_command
        self.set_command = set_command
        self.__doc__ = doc
        self.validator = validator
        self.values = values
        self.map_values = map_values
        self.get_process = get_process
        self.name = "?"

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        if self.get_command is None:
            raise InstrumentError(f"{self.name} cannot be read back from the instrument")
        reply = obj.ask(self.get_command)
        try:
            value = self.get_process(reply)
        except (TypeError, ValueError) as exc:
            raise InstrumentError(
                f"reply {reply!r} to {self.get_command!r} is not a valid {self.name}"
            ) from exc
        if self.map_values and isinstance(value, str):
            for key, text in self.map_values.items():
                if text.upper() == str(value).upper():
                    return key
        return value

    def __set__(self, obj: Any, value: Any) -> None:
        if self.set_command is None:
            raise InstrumentError(f"{self.name} is read-only")
        if self.validator is not None:
            value = self.validator(value, self.values, self.name)
        if self.map_values is not None:
            value = self.map_values[value]
        obj.write(self.set_command.format(value))


def measurement(
    get_command: str, doc: str, *, get_process: Callable[[str], Any] = str.strip
) -> control:
    """A read-only property (PyMeasure's ``Instrument.measurement``)."""
    return control(get_command, None, doc, get_process=get_process)


def on_off(reply: str) -> bool:
    text = reply.strip().upper()
    if text in ("1", "ON"):
        return True
    if text in ("0", "OFF"):
        return False
    raise ValueError(reply)


class Instrument:
    """An instrument on any transport (a VISA resource string or an adapter object); the
    drivers declare their commands as ``control`` / ``measurement`` class attributes."""

    def __init__(self, adapter: Transport | str, options: VisaOptions | None = None) -> None:
        self.adapter = open_transport(adapter, options) if isinstance(adapter, str) else adapter

    def write(self, command: str) -> None:
        self.adapter.write(command)

    def ask(self, command: str) -> str:
        return self.adapter.query(command)

    def close(self) -> None:
        self.adapter.close()
