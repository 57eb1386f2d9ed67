"""``ros2 service list [-t]`` and ``ros2 service call SRV TYPE 'yaml'``."""

from __future__ import annotations

import argparse

from .errors import CliError
from .graph import DEFAULT_SPIN_TIME, graph_node, is_hidden
from .msg_types import get_class, normalize_type, parse_yaml_values, set_fields


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("service", help="Various service related sub-commands")
    verbs = p.add_subparsers(dest="service_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available services")
    lst.add_argument("-t", "--show-types", action="store_true",
                     help="Additionally show the service type")
    lst.add_argument("-c", "--count-services", action="store_true",
                     help="Only display the number of services discovered")
    lst.add_argument("--include-hidden-services", action="store_true",
                     help="Consider hidden services as well")
    lst.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME, metavar="SECONDS")
    lst.set_defaults(func=_list)
    call = verbs.add_parser("call", help="Call a service")
    call.add_argument("service_name", help="Name of the ROS service to call to (e.g. '/add')")
    call.add_argument("service_type", help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    call.add_argument("values", nargs="?", default="{}",
                      help="Values to fill the request with in YAML format")
    call.add_argument("-r", "--rate", type=float, default=None, metavar="N",
                      help="Repeat the call at a specific rate in Hz (not supported here)")
    call.add_argument("--timeout", type=float, default=10.0, metavar="SECONDS",
                      help="Give up waiting for the service / response after this time "
                           "(default: 10; the real ros2 waits forever)")
    call.set_defaults(func=_call)


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time) as g:
        services = [(n, t) for n, t in g.node.get_service_names_and_types()
                    if args.include_hidden_services or not is_hidden(n)]
    if args.count_services:
        print(len(services))
        return 0
    for name, types in sorted(services):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _call(args: argparse.Namespace) -> int:
    if args.rate is not None:
        raise CliError("--rate is not supported by this ros2 service call; call it in a loop")
    srv = get_class(normalize_type(args.service_type, "srv"), "srv")
    request = set_fields(srv.Request(), parse_yaml_values(args.values, "request"))
    with graph_node(0.0) as g:
        client = g.node.create_client(srv, args.service_name)
        print("waiting for service to become available...", flush=True)
        if not g.spin_until(client.service_is_ready, args.timeout):
            raise CliError(f"Service '{args.service_name}' ({args.service_type}) did not become "
                           f"available within {args.timeout:g} s")
        print(f"requester: making request: {request!r}\n", flush=True)
        future = client.call_async(request)
        if not g.spin_until(future.done, args.timeout):
            raise CliError(f"No response from '{args.service_name}' within {args.timeout:g} s")
        print(f"response:\n{future.result()!r}\n")
    return 0
