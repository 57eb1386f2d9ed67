"""``ros2 service list | type | find | call``."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .errors import CliError
from .graph import add_spin_time, graph_node, is_hidden, print_found, print_types
from .msg_types import get_class, normalize_type, parse_yaml_values, set_fields


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("service", help="Various service related sub-commands")
    p.add_argument(
        "--include-hidden-services", action="store_true", help="Consider hidden services as well"
    )
    verbs = p.add_subparsers(dest="service_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available services")
    lst.add_argument(
        "-t", "--show-types", action="store_true", help="Additionally show the service type"
    )
    lst.add_argument(
        "-c",
        "--count-services",
        action="store_true",
        help="Only display the number of services discovered",
    )
    _hidden(lst)
    add_spin_time(lst)
    lst.set_defaults(func=_list)
    typ = verbs.add_parser("type", help="Output a service's type")
    typ.add_argument(
        "service_name", help="Name of the ROS service to get type (e.g. '/talker/list_parameters')"
    )
    _hidden(typ)
    add_spin_time(typ)
    typ.set_defaults(func=_type)
    find = verbs.add_parser("find", help="Output a list of available services of a given type")
    find.add_argument(
        "service_type",
        help="Name of the ROS service type to filter for "
        "(e.g. 'rcl_interfaces/srv/ListParameters')",
    )
    find.add_argument(
        "-c",
        "--count-services",
        action="store_true",
        help="Only display the number of services discovered",
    )
    _hidden(find)
    add_spin_time(find)
    find.set_defaults(func=_find)
    call = verbs.add_parser("call", help="Call a service")
    call.add_argument("service_name", help="Name of the ROS service to call to (e.g. '/add')")
    call.add_argument("service_type", help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    source = call.add_mutually_exclusive_group()
    source.add_argument(
        "values", nargs="?", default="{}", help="Values to fill the request with in YAML format"
    )
    source.add_argument("--stdin", action="store_true", help="Read values from standard input")
    call.add_argument(
        "-r",
        "--rate",
        type=float,
        default=None,
        metavar="N",
        help="Repeat the call at a specific rate in Hz",
    )
    call.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="Give up waiting for the service / a response after this time "
        "(default: 10; the real ros2 waits forever)",
    )
    call.set_defaults(func=_call)


def _hidden(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--include-hidden-services",
        action="store_true",
        default=argparse.SUPPRESS,
        help="Consider hidden services as well",
    )


def _services(args: argparse.Namespace, g: Any) -> list[tuple[str, list[str]]]:
    return [
        (n, t)
        for n, t in g.node.get_service_names_and_types()
        if args.include_hidden_services or not is_hidden(n)
    ]


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        services = _services(args, g)
    if args.count_services:
        print(len(services))
        return 0
    for name, types in services:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _type(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        entries = _services(args, g)
    return print_types(entries, args.service_name)


def _find(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        entries = _services(args, g)
    return print_found(entries, args.service_type, args.count_services)


def build_request(srv: Any, text: str) -> Any:
    """The request filled from YAML, every value checked (a refusal is exit code 1)."""
    request = srv.Request()
    set_fields(request, parse_yaml_values(text, "request"))
    return request


def _call(args: argparse.Namespace) -> int:
    if args.rate is not None and args.rate <= 0:
        raise CliError(f"--rate {args.rate:g} must be greater than zero")
    srv = get_class(normalize_type(args.service_type, "srv"), "srv")
    if not hasattr(srv, "Request") or not hasattr(srv, "Response"):
        raise CliError(f"'{args.service_type}' is not a service type", prefix=False)
    request = build_request(srv, sys.stdin.read() if args.stdin else args.values)
    with graph_node(0.0) as g:
        client = g.node.create_client(srv, args.service_name)
        if not client.service_is_ready():
            print("waiting for service to become available...", flush=True)
            if not g.spin_until(client.service_is_ready, args.timeout):
                raise CliError(
                    f"Service '{args.service_name}' ({args.service_type}) did not "
                    f"become available within {args.timeout:g} s"
                )
        while True:
            print(f"requester: making request: {request!r}\n", flush=True)
            started = time.monotonic()
            future = client.call_async(request)
            if not g.spin_until(future.done, args.timeout):
                raise CliError(f"No response from '{args.service_name}' within {args.timeout:g} s")
            print(f"response:\n{future.result()!r}\n", flush=True)
            if args.rate is None:
                break
            g.spin_for(max(0.0, started + 1.0 / args.rate - time.monotonic()))
    return 0
