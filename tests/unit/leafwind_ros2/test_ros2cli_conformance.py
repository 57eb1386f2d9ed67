"""The text, streams and exit codes of the ros2 verbs, pinned against ros2cli (jazzy).

Each expected text is written out by hand from the format in the jazzy sources (ros2node
verb/info.py, ros2topic verb/list.py, ros2param verb/*.py, ros2pkg verb/xml.py,
ros2interface verb/package.py), so a script written on a ROS machine reads the same output
here. No ROS graph: the graph is a stand-in object with rclpy's query methods.
"""

from types import SimpleNamespace

import pytest
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    ParameterValue,
)

from leafwind_ros2 import main as cli
from leafwind_ros2 import verb_node, verb_param, verb_topic
from leafwind_ros2.graph import local_participant_ids


class FakeNode:
    """The rclpy graph queries ``node info`` makes, answered from a table."""

    def __init__(self, endpoints):
        self.endpoints = endpoints

    def _by(self, kind):
        return lambda name, ns: self.endpoints.get((kind, ns, name), [])

    def __getattr__(self, attr):
        kinds = {
            "get_subscriber_names_and_types_by_node": "sub",
            "get_publisher_names_and_types_by_node": "pub",
            "get_service_names_and_types_by_node": "srv",
            "get_client_names_and_types_by_node": "cli",
        }
        if attr in kinds:
            return self._by(kinds[attr])
        raise AttributeError(attr)


def test_node_info_text(monkeypatch):
    import rclpy.action

    monkeypatch.setattr(
        rclpy.action, "get_action_server_names_and_types_by_node", lambda node, n, ns: []
    )
    monkeypatch.setattr(
        rclpy.action,
        "get_action_client_names_and_types_by_node",
        lambda node, n, ns: [("/_hidden_action", ["a/action/B"])],
    )
    node = FakeNode(
        {
            ("pub", "/rig", "sim"): [
                ("/rosout", ["rcl_interfaces/msg/Log"]),
                ("/model/state", ["leaf_interfaces/msg/HybridState"]),
                ("/rig/_private", ["std_msgs/msg/Empty"]),
            ],
            ("srv", "/rig", "sim"): [("/rig/sim/reset", ["std_srvs/srv/Trigger"])],
        }
    )
    text = verb_node.node_info_text(SimpleNamespace(node=node), "/rig/sim", False)
    # ros2node prints an empty section as the title and an empty line; hidden names dropped
    assert text == (
        "/rig/sim\n"
        "  Subscribers:\n"
        "\n"
        "  Publishers:\n"
        "    /rosout: rcl_interfaces/msg/Log\n"
        "    /model/state: leaf_interfaces/msg/HybridState\n"
        "  Service Servers:\n"
        "    /rig/sim/reset: std_srvs/srv/Trigger\n"
        "  Service Clients:\n"
        "\n"
        "  Action Servers:\n"
        "\n"
        "  Action Clients:\n"
        "\n"
    )
    shown = verb_node.node_info_text(SimpleNamespace(node=node), "/rig/sim", True)
    assert "    /rig/_private: std_msgs/msg/Empty\n" in shown
    assert "  Action Clients:\n    /_hidden_action: a/action/B\n" in shown


def test_node_names_hide_only_underscore_base_names():
    g = SimpleNamespace(
        node=SimpleNamespace(
            get_node_names_and_namespaces=lambda: [
                ("sim", "/"),
                ("_ros2cli_1", "/"),
                ("cam", "/_hidden_ns"),
                ("tracker", "/rig"),
            ]
        )
    )
    assert verb_node.node_names(g, False) == ["/sim", "/_hidden_ns/cam", "/rig/tracker"]
    assert "/_ros2cli_1" in verb_node.node_names(g, True)
    assert verb_node.split_node_name("/rig/tracker") == ("tracker", "/rig")
    assert verb_node.split_node_name("sim") == ("sim", "/")


def test_topic_list_verbose_text():
    info = [
        ("/chatter", ["std_msgs/msg/String"], 2, 1),
        ("/parameter_events", ["rcl_interfaces/msg/ParameterEvent"], 1, 0),
        ("/quiet", ["std_msgs/msg/Empty"], 0, 3),
    ]
    assert verb_topic.format_verbose_list(info) == (
        "Published topics:\n"
        " * /chatter [std_msgs/msg/String] 2 publishers\n"
        " * /parameter_events [rcl_interfaces/msg/ParameterEvent] 1 publisher\n"
        "\n"
        "Subscribed topics:\n"
        " * /chatter [std_msgs/msg/String] 1 subscriber\n"
        " * /quiet [std_msgs/msg/Empty] 3 subscribers\n"
        "\n"
    )


def test_param_get_lines():
    def value(**kw):
        return ParameterValue(**kw)

    assert (
        verb_param.format_value(value(type=3, double_value=2.0), False) == "Double value is: 2.0"
    )
    assert (
        verb_param.format_value(value(type=1, bool_value=True), False) == "Boolean value is: True"
    )
    assert (
        verb_param.format_value(value(type=7, integer_array_value=[1, 2]), False)
        == "Integer values are: [1, 2]"
    )
    assert (
        verb_param.format_value(value(type=9, string_array_value=["a"]), False)
        == "String values are: ['a']"
    )
    assert verb_param.format_value(value(type=4, string_value="x"), True) == "x"
    # a declared parameter without a value: printed, exit code 0
    assert verb_param.format_value(value(type=0), False) == "Parameter not set."


@pytest.mark.parametrize(
    ("text", "ptype", "attr", "expected"),
    [
        ("1", ParameterType.PARAMETER_INTEGER, "integer_value", 1),
        ("1.0", ParameterType.PARAMETER_DOUBLE, "double_value", 1.0),
        ("true", ParameterType.PARAMETER_BOOL, "bool_value", True),
        ("hello", ParameterType.PARAMETER_STRING, "string_value", "hello"),
        ("[1, 2]", ParameterType.PARAMETER_INTEGER_ARRAY, "integer_array_value", [1, 2]),
        ("[1.0, 2.5]", ParameterType.PARAMETER_DOUBLE_ARRAY, "double_array_value", [1.0, 2.5]),
        ("[a, b]", ParameterType.PARAMETER_STRING_ARRAY, "string_array_value", ["a", "b"]),
        ("[1, 2.5]", ParameterType.PARAMETER_STRING, "string_value", "[1, 2.5]"),  # mixed: text
        ("{a: 1}", ParameterType.PARAMETER_STRING, "string_value", "{a: 1}"),
        ("a: b: c", ParameterType.PARAMETER_STRING, "string_value", "a: b: c"),
        ("2024-01-01", ParameterType.PARAMETER_STRING, "string_value", "2024-01-01"),
    ],
)
def test_param_set_types_values_as_the_real_command(text, ptype, attr, expected):
    pv = verb_param.parameter_value(text)
    assert pv.type == ptype
    got = getattr(pv, attr)
    assert (list(got) if attr.endswith("array_value") else got) == expected


def test_param_set_refusal_exits_0_and_goes_to_stderr(monkeypatch, capsys):
    # ros2param prints the node's refusal on stderr and returns None (exit code 0).
    from contextlib import contextmanager

    @contextmanager
    def fake_graph(*a, **kw):
        yield SimpleNamespace()

    result = SimpleNamespace(successful=False, reason="out of range Min: 0.1, Max: 100.0")
    monkeypatch.setattr(verb_param, "graph_node", fake_graph)
    monkeypatch.setattr(verb_param, "_wait_for_node", lambda *a: None)
    monkeypatch.setattr(
        verb_param, "_client", lambda g, n: SimpleNamespace(set_parameters=lambda params: None)
    )
    monkeypatch.setattr(verb_param, "_result", lambda *a: SimpleNamespace(results=[result]))
    rc = cli.main(["param", "set", "/sim", "rate_hz", "500.0"])
    out, err = capsys.readouterr()
    assert rc == 0
    assert (out, err) == ("", "Setting parameter failed: out of range Min: 0.1, Max: 100.0\n")
    result.successful, result.reason = True, ""
    assert cli.main(["param", "set", "/sim", "rate_hz", "5.0"]) == 0
    assert capsys.readouterr().out == "Set parameter successful\n"


def test_param_describe_text():
    d = ParameterDescriptor(
        name="rate_hz",
        type=3,
        description="heartbeat rate [Hz]",
        floating_point_range=[FloatingPointRange(from_value=0.1, to_value=100.0)],
    )
    assert verb_param.format_descriptor(d) == (
        "Parameter name: rate_hz\n"
        "  Type: double\n"
        "  Description: heartbeat rate [Hz]\n"
        "  Constraints:\n"
        "    Min value: 0.1\n"
        "    Max value: 100.0"
    )
    d = ParameterDescriptor(
        name="n",
        type=2,
        read_only=True,
        integer_range=[IntegerRange(from_value=1, to_value=9, step=2)],
        additional_constraints="odd",
    )
    assert verb_param.format_descriptor(d) == (
        "Parameter name: n\n  Type: integer\n  Constraints:\n    Read only: true\n"
        "    Min value: 1\n    Max value: 9\n    Step: 2\n    Additional constraints: odd"
    )


def test_param_dump_text_is_a_loadable_params_file(tmp_path):
    text = verb_param.dump_text(
        "/rig/sim", {"use_sim_time": False, "limits.max": 3, "limits.min": 1.5, "name": "a"}
    )
    assert text == (
        "/rig/sim:\n"
        "  ros__parameters:\n"
        "    limits:\n"
        "      max: 3\n"
        "      min: 1.5\n"
        "    name: a\n"
        "    use_sim_time: false\n"
        "\n"
    )
    path = tmp_path / "p.yaml"
    path.write_text(text)
    from rclpy.parameter import parameter_dict_from_yaml_file

    assert sorted(parameter_dict_from_yaml_file(str(path))) == [
        "limits.max",
        "limits.min",
        "name",
        "use_sim_time",
    ]


def test_param_load_names_a_bad_file_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("rate_hz: 3\n")
    assert cli.main(["param", "load", "/sim", str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not a valid ROS parameter file" in err
    assert cli.main(["param", "load", "/sim", str(tmp_path / "missing.yaml")]) == 1
    assert "Cannot read the parameter file" in capsys.readouterr().err


def test_pkg_xml(fake_prefix, capsys):
    share = fake_prefix / "share" / "alpha"
    share.joinpath("package.xml").write_text(
        '<?xml version="1.0"?>\n<!-- a comment -->\n<package format="3">\n'
        "  <name>alpha</name>\n  <version>1.2.3</version>\n"
        "  <depend>rclpy</depend>\n  <depend>std_msgs</depend>\n</package>\n"
    )
    assert cli.main(["pkg", "xml", "alpha", "-t", "depend"]) == 0
    assert capsys.readouterr().out == "rclpy\nstd_msgs\n"
    assert cli.main(["pkg", "xml", "alpha"]) == 0
    # ElementTree re-serialises: no declaration, no comment
    assert capsys.readouterr().out == (
        '<package format="3">\n  <name>alpha</name>\n  <version>1.2.3</version>\n'
        "  <depend>rclpy</depend>\n  <depend>std_msgs</depend>\n</package>\n"
    )
    assert cli.main(["pkg", "xml", "alpha", "-t", "nope"]) == 1
    assert capsys.readouterr().err == "XML tag not found\n"
    assert cli.main(["pkg", "xml", "beta"]) == 1
    assert capsys.readouterr().err == "Package XML manifest not found\n"
    assert cli.main(["pkg", "xml", "gamma"]) == 1
    assert capsys.readouterr().err == "Package not found\n"


def test_interface_package_and_packages(fake_prefix, capsys):
    index = fake_prefix / "share" / "ament_index" / "resource_index" / "rosidl_interfaces"
    index.mkdir(parents=True)
    index.joinpath("alpha").write_text(
        "msg/Beat.idl\nmsg/Beat.msg\nmsg/Alpha.idl\nmsg/Alpha.msg\nsrv/Reset.idl\n"
        "srv/Reset.srv\nmsg/Hidden_Detail.idl\n"
    )
    index.joinpath("beta").write_text("srv/Only.idl\nsrv/Only.srv\n")
    assert cli.main(["interface", "package", "alpha"]) == 0
    assert capsys.readouterr().out == "alpha/msg/Alpha\nalpha/msg/Beat\nalpha/srv/Reset\n"
    assert cli.main(["interface", "package", "-s", "alpha"]) == 0
    assert capsys.readouterr().out == "alpha/srv/Reset\n"
    assert cli.main(["interface", "package", "nope"]) == 1
    assert capsys.readouterr().err == "Unknown package 'nope'\n"
    assert cli.main(["interface", "packages"]) == 0
    assert capsys.readouterr().out == "alpha\nbeta\n"
    assert cli.main(["interface", "packages", "-m"]) == 0
    assert capsys.readouterr().out == "alpha\n"


def test_local_participants_are_read_from_bound_rtps_ports(tmp_path):
    # Domain 3: metatraffic unicast ports 7400 + 250 * 3 + 10 + 2 * id.
    rows = [
        "  sl  local_address rem_address   st",
        "   0: 0100007F:1FE0 00000000:0000 07",  # 8160 = id 0
        "   1: 00000000:1FE4 00000000:0000 07",  # 8164 = id 2
        "   2: 00000000:1FE1 00000000:0000 07",  # 8161: user unicast of id 0, not counted
        "   3: 00000000:1FA4 00000000:0000 07",
    ]  # 8100: another domain's range
    table = tmp_path / "udp"
    table.write_text("\n".join(rows) + "\n")
    assert local_participant_ids(3, (str(table), str(tmp_path / "missing"))) == {0, 2}


@pytest.mark.parametrize(
    "argv",
    [
        # command lines as written for the real ros2 (jazzy); each must parse here unchanged
        ["node", "info", "/sim_node", "--include-hidden", "--no-daemon", "--spin-time", "1"],
        ["node", "list", "-a", "-c"],
        ["param", "list", "/sim_node", "--param-type", "--filter", "wind.*"],
        ["param", "list", "--param-prefixes", "wind", "gust"],
        ["param", "dump", "/sim_node", "--timeout", "3"],
        ["param", "describe", "/sim_node", "wind_speed", "mu"],
        ["param", "load", "/sim_node", "p.yaml", "--no-use-wildcard"],
        ["param", "delete", "/sim_node", "mu"],
        ["param", "get", "/sim_node", "mu", "--hide-type", "--include-hidden-nodes"],
        ["topic", "list", "-v", "--include-hidden-topics"],
        ["topic", "--include-hidden-topics", "list", "-t"],
        ["topic", "type", "/chatter"],
        ["topic", "find", "std_msgs/msg/String", "-c"],
        ["topic", "echo", "/x", "--csv", "-i", "--no-lost-messages", "--filter", "m.data > 1"],
        ["topic", "echo", "/x", "std_msgs/msg/String", "--raw", "--once", "--timeout", "2"],
        ["topic", "pub", "-n", "talker", "--keep-alive", "0.5", "/x", "std_msgs/msg/String"],
        ["topic", "pub", "--stdin", "-t", "3", "/x", "std_msgs/msg/String"],
        ["service", "type", "/sim_node/reset"],
        ["service", "find", "std_srvs/srv/Trigger", "-c"],
        ["service", "--include-hidden-services", "list", "-t"],
        ["service", "call", "-r", "2", "/a", "std_srvs/srv/Trigger"],
        ["interface", "package", "-m", "std_msgs"],
        ["interface", "packages", "-s"],
        ["pkg", "xml", "leaf_sim", "--tag", "version"],
    ],
)
def test_real_command_lines_parse(argv):
    args = cli.build_parser().parse_args(argv)
    assert callable(args.func)


def test_echo_csv_text():
    from sensor_msgs.msg import Image, JointState
    from std_msgs.msg import Bool

    from leafwind_ros2.msg_yaml import to_csv

    js = JointState(name=["a", "b"], position=[0.1, 2.0])
    js.header.stamp.sec, js.header.stamp.nanosec, js.header.frame_id = 5, 250, "f"
    # nested fields inline, arrays flattened in place, empty arrays as empty columns
    assert to_csv(js) == "5,250,f,a,b,0.1,2.0,,"
    img = Image(height=2, encoding="mono8", data=[1, 2, 3])
    assert to_csv(img, truncate_length=2) == "0,0,,2,0,mo...,0,0,1,2,..."
    assert (
        to_csv(img, no_str=True, no_arr=True)
        == "0,0,<string length: <0>>,2,0,<string length: <5>>,0,0,"
        "<sequence type: uint8, length: 3>"
    )
    assert to_csv(Bool(data=True)) == "True"


def test_echo_output_per_format():
    from std_msgs.msg import Float64

    from leafwind_ros2.topic_echo import format_output

    args = SimpleNamespace(csv=False, no_arr=False, no_str=False, flow_style=False)
    info = {
        "source_timestamp": 1,
        "received_timestamp": 2,
        "publication_sequence_number": 3,
        "reception_sequence_number": 4,
    }
    assert format_output(Float64(data=0.5), None, args, 128) == "data: 0.5\n---\n"
    assert format_output(Float64(data=0.5), info, args, 128) == (
        "publication_sequence_number: 3\nreceived_timestamp: 2\nreception_sequence_number: 4\n"
        "source_timestamp: 1\n---\ndata: 0.5\n---\n"
    )
    args.csv = True
    assert format_output(Float64(data=0.5), None, args, 128) == "0.5\n"
    assert format_output(Float64(data=0.5), info, args, 128) == "1,2,3,4,0.5\n"
    # a selected non-message field (and --raw bytes) is printed with str(), in any format
    assert format_output("hello: leaf", None, args, 128) == "hello: leaf\n---\n"
    assert format_output(b"\x00\x01", None, args, 128) == "b'\\x00\\x01'\n---\n"


def test_echo_qos_adapts_to_publishers_unless_overridden(capsys):
    from rclpy.qos import DurabilityPolicy as D
    from rclpy.qos import ReliabilityPolicy as R

    from leafwind_ros2.qos_args import choose_qos

    def pub(rel, dur):
        return SimpleNamespace(qos_profile=SimpleNamespace(reliability=rel, durability=dur))

    def qos(argv, pubs):
        return choose_qos(
            cli.build_parser().parse_args(["topic", "echo", "/x", *argv]), "sensor_data", pubs
        )

    latched = pub(R.RELIABLE, D.TRANSIENT_LOCAL)
    q = qos([], [latched])
    assert (q.reliability, q.durability, q.depth) == (R.RELIABLE, D.TRANSIENT_LOCAL, 5)
    q = qos(["--qos-profile", "system_default"], [latched])  # a preset alone still adapts
    assert (q.reliability, q.durability) == (R.RELIABLE, D.TRANSIENT_LOCAL)
    q = qos([], [latched, pub(R.BEST_EFFORT, D.VOLATILE)])
    assert (q.reliability, q.durability) == (R.BEST_EFFORT, D.VOLATILE)
    assert capsys.readouterr().out.startswith(
        "Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE."
    )
    q = qos(["--qos-durability", "transient_local"], [latched])  # an override: no adapting
    assert (q.reliability, q.durability, q.depth) == (R.BEST_EFFORT, D.TRANSIENT_LOCAL, 5)
    q = qos(["--qos-depth", "0", "--qos-reliability", "reliable"], [])
    assert (q.reliability, q.depth) == (R.RELIABLE, 5)  # a depth of 0 is ignored, as there


def test_graph_verbs_answer_for_names_not_in_the_graph(monkeypatch, capsys):
    from contextlib import contextmanager

    from leafwind_ros2 import verb_service

    node = SimpleNamespace(
        get_node_names_and_namespaces=lambda: [("sim", "/")],
        get_topic_names_and_types=lambda: [("/chatter", ["std_msgs/msg/String"])],
        get_service_names_and_types=lambda: [("/sim/reset", ["std_srvs/srv/Trigger"])],
    )

    @contextmanager
    def fake_graph(*a, **kw):
        yield SimpleNamespace(node=node)

    for module in (verb_node, verb_topic, verb_service):
        monkeypatch.setattr(module, "graph_node", fake_graph)
    assert cli.main(["node", "info", "/nobody"]) == 1
    assert capsys.readouterr().err == "Unable to find node '/nobody'\n"
    assert cli.main(["service", "type", "/sim/nothing"]) == 1  # nothing printed, as ros2service
    assert capsys.readouterr() == ("", "")
    assert cli.main(["service", "type", "/sim/reset"]) == 0
    assert capsys.readouterr().out == "std_srvs/srv/Trigger\n"
    assert cli.main(["topic", "type", "/nothing"]) == 1
    assert capsys.readouterr() == ("", "")
    assert cli.main(["topic", "find", "std_msgs/msg/String", "-c"]) == 0
    assert capsys.readouterr().out == "1\n"
    assert cli.main(["node", "list", "-c"]) == 0
    assert capsys.readouterr().out == "1\n"
