"""``ros2 param get NODE NAME`` and ``ros2 param set NODE NAME VALUE``."""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from .errors import CliError
from .graph import graph_node

_LABELS = {1: ("Boolean value is:", "bool_value"), 2: ("Integer value is:", "integer_value"),
           3: ("Double value is:", "double_value"), 4: ("String value is:", "string_value"),
           5: ("Byte values are:", "byte_array_value"),
           6: ("Boolean values are:", "bool_array_value"),
           7: ("Integer values are:", "integer_array_value"),
           8: ("Double values are:", "double_array_value"),
           9: ("String values are:", "string_array_value")}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("param", help="Various param related sub-commands")
    verbs = p.add_subparsers(dest="param_verb", metavar="Commands", required=True)
    get = verbs.add_parser("get", help="Get parameter")
    get.add_argument("node_name", help="Name of the ROS node")
    get.add_argument("parameter_name", help="Name of the parameter")
    get.add_argument("--hide-type", action="store_true", help="Hide the type information")
    get.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS")
    get.set_defaults(func=_get)
    put = verbs.add_parser("set", help="Set parameter")
    put.add_argument("node_name", help="Name of the ROS node")
    put.add_argument("parameter_name", help="Name of the parameter")
    put.add_argument("value", help="Value of the parameter (YAML: 1, 2.0, true, text, [1, 2])")
    put.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS")
    put.set_defaults(func=_set)


def _node(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _call(g: Any, srv_type: Any, service: str, request: Any, timeout: float) -> Any:
    client = g.node.create_client(srv_type, service)
    if not g.spin_until(client.service_is_ready, timeout):
        raise CliError(f"Node not found: no parameter service '{service}' within {timeout:g} s")
    future = client.call_async(request)
    if not g.spin_until(future.done, timeout):
        raise CliError(f"No response from '{service}' within {timeout:g} s")
    return future.result()


def to_parameter_value(text: str) -> Any:
    """A command-line value -> rcl_interfaces/ParameterValue, typed like ``ros2 param set``."""
    from rcl_interfaces.msg import ParameterType, ParameterValue

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, list) and value and all(isinstance(v, bool) for v in value):
        pv.type, pv.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, value
    elif isinstance(value, list) and value and all(type(v) is int for v in value):
        pv.type, pv.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, value
    elif isinstance(value, list) and value and all(type(v) in (int, float) for v in value):
        pv.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        pv.double_array_value = [float(v) for v in value]
    elif isinstance(value, list) and all(isinstance(v, str) for v in value):
        pv.type, pv.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, value
    elif isinstance(value, list):
        raise CliError(f"Invalid parameter value {text!r}: a list must hold one type "
                       "(all bools, all numbers or all strings)")
    else:
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, text
    return pv


def _get(args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import GetParameters

    node = _node(args.node_name)
    with graph_node(0.0) as g:
        res = _call(g, GetParameters, f"{node}/get_parameters",
                    GetParameters.Request(names=[args.parameter_name]), args.timeout)
    value = res.values[0] if res.values else None
    if value is None or value.type == 0:
        print("Parameter not set.")
        return 1
    label, attr = _LABELS[value.type]
    content = getattr(value, attr)
    if value.type >= 5:
        content = list(content)
    print(content if args.hide_type else f"{label} {content}")
    return 0


def _set(args: argparse.Namespace) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    node = _node(args.node_name)
    param = Parameter(name=args.parameter_name, value=to_parameter_value(args.value))
    with graph_node(0.0) as g:
        res = _call(g, SetParameters, f"{node}/set_parameters",
                    SetParameters.Request(parameters=[param]), args.timeout)
    result = res.results[0]
    if result.successful:
        print("Set parameter successful")
        return 0
    print(f"Setting parameter failed: {result.reason}" if result.reason
          else "Setting parameter failed")
    return 1
