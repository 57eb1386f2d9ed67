"""``ros2 topic list | info | echo | hz | pub``."""

from __future__ import annotations

import argparse

from . import topic_echo, topic_hz, topic_pub
from .graph import DEFAULT_SPIN_TIME, graph_node, is_hidden, resolve_topic


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("topic", help="Various topic related sub-commands")
    verbs = p.add_subparsers(dest="topic_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available topics")
    lst.add_argument("-t", "--show-types", action="store_true",
                     help="Additionally show the topic type")
    lst.add_argument("-c", "--count-topics", action="store_true",
                     help="Only display the number of topics discovered")
    lst.add_argument("--include-hidden-topics", action="store_true",
                     help="Consider hidden topics as well")
    _spin_time(lst)
    lst.set_defaults(func=_list)
    info = verbs.add_parser("info", help="Print information about a topic")
    info.add_argument("topic_name", help="Name of the ROS topic to get info (e.g. '/chatter')")
    info.add_argument("-v", "--verbose", action="store_true",
                      help="Prints detailed information like the node name, node namespace, "
                           "topic type, GUID and QoS Profile of the publishers and subscribers")
    _spin_time(info, 3.0)
    info.set_defaults(func=_info)
    topic_echo.add_parser(verbs, _spin_time)
    topic_hz.add_parser(verbs, _spin_time)
    topic_pub.add_parser(verbs)


def _spin_time(p: argparse.ArgumentParser, default: float = DEFAULT_SPIN_TIME) -> None:
    p.add_argument("--spin-time", type=float, default=default, metavar="SECONDS",
                   help=f"Spin time in seconds to wait for discovery (default: {default:g})")
    p.add_argument("--no-daemon", action="store_true",
                   help="Accepted for compatibility: this command never uses a daemon")


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time) as g:
        topics = [(n, t) for n, t in g.node.get_topic_names_and_types()
                  if args.include_hidden_topics or not is_hidden(n)]
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in sorted(topics):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _info(args: argparse.Namespace) -> int:
    with graph_node(0.0) as g:
        topic = resolve_topic(g.node, args.topic_name)
        # Wait for the topic within spin time, and a little more for all its endpoints.
        g.spin_until(lambda: bool(g.topic_types(topic)), args.spin_time)
        g.spin_for(0.2)
        types = g.topic_types(topic)
        if not types:
            print(f"Unknown topic '{topic}'")
            return 1
        pubs = g.node.get_publishers_info_by_topic(topic)
        subs = g.node.get_subscriptions_info_by_topic(topic)
    type_str = types[0] if len(types) == 1 else types
    print(f"Type: {type_str}")
    if args.verbose:
        print(f"\nPublisher count: {len(pubs)}\n")
        for info in pubs:
            print(info, end="\n\n")
        print(f"Subscription count: {len(subs)}\n")
        for info in subs:
            print(info, end="\n\n")
    else:
        print(f"Publisher count: {len(pubs)}")
        print(f"Subscription count: {len(subs)}")
    return 0
