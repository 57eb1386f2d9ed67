"""Tab completion (argcomplete), as ros2cli registers it: packages, executables, interface types
and the names in the ROS graph.

``ros_ws/setup.bash`` registers ``ros2`` with bash (``register-python-argcomplete``); the shell
then runs the command with ``_ARGCOMPLETE`` set and ``main()`` answers through argcomplete
before parsing. Completers are attached by argument name (``dest``) in one place, so the verbs
stay plain argparse. Graph completers start a hidden node and wait for discovery (at most
GRAPH_SPIN_S), as the graph verbs do.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from typing import Any

from . import ament
from .errors import CliError

GRAPH_SPIN_S = 2.0


def packages(**_: Any) -> list[str]:
    return ament.package_names()


def executables(parsed_args: argparse.Namespace, **_: Any) -> list[str]:
    pkg = getattr(parsed_args, "package_name", None)
    try:
        return ament.executables(pkg) if pkg else []
    except CliError:
        return []


def _interfaces(kinds: tuple[str, ...]) -> list[str]:
    found = ament.interfaces()
    return sorted(name for kind in kinds for name in found.get(kind, []))


def message_types(**_: Any) -> list[str]:
    return _interfaces(("msg",))


def service_types(**_: Any) -> list[str]:
    return _interfaces(("srv",))


def interface_types(**_: Any) -> list[str]:
    return _interfaces(("msg", "srv", "action"))


def _graph(query: Callable[[Any], list[str]]) -> list[str]:
    from .graph import graph_node

    try:
        with graph_node(GRAPH_SPIN_S, discover=True) as g:
            return sorted(set(query(g)))
    except Exception:  # a completion must never print a traceback into the shell
        return []


def nodes(parsed_args: argparse.Namespace, **_: Any) -> list[str]:
    from .verb_node import node_names

    hidden = bool(
        getattr(parsed_args, "include_hidden_nodes", False) or getattr(parsed_args, "all", False)
    )
    return _graph(lambda g: node_names(g, hidden))


def topics(parsed_args: argparse.Namespace, **_: Any) -> list[str]:
    from .graph import is_hidden

    hidden = bool(getattr(parsed_args, "include_hidden_topics", False))
    return _graph(
        lambda g: [n for n, _ in g.node.get_topic_names_and_types() if hidden or not is_hidden(n)]
    )


def services(parsed_args: argparse.Namespace, **_: Any) -> list[str]:
    from .graph import is_hidden

    hidden = bool(getattr(parsed_args, "include_hidden_services", False))
    return _graph(
        lambda g: [
            n for n, _ in g.node.get_service_names_and_types() if hidden or not is_hidden(n)
        ]
    )


def parameters(parsed_args: argparse.Namespace, **_: Any) -> list[str]:
    """The parameter names of the node already typed (its list_parameters service)."""
    from .graph import graph_node

    node = getattr(parsed_args, "node_name", None)
    if not node:
        return []
    node = node if node.startswith("/") else "/" + node
    try:
        from rclpy.parameter_client import AsyncParameterClient

        with graph_node(0.0) as g:
            client = AsyncParameterClient(g.node, node)
            if not g.spin_until(client.services_are_ready, 2 * GRAPH_SPIN_S):
                return []
            future = client.list_parameters()
            if not g.spin_until(future.done, GRAPH_SPIN_S) or future.result() is None:
                return []
            return sorted(future.result().result.names)
    except Exception:  # a completion must never print a traceback into the shell
        return []


# Argument name -> completer; the same names as ros2cli's arguments (and their completers).
BY_DEST: dict[str, Callable[..., list[str]]] = {
    "package_name": packages,
    "executable_name": executables,
    "message_type": message_types,
    "topic_type": message_types,
    "service_type": service_types,
    "node_name": nodes,
    "topic_name": topics,
    "service_name": services,
    "parameter_name": parameters,
    "parameter_names": parameters,
}
# interface show's positional is called 'type'
BY_PROG_DEST = {("show", "type"): interface_types}


def attach(parser: argparse.ArgumentParser) -> None:
    """Set ``completer`` on every argument of ``parser`` and its sub-parsers that has one."""
    verb = parser.prog.split()[-1]
    for action in parser._actions:
        completer = BY_PROG_DEST.get((verb, action.dest)) or BY_DEST.get(action.dest)
        if completer is not None and not action.option_strings:
            action.completer = completer  # type: ignore[attr-defined]
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                attach(sub)


def autocomplete(parser: argparse.ArgumentParser) -> None:
    """Answer a completion request of the shell and exit; return at once otherwise."""
    if "_ARGCOMPLETE" not in os.environ:
        return  # a normal run: argcomplete is not even imported
    try:
        import argcomplete
    except ImportError:
        return
    attach(parser)
    argcomplete.autocomplete(parser, exclude=["-h", "--help"])
