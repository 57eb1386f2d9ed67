"""Parameter tables as data: what a node accepts, checked in one place (no rclpy here).

A ``ParamTable`` holds, per parameter, its default (whose type is the parameter's type), a
description with the unit, an inclusive range or a set of choices, and whether it may change
while the node runs. ``check`` is the only validator: the node layer calls it for start-up
values (overrides and params files, before anything is declared) and, from the on-set
callback, for run-time values, so both get the same answer. Refusals name the parameter, the
value and the bound.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from leaf_common.errors import CommonError

# rclpy's own parameters and per-topic QoS overrides are known to every node.
ALWAYS_KNOWN = ("use_sim_time",)
KNOWN_PREFIXES = ("qos_overrides.",)

EXECUTORS = ("events", "single_threaded")

_KINDS = ("bool", "int", "float", "str", "bool[]", "int[]", "float[]", "str[]")


class ParamError(CommonError):
    """A parameter value the node refuses (the message names parameter, value and bound)."""


@dataclass(frozen=True)
class Param:
    """One parameter. ``lo``/``hi`` bound numbers (and every element of a number array);
    ``choices`` lists allowed values, a string ending in ``*`` admitting that prefix;
    ``dynamic`` parameters may change while the node runs (the others are read at start-up and
    declared read-only); ``nan_ok`` admits NaN besides the range (meaning "not set")."""

    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple = ()
    dynamic: bool = False
    nan_ok: bool = False
    kind: str = ""  # inferred from the default; needed for an empty array default

    def __post_init__(self) -> None:
        if not self.kind:
            object.__setattr__(self, "kind", _kind_of(self.default))
        if self.kind not in _KINDS:
            raise ParamError(f"parameter kind {self.kind!r} is not one of {', '.join(_KINDS)}")
        if (self.lo is None) != (self.hi is None):
            raise ParamError("a range needs both lo and hi")

    @property
    def number(self) -> bool:
        return self.kind.rstrip("[]") in ("int", "float")

    def bound_text(self) -> str:
        """The bound as a user reads it: '0..30', 'one of tip, stem', '0..180 or NaN'."""
        parts = []
        if self.lo is not None:
            parts.append(f"{_num(self.lo)}..{_num(self.hi)}")
        if self.choices:
            parts.append("one of " + ", ".join(str(c) for c in self.choices))
        text = " and ".join(parts)
        if self.nan_ok:
            text = f"{text} or NaN" if text else "a number or NaN"
        return text


def _kind_of(default: Any) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "str"
    if isinstance(default, list | tuple) and default:
        return _kind_of(default[0]) + "[]"
    raise ParamError(f"cannot infer the parameter kind of {default!r}: give kind=")


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


_PLURALS = {"bool": "booleans", "int": "integers", "float": "numbers", "str": "strings"}
_TYPE_WORDS = {
    "bool": "a boolean (true/false)",
    "int": "an integer",
    "float": "a number",
    "str": "a string",
}


def _type_word(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    return "not set" if value is None else type(value).__name__


def executor_param(default: str = "events", why: str = "") -> Param:
    """The node layer's ``executor`` parameter (``run_node`` reads it). Every table has it
    (``LAYER``); a node that cannot run the EventsExecutor declares its own with
    ``executor_param("single_threaded", why=...)``: then single_threaded is the only choice
    and the reason shows in ``ros2 param describe`` and docs/nodes.md."""
    text = (
        "rclpy executor: events (rclpy.experimental EventsExecutor: ~4x less CPU per "
        "message) or single_threaded (rclpy's default, the fallback)"
    )
    if why:
        return Param(default, f"{text}; here {default} only: {why}", choices=(default,))
    return Param(default, text, choices=EXECUTORS)


# Parameters of the node layer itself: part of every ParamTable unless the node's own table
# gives the entry (docs/nodes.md lists them once).
LAYER = {"executor": executor_param()}


class ParamTable:
    """The parameters of one node, in declaration order, then the layer's (``LAYER``) that
    the node does not give itself."""

    def __init__(self, node_name: str, params: Mapping[str, Param]) -> None:
        self.node_name = node_name
        self.params = dict(params)
        for name, p in LAYER.items():
            self.params.setdefault(name, p)

    def own(self) -> dict[str, Param]:
        """The node's parameters without the layer's defaults (a node's override included)."""
        return {n: p for n, p in self.params.items() if LAYER.get(n) is not p}

    def __contains__(self, name: str) -> bool:
        return name in self.params

    def __getitem__(self, name: str) -> Param:
        return self.params[name]

    def __iter__(self):
        return iter(self.params)

    def defaults(self) -> dict[str, Any]:
        return {
            n: (list(p.default) if isinstance(p.default, tuple) else p.default)
            for n, p in self.params.items()
        }

    def coerce(self, name: str, value: Any) -> Any:
        """An integer given for a float parameter becomes a float (``-p wind_speed:=6``);
        anything else is returned as it is (``check`` judges it)."""
        p = self.params.get(name)
        if p is None:
            return value
        if p.kind == "float" and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if (
            p.kind == "float[]"
            and isinstance(value, list | tuple)
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            return [float(v) for v in value]
        if isinstance(value, tuple):
            return list(value)
        return value

    def check(self, name: str, value: Any, running: bool = False) -> str | None:
        """Why ``value`` is refused for ``name`` (one line), or None when it is accepted."""
        p = self.params.get(name)
        if p is None:
            return None
        if running and not p.dynamic:
            return (
                f"{name} is read at start-up and cannot change while {self.node_name} "
                f"runs (asked {value!r}); restart it with -p {name}:=..."
            )
        base = p.kind.rstrip("[]")
        if p.kind.endswith("[]"):
            if not isinstance(value, list | tuple):
                return (
                    f"{name}={value!r} is {_type_word(value)}; expected a list of {_PLURALS[base]}"
                )
            items = list(value)
        else:
            items = [value]
        for v in items:
            reason = self._check_scalar(name, p, base, v, value)
            if reason:
                return reason
        return None

    def _check_scalar(self, name: str, p: Param, base: str, v: Any, whole: Any) -> str | None:
        shown = f"{name}={whole!r}"
        ok_type = {
            "bool": isinstance(v, bool),
            "int": isinstance(v, int) and not isinstance(v, bool),
            "float": isinstance(v, float),
            "str": isinstance(v, str),
        }[base]
        if not ok_type:
            expected = _TYPE_WORDS[base]
            bound = p.bound_text()
            return f"{shown} is {_type_word(v)}; expected {expected}" + (
                f" in {bound}" if bound and p.lo is not None else ""
            )
        if base == "float" and math.isnan(v):
            if p.nan_ok:
                return None
            return f"{shown} is not a number; allowed: {p.bound_text() or 'a finite number'}"
        if base == "float" and math.isinf(v) and p.lo is None:
            return f"{shown} is not finite"
        if p.lo is not None and not p.lo <= v <= p.hi:
            return f"{shown} is outside {p.bound_text()}"
        if p.choices and not any(_choice_ok(c, v) for c in p.choices):
            return f"{shown} is not allowed; {p.bound_text()}"
        return None

    def check_all(self, values: Mapping[str, Any]) -> list[str]:
        """Every refusal among start-up values (each one line)."""
        return [r for n, v in values.items() if (r := self.check(n, v)) is not None]

    def unknown(self, names: Iterable[str], declared: Iterable[str] = ()) -> list[str]:
        """A line for every name the node does not have (a typo in a params file or -p)."""
        known = set(self.params) | set(declared) | set(ALWAYS_KNOWN)
        lines = []
        for n in names:
            if n in known or n.startswith(KNOWN_PREFIXES):
                continue
            near = difflib.get_close_matches(n, sorted(known), n=1)
            hint = f"; did you mean {near[0]}?" if near else ""
            lines.append(f"unknown parameter {n!r} for {self.node_name}{hint}")
        return lines


def _choice_ok(choice: Any, value: Any) -> bool:
    if isinstance(choice, str) and choice.endswith("*") and isinstance(value, str):
        return value.startswith(choice[:-1])
    if isinstance(choice, bool) or isinstance(value, bool):
        return choice is value
    return choice == value
