"""``ros2 param get | set | list | describe | dump | load | delete``.

Output, streams and exit codes as ros2param (jazzy): a set that the node refuses prints
``Setting parameter failed: <reason>`` on stderr and exits 0, as the real command does; only
a node or service that cannot be reached is exit code 1.
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any

import yaml

from .errors import CliError
from .graph import add_spin_time, graph_node
from .verb_node import node_names

_LABELS = {
    1: "Boolean value is:",
    2: "Integer value is:",
    3: "Double value is:",
    4: "String value is:",
    5: "Byte values are:",
    6: "Boolean values are:",
    7: "Integer values are:",
    8: "Double values are:",
    9: "String values are:",
}
TYPE_NAMES = {
    0: "not set",
    1: "boolean",
    2: "integer",
    3: "double",
    4: "string",
    5: "byte array",
    6: "boolean array",
    7: "integer array",
    8: "double array",
    9: "string array",
}
DEFAULT_TIMEOUT = 5.0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("param", help="Various param related sub-commands")
    verbs = p.add_subparsers(dest="param_verb", metavar="Commands", required=True)

    get = _verb(verbs, "get", "Get parameter", _get)
    get.add_argument("parameter_name", help="Name of the parameter")
    get.add_argument("--hide-type", action="store_true", help="Hide the type information")

    put = _verb(verbs, "set", "Set parameter", _set)
    put.add_argument("parameter_name", help="Name of the parameter")
    put.add_argument(
        "value", help="Value of the parameter (read as YAML: 1, 2.0, true, text, [1, 2])"
    )

    delete = _verb(verbs, "delete", "Delete parameter", _delete)
    delete.add_argument("parameter_name", help="Name of the parameter")

    describe = _verb(
        verbs, "describe", "Show descriptive information about declared parameters", _describe
    )
    describe.add_argument("parameter_names", nargs="+", help="Names of the parameters")

    _verb(verbs, "dump", "Show all of the parameters of a node in a YAML file format", _dump)

    load = _verb(verbs, "load", "Load parameter file for a node", _load)
    load.add_argument("parameter_file", help="Parameter file")
    load.add_argument(
        "--no-use-wildcard",
        action="store_true",
        help="Do not load parameters in the '/**' namespace into the node",
    )

    lst = verbs.add_parser("list", help="Output a list of available parameters")
    lst.add_argument("node_name", nargs="?", help="Name of the ROS node")
    lst.add_argument(
        "--filter",
        nargs=1,
        help="Only parameters matching the regex expression "
        "will be showed. Supports `re` regex syntax.",
    )
    lst.add_argument(
        "--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well"
    )
    lst.add_argument(
        "--param-prefixes",
        nargs="+",
        default=[],
        help="Only list parameters with the provided prefixes",
    )
    lst.add_argument(
        "--param-type", action="store_true", help="Print parameter types with parameter names"
    )
    add_spin_time(lst)
    lst.set_defaults(func=_list)


def _verb(
    verbs: argparse._SubParsersAction, name: str, help_text: str, func: Any
) -> argparse.ArgumentParser:
    p = verbs.add_parser(name, help=help_text)
    p.add_argument("node_name", help="Name of the ROS node")
    p.add_argument(
        "--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        metavar="N",
        help="Wait for N seconds until node becomes available "
        f"(default {DEFAULT_TIMEOUT:g} sec; the real ros2 waits 1 s, for a "
        "graph its daemon already knows)",
    )
    add_spin_time(p)
    p.set_defaults(func=func)
    return p


def absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _wait_for_node(g: Any, node: str, include_hidden: bool, timeout: float) -> None:
    if not g.spin_until(lambda: node in node_names(g, include_hidden), timeout):
        raise CliError("Node not found", prefix=False)


def _client(g: Any, node: str) -> Any:
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(g.node, node)
    if not g.spin_until(client.services_are_ready, DEFAULT_TIMEOUT):
        raise CliError(
            f"Wait for service timed out waiting for parameter services for node {node}",
            prefix=False,
        )
    return client


def _result(g: Any, future: Any, node: str, what: str) -> Any:
    if not g.spin_until(future.done, DEFAULT_TIMEOUT) or future.result() is None:
        raise CliError(
            f"Exception while calling {what} service of node '{node}': "
            f"{future.exception() or 'no response within 5 s'}",
            prefix=False,
        )
    return future.result()


def parameter_value(text: str) -> Any:
    """A command-line value -> ParameterValue, typed as ``ros2 param set`` types it (rclpy's
    get_parameter_value). Text that YAML reads as something else (a mapping, a date, or not at
    all) stays a string instead of failing inside rclpy."""
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rclpy.parameter import get_parameter_value

    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError:
        parsed = object()  # not YAML: the text itself
    plain = (bool, int, float, str, list, type(None))
    if (
        not isinstance(parsed, plain)
        or isinstance(parsed, list)
        and not all(isinstance(v, (bool, int, float, str)) for v in parsed)
    ):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)
    ints = [parsed] if isinstance(parsed, int) else parsed if isinstance(parsed, list) else []
    for v in ints:
        if isinstance(v, int) and not isinstance(v, bool) and not -(2**63) <= v < 2**63:
            raise CliError(
                f"Invalid parameter value {text!r}: integer {v} is out of the "
                "int64 range of ROS parameters"
            )
    return get_parameter_value(string_value=text)


def format_value(value: Any, hide_type: bool) -> str:
    """The line ``param get`` prints for a ParameterValue."""
    from rclpy.parameter import parameter_value_to_python

    if value.type == 0:
        return "None" if hide_type else "Parameter not set."
    if value.type not in _LABELS:
        raise CliError(f"Unknown parameter type '{value.type}'", prefix=False)
    content = parameter_value_to_python(value)
    return str(content) if hide_type else f"{_LABELS[value.type]} {content}"


def _get(args: argparse.Namespace) -> int:
    node = absolute(args.node_name)
    with graph_node(0.0) as g:
        _wait_for_node(g, node, args.include_hidden_nodes, args.timeout)
        client = _client(g, node)
        res = _result(g, client.get_parameters([args.parameter_name]), node, "get_parameters")
    if not res.values:
        raise CliError("Parameter not set", prefix=False)
    print(format_value(res.values[0], args.hide_type))
    return 0


def _set_one(args: argparse.Namespace, value: Any, ok: str, failed: str) -> int:
    from rcl_interfaces.msg import Parameter

    node = absolute(args.node_name)
    with graph_node(0.0) as g:
        _wait_for_node(g, node, args.include_hidden_nodes, args.timeout)
        client = _client(g, node)
        res = _result(
            g,
            client.set_parameters([Parameter(name=args.parameter_name, value=value)]),
            node,
            "set_parameters",
        )
    result = res.results[0]
    text = (ok if result.successful else failed) + (f": {result.reason}" if result.reason else "")
    # A refusal is the node's answer, not a failure of the command: exit code 0 (ros2param).
    print(text, file=sys.stdout if result.successful else sys.stderr)
    return 0


def _set(args: argparse.Namespace) -> int:
    return _set_one(
        args, parameter_value(args.value), "Set parameter successful", "Setting parameter failed"
    )


def _delete(args: argparse.Namespace) -> int:
    from rcl_interfaces.msg import ParameterValue

    return _set_one(
        args, ParameterValue(type=0), "Deleted parameter successfully", "Deleting parameter failed"
    )


def format_descriptor(d: Any) -> str:
    lines = [f"Parameter name: {d.name}", f"  Type: {TYPE_NAMES.get(d.type, d.type)}"]
    if d.description:
        lines.append(f"  Description: {d.description}")
    lines.append("  Constraints:")
    if d.read_only:
        lines.append("    Read only: true")
    ranges = list(d.floating_point_range) + list(d.integer_range)
    if ranges:
        lines += [f"    Min value: {ranges[0].from_value}", f"    Max value: {ranges[0].to_value}"]
        if ranges[0].step:
            lines.append(f"    Step: {ranges[0].step}")
    if d.additional_constraints:
        lines.append(f"    Additional constraints: {d.additional_constraints}")
    return "\n".join(lines)


def _describe(args: argparse.Namespace) -> int:
    node = absolute(args.node_name)
    with graph_node(0.0) as g:
        _wait_for_node(g, node, args.include_hidden_nodes, args.timeout)
        client = _client(g, node)
        res = _result(
            g, client.describe_parameters(args.parameter_names), node, "describe_parameters"
        )
    for descriptor in res.descriptors:
        print(format_descriptor(descriptor))
    return 0


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """{'a.b': 1} -> {'a': {'b': 1}}: parameter names split at '.', as a params file nests."""
    out: dict[str, Any] = {}
    for name, value in flat.items():
        parts = name.split(".")
        here = out
        for part in parts[:-1]:
            here = here.setdefault(part, {})
        here[parts[-1]] = value
    return out


def dump_text(node: str, values: dict[str, Any]) -> str:
    """``param dump``'s YAML (keys sorted, block style) and the empty line print() adds."""
    return yaml.dump({node: {"ros__parameters": nest(values)}}, default_flow_style=False) + "\n"


def _dump(args: argparse.Namespace) -> int:
    from rclpy.parameter import parameter_value_to_python

    node = absolute(args.node_name)
    with graph_node(0.0) as g:
        _wait_for_node(g, node, args.include_hidden_nodes, args.timeout)
        client = _client(g, node)
        names = sorted(_result(g, client.list_parameters(), node, "list_parameters").result.names)
        res = _result(g, client.get_parameters(names), node, "get_parameters")
    values = {n: parameter_value_to_python(v) for n, v in zip(names, res.values)}
    print(dump_text(node, values), end="")
    return 0


def _load(args: argparse.Namespace) -> int:
    from rclpy.parameter import parameter_dict_from_yaml_file

    node = absolute(args.node_name)
    use_wildcard = not args.no_use_wildcard
    try:
        params = list(parameter_dict_from_yaml_file(args.parameter_file, use_wildcard).values())
    except OSError as exc:
        raise CliError(
            f"Cannot read the parameter file '{args.parameter_file}': {exc.strerror}"
        ) from None
    except (RuntimeError, yaml.YAMLError, AttributeError, TypeError) as exc:
        detail = " ".join(str(exc).split())
        raise CliError(
            f"'{args.parameter_file}' is not a valid ROS parameter file "
            f"(<node>: {{ros__parameters: {{name: value}}}}): {detail}"
        ) from None
    with graph_node(0.0) as g:
        _wait_for_node(g, node, args.include_hidden_nodes, args.timeout)
        client = _client(g, node)
        res = _result(g, client.set_parameters(params), node, "set_parameters")
    for param, result in zip(params, res.results):
        if result.successful:
            print(
                f"Set parameter {param.name} successful"
                + (f": {result.reason}" if result.reason else "")
            )
        else:
            print(
                f"Set parameter {param.name} failed"
                + (f": {result.reason}" if result.reason else ""),
                file=sys.stderr,
            )
    return 0


def _list(args: argparse.Namespace) -> int:
    regex = re.compile(args.filter[0]) if args.filter else None
    wanted = absolute(args.node_name) if args.node_name else None
    with graph_node(0.0) as g:
        if wanted:
            # Only this node matters: stop waiting as soon as it is there.
            g.spin_until(
                lambda: wanted in node_names(g, args.include_hidden_nodes), args.spin_time
            )
        else:
            g.wait_for_discovery(args.spin_time)
        nodes = node_names(g, args.include_hidden_nodes)
        if wanted:
            if wanted not in nodes:
                raise CliError("Node not found", prefix=False)
            nodes = [wanted]
        # ros2param sorts its (name, namespace, full name) tuples: by base name first.
        from .verb_node import split_node_name

        nodes = sorted(set(nodes), key=lambda n: (*split_node_name(n), n))
        for node in nodes:
            _print_node_params(g, node, args, regex, show_node=not wanted)
    return 0


def _print_node_params(
    g: Any, node: str, args: argparse.Namespace, regex: Any, show_node: bool
) -> None:
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(g.node, node)
    if not g.spin_until(client.services_are_ready, DEFAULT_TIMEOUT):
        print(
            f"Wait for service timed out waiting for parameter services for node {node}",
            file=sys.stderr,
        )
        return
    future = client.list_parameters(prefixes=args.param_prefixes)
    if not g.spin_until(future.done, DEFAULT_TIMEOUT) or future.result() is None:
        print(
            f"Exception while calling service of node '{node}': "
            f"{future.exception() or 'no response within 5 s'}",
            file=sys.stderr,
        )
        return
    names = sorted(future.result().result.names)
    if regex is not None:
        names = [n for n in names if regex.match(n)]
    if show_node and names:
        print(f"{node}:")
    types: dict[str, str] = {}
    if args.param_type and names:
        res = _result(g, client.describe_parameters(names), node, "describe_parameters")
        types = {d.name: TYPE_NAMES.get(d.type, str(d.type)) for d in res.descriptors}
    for name in names:
        print(f"  {name} (type: {types.get(name, 'not set')})" if args.param_type else f"  {name}")
