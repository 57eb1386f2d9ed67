"""Declaring and validating ROS parameters from one table (used by the nodes; imports rclpy).

Each entry: name -> (default, description, bound) where bound is (lo, hi), a tuple of allowed
strings (one ending in '*' is a prefix), a frozenset of allowed numbers, or None.
The node's on-set callback rejects a value with a reason naming parameter, value and bound.
"""

from __future__ import annotations

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)


def declare(node, table: dict) -> None:
    """Declare every parameter once, with its description and range (validated on set)."""
    node.add_on_set_parameters_callback(lambda params: check(table, params))
    for name, (default, description, bound) in table.items():
        desc = ParameterDescriptor(description=description)
        if isinstance(bound, frozenset):
            desc.additional_constraints = "one of: " + ", ".join(str(b) for b in sorted(bound))
        elif isinstance(bound, tuple) and len(bound) == 2 and not isinstance(bound[0], str):
            if isinstance(default, bool):
                pass
            elif isinstance(default, int):
                desc.integer_range = [IntegerRange(from_value=int(bound[0]),
                                                   to_value=int(bound[1]), step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(bound[0]), to_value=float(bound[1]))]
        elif isinstance(bound, tuple):
            desc.additional_constraints = "one of: " + ", ".join(bound)
        node.declare_parameter(name, default, desc)


def check(table: dict, params) -> SetParametersResult:
    for p in params:
        if p.name not in table:
            continue
        default, _, bound = table[p.name]
        value = p.value
        if bound is None:
            continue
        if isinstance(bound, frozenset):
            if value not in bound or isinstance(value, bool):
                return SetParametersResult(successful=False, reason=(
                    f"{p.name}={value!r} is not allowed; allowed: {sorted(bound)}"))
            continue
        if isinstance(bound[0], str):
            # an entry ending in '*' is a prefix (e.g. 'GPIB*' admits GPIB0::27::INSTR)
            if not any(str(value).startswith(b[:-1]) if b.endswith("*") else str(value) == b
                       for b in bound):
                return SetParametersResult(successful=False, reason=(
                    f"{p.name}={value!r} is not allowed; allowed: {', '.join(bound)}"))
        elif not isinstance(value, bool) and not bound[0] <= value <= bound[1]:
            return SetParametersResult(successful=False, reason=(
                f"{p.name}={value!r} is outside {bound[0]:g}..{bound[1]:g}"))
    return SetParametersResult(successful=True)


def values(node, table: dict) -> dict:
    return {name: node.get_parameter(name).value for name in table}
