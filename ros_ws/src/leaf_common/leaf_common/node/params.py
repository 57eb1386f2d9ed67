"""Declaring a node's parameter table once, with one validation path for every value.

``declare_params(node, table, validate=..., on_change=...)``:

1. start-up values (``-p``, params files, launch) are read before anything is declared,
   integers given for float parameters become floats, every value goes through
   ``ParamTable.check`` and the node's cross-parameter ``validate``; a refusal raises
   ``ParamError`` (one line naming parameter, value and bound; ``run_node`` exits 2 with it),
   and so does a key the node does not have (a typo in a params file);
2. each parameter is declared with a ``ParameterDescriptor`` (description, range or choices,
   read-only unless it may change while running), so ``ros2 param describe`` shows the table;
3. at run time a pre-set callback applies the same integer -> float rule, the on-set callback
   the same ``check`` and ``validate`` (nothing is changed yet, so a refusal changes nothing),
   and the post-set callback runs ``on_change`` -- side effects happen only after the values
   are accepted.

``NodeParams.set_many`` changes several parameters atomically (all or none), for services such
as sim_node's ``~/set_wind``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from leaf_common.node.spec import ParamError, ParamTable

Validate = Callable[[dict[str, Any]], "str | None"]
OnChange = Callable[[dict[str, Any]], None]


def descriptor(name: str, table: ParamTable) -> ParameterDescriptor:
    """The ParameterDescriptor of one table entry (what ``ros2 param describe`` prints)."""
    p = table[name]
    d = ParameterDescriptor(
        name=name, description=p.description, read_only=not p.dynamic, dynamic_typing=True
    )  # types are checked by ParamTable.check
    constraints = []
    if p.lo is not None and not p.nan_ok and p.kind in ("int", "float"):
        if p.kind == "int":
            d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
        else:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(p.lo), to_value=float(p.hi))
            ]
    elif p.bound_text():
        constraints.append(p.bound_text())
    if p.choices and p.lo is not None:
        constraints.append(p.bound_text())
    constraints.append(f"type {p.kind}")
    if not p.dynamic:
        constraints.append("read at start-up")
    d.additional_constraints = "; ".join(dict.fromkeys(constraints))
    return d


class NodeParams:
    """The accepted values of a node's parameters: ``params['wind_speed']``."""

    def __init__(self, node: Node, table: ParamTable, values: dict[str, Any]) -> None:
        self._node = node
        self.table = table
        self._values = values

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    @property
    def values(self) -> dict[str, Any]:
        return dict(self._values)

    def set_many(self, changes: Mapping[str, Any]) -> tuple[bool, str]:
        """Set several parameters at once, all or none; (accepted, reason)."""
        if not changes:
            return True, ""
        result = self._node.set_parameters_atomically(
            [Parameter(k, value=v) for k, v in changes.items()]
        )
        return bool(result.successful), result.reason


def declare_params(
    node: Node,
    table: ParamTable,
    validate: Validate | None = None,
    on_change: OnChange | None = None,
) -> NodeParams:
    """Declare ``table`` on ``node`` (see the module docstring); ParamError when refused."""
    if table.node_name != node.get_name():  # remapped (-r __node:=...): messages say so
        table = ParamTable(node.get_name(), table.params)
    overrides = _overrides(node)
    problems = table.unknown(overrides, declared=[n for n in overrides if node.has_parameter(n)])
    values = {}
    for name, default in table.defaults().items():
        raw = overrides[name].value if name in overrides else default
        values[name] = table.coerce(name, raw)
    problems += table.check_all(values)
    if not problems and validate is not None:
        reason = _run_validate(validate, values)
        if reason:
            problems.append(reason)
    if problems:
        raise ParamError("; ".join(problems))

    state = {"running": False}
    params = NodeParams(node, table, values)

    def pre_set(plist: list[Parameter]) -> list[Parameter]:
        out = []
        for prm in plist:
            value = table.coerce(prm.name, prm.value)
            out.append(prm if value is prm.value else Parameter(prm.name, value=value))
        return out

    def on_set(plist: list[Parameter]) -> SetParametersResult:
        if not state["running"]:
            return SetParametersResult(successful=True)  # start-up values: checked above
        changes = {}
        for prm in plist:
            if prm.name not in table:
                continue
            reason = table.check(prm.name, prm.value, running=True)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            changes[prm.name] = prm.value
        if changes and validate is not None:
            reason = _run_validate(validate, {**params._values, **changes})
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def post_set(plist: list[Parameter]) -> None:
        if not state["running"]:
            return
        changes = {p.name: p.value for p in plist if p.name in table}
        params._values.update(changes)
        if changes and on_change is not None:
            try:
                on_change(changes)
            except Exception as exc:  # the values are set: say so loudly, never crash the node
                node.get_logger().error(f"applying {', '.join(changes)} failed: {exc}")

    node.add_pre_set_parameters_callback(pre_set)
    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
    node.declare_parameters(
        "", [(n, v, descriptor(n, table)) for n, v in values.items()], ignore_override=True
    )
    state["running"] = True
    return params


def _run_validate(validate: Validate, values: dict[str, Any]) -> str | None:
    try:
        return validate(values)
    except ValueError as exc:  # every subsystem error is a ValueError (ModelError, ...)
        return str(exc)


def _overrides(node: Node) -> dict[str, Parameter]:
    """What was given for this node (``-p``, params files, launch): rclpy keeps it on the node
    and has no public accessor; a node built without any has an empty dict."""
    return dict(getattr(node, "_parameter_overrides", {}) or {})
