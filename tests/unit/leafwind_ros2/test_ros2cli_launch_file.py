"""YAML launch files (the real ros2 launch frontend format) -> process command lines."""

import textwrap
from pathlib import Path

import pytest
import yaml

from leafwind_ros2 import launch_file
from leafwind_ros2.errors import CliError
from leafwind_ros2.main import main
from leafwind_ros2.verb_launch import parse_launch_arguments, show_args

TWO_NODES = """\
launch:
- arg: {name: rate, default: "4.0", description: "heartbeat rate [Hz]"}
- arg: {name: ns, default: rig}
- arg: {name: tag}
- let: {name: topic, value: /$(var ns)/beat}
- node:
    pkg: alpha
    exec: run_me
    name: hb_a
    namespace: $(var ns)
    args: "--label $(var tag) '-x y'"
    param:
    - {name: rate_hz, value: $(var rate)}
    - {name: gains, value: [1, 2.5]}
    - {name: flag, value: true}
    - name: limits
      param:
      - {name: max, value: 3}
    - {from: $(dirname)/params.yaml}
    remap:
    - {from: /heartbeat, to: $(var topic)}
- node: {pkg: alpha, exec: other, exec_name: second, respawn: "true", respawn_delay: 0.5}
- executable: {cmd: "echo $(var tag)", name: say, on_exit: shutdown}
"""


def write(tmp_path, text, name="t.launch.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_defaults_overrides_and_command_lines(fake_prefix, tmp_path):
    path = write(tmp_path, TWO_NODES)
    with pytest.raises(CliError, match="parameter file '.*params.yaml' .* does not exist"):
        launch_file.load(path, {"tag": "T1"})
    (tmp_path / "params.yaml").write_text("/**:\n  ros__parameters: {}\n")
    desc = launch_file.load(path, {"tag": "T1", "rate": "7.5"})
    a, b, say = desc.processes
    lib = fake_prefix / "lib" / "alpha"
    assert a.label == "run_me"
    # launch_ros's order: args, --ros-args, name, namespace, parameters in their order (the
    # name/value ones in a file keyed by the node's full name), remappings
    assert a.cmd[:9] == [
        str(lib / "run_me"),
        "--label",
        "T1",
        "-x y",
        "--ros-args",
        "-r",
        "__node:=hb_a",
        "-r",
        "__ns:=/rig",
    ]
    assert a.cmd[9] == "--params-file" and a.cmd[11:] == [
        "--params-file",
        f"{tmp_path}/params.yaml",
        "-r",
        "/heartbeat:=/rig/beat",
    ]
    written = yaml.safe_load(Path(a.cmd[10]).read_text())
    assert written == {
        "/rig/hb_a": {
            "ros__parameters": {
                "rate_hz": 7.5,
                "gains": [1.0, 2.5],
                "flag": True,
                "limits": {"max": 3},
            }
        }
    }
    assert desc.temp_files == [a.cmd[10]]
    desc.remove_temp_files()
    assert not Path(a.cmd[10]).exists()
    assert (b.label, b.cmd, b.respawn, b.respawn_delay) == (
        "second",
        [str(lib / "other"), "--ros-args"],
        True,
        0.5,
    )
    assert (say.label, say.cmd, say.shutdown_on_exit) == ("say", ["echo", "T1"], True)


@pytest.mark.parametrize(
    "cmd, expected",
    [
        ("echo $(var ns) started", ["echo", "rig", "started"]),
        ("echo x$(var ns)/y 'a b' c", ["echo", "xrig/y", "a b", "c"]),
        ("$(var ns)$(var ns) 'q'", ["rigrig", "q"]),
        ("echo $(var two)", ["echo", "a b"]),  # a substitution's value is never split
    ],
)
def test_command_lines_split_as_the_real_launch(tmp_path, cmd, expected):
    path = write(
        tmp_path,
        f"""\
        launch:
        - arg: {{name: ns, default: rig}}
        - let: {{name: two, value: a b}}
        - executable: {{cmd: "{cmd}"}}
        """,
    )
    assert launch_file.load(path, {}).processes[0].cmd == expected


def test_a_quote_around_a_substitution_fails_as_in_the_real_launch(tmp_path):
    # docs/ros2cli.md used to show this; the real launch says "No closing quotation"
    path = write(
        tmp_path,
        """\
        launch:
        - arg: {name: ns, default: rig}
        - executable: {cmd: "echo '$(var ns) started'"}
        """,
    )
    with pytest.raises(CliError, match="No closing quotation"):
        launch_file.load(path, {})


def test_parameter_order_decides_as_in_the_real_launch(fake_prefix, tmp_path):
    """Files and name/value parameters in their order: a later `from:` file wins over an
    earlier value (the real launch passes both as --params-file, and rcl keeps the last)."""
    (tmp_path / "p.yaml").write_text("/**:\n  ros__parameters: {rate_hz: 9.0}\n")
    path = write(
        tmp_path,
        """\
        launch:
        - node:
            pkg: alpha
            exec: run_me
            param:
            - {name: rate_hz, value: 2.0}
            - {name: label, value: ""}
            - {from: $(dirname)/p.yaml}
            - {name: late, value: "[a, b]"}
        """,
    )
    desc = launch_file.load(path, {})
    cmd = desc.processes[0].cmd
    files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file"]
    assert files[1] == str(tmp_path / "p.yaml") and len(files) == 3
    first, last = (yaml.safe_load(Path(f).read_text()) for f in (files[0], files[2]))
    # an empty value is the empty string (not a broken `-p label:=` rule)
    assert first == {"/**": {"ros__parameters": {"rate_hz": 2.0, "label": ""}}}
    assert last == {"/**": {"ros__parameters": {"late": ["a", "b"]}}}
    desc.remove_temp_files()


def test_stop_timeouts_from_launch_configurations(tmp_path):
    path = write(
        tmp_path,
        """\
        launch:
        - arg: {name: sigterm_timeout, default: "30"}
        - executable: {cmd: "true"}
        """,
    )
    desc = launch_file.load(path, {})
    assert (desc.sigterm_timeout, desc.sigkill_timeout) == (30.0, 5.0)
    assert launch_file.load(path, {"sigkill_timeout": "2.5"}).sigkill_timeout == 2.5
    with pytest.raises(CliError, match="sigterm_timeout='soon'"):
        launch_file.load(path, {"sigterm_timeout": "soon"})


def test_missing_required_argument_is_a_clear_error(fake_prefix, tmp_path):
    path = write(tmp_path, TWO_NODES)
    (tmp_path / "params.yaml").write_text("")
    with pytest.raises(CliError) as info:
        launch_file.load(path, {})
    assert str(info.value) == (
        f"In '{path}', arg: Required launch argument 'tag' (description: "
        "'no description given') was not provided: pass tag:=<value>"
    )


def test_group_namespace_scope_and_conditions(fake_prefix, tmp_path):
    path = write(
        tmp_path,
        """\
        launch:
        - arg: {name: use_b, default: "false"}
        - let: {name: who, value: outer}
        - group:
            - push-ros-namespace: {namespace: left}
            - let: {name: who, value: inner}
            - node: {pkg: alpha, exec: run_me, name: $(var who)}
            - node: {pkg: alpha, exec: other, if: $(var use_b)}
        - node: {pkg: alpha, exec: run_me, name: $(var who), unless: $(var use_b)}
        """,
    )
    first, last = launch_file.load(path, {}).processes
    assert first.cmd[1:] == ["--ros-args", "-r", "__node:=inner", "-r", "__ns:=/left"]
    assert last.cmd[1:] == ["--ros-args", "-r", "__node:=outer"]
    assert len(launch_file.load(path, {"use_b": "true"}).processes) == 2


def test_include_passes_arguments(fake_prefix, tmp_path):
    write(
        tmp_path,
        """\
        launch:
        - arg: {name: who}
        - node: {pkg: alpha, exec: run_me, name: $(var who)}
        """,
        "child.launch.yaml",
    )
    path = write(
        tmp_path,
        """\
        launch:
        - include:
            file: $(dirname)/child.launch.yaml
            arg: [{name: who, value: from_parent}]
        """,
    )
    (proc,) = launch_file.load(path, {}).processes
    assert proc.cmd[-1] == "__node:=from_parent"


@pytest.mark.parametrize(
    "text, fragment",
    [
        (
            "launch:\n- node: {pkg: alpha, exec: run_me, nmae: x}\n",
            "unexpected key(s) ['nmae'] in 'node'",
        ),
        ("launch:\n- nodes: {pkg: alpha}\n", "unknown launch entity 'nodes'"),
        ("launch:\n- node: {pkg: alpha, exec: nope}\n", "its executables are: other, run_me"),
        ("launch:\n- node: {exec: run_me}\n", "'node' needs 'pkg'"),
        ("nodes: []\n", "one top-level key 'launch'"),
        (
            "launch:\n- node: {pkg: alpha, exec: run_me, respawn: maybe}\n",
            "'node.respawn' = 'maybe' is not a boolean",
        ),
        (
            "launch:\n- node: {pkg: alpha, exec: run_me, param: [{name: x}]}\n",
            "a node param is {name, value}",
        ),
        ("launch: [\n", "not valid YAML"),
    ],
)
def test_bad_files_are_named(fake_prefix, tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(CliError) as info:
        launch_file.load(path, {})
    assert fragment in str(info.value)
    assert str(path) in str(info.value)


def test_python_launch_files_are_refused(tmp_path):
    path = tmp_path / "x.launch.py"
    path.write_text("")
    with pytest.raises(CliError, match="only YAML launch files"):
        launch_file.load(path, {})


def test_launch_arguments_and_show_args(fake_prefix, tmp_path, capsys):
    assert parse_launch_arguments(["a:=1", "b:=x:=y", "a:=2"]) == {"a": "2", "b": "x:=y"}
    with pytest.raises(CliError, match="Malformed launch argument 'a=1'"):
        parse_launch_arguments(["a=1"])
    path = write(tmp_path, TWO_NODES)
    (tmp_path / "params.yaml").write_text("")
    (fake_prefix / "share" / "alpha" / "launch" / "params.yaml").write_text("")
    assert show_args(path) == (
        "Arguments (pass arguments as '<name>:=<value>'):\n\n"
        "    'rate':\n        heartbeat rate [Hz]\n        (default: '4.0')\n\n"
        "    'ns':\n        no description given\n        (default: 'rig')\n\n"
        "    'tag':\n        no description given"
    )
    # PKG FILE form: found in share/<pkg>/**.
    (fake_prefix / "share" / "alpha" / "launch" / "two.launch.yaml").write_text(TWO_NODES)
    assert main(["launch", "-p", "alpha", "two.launch.yaml", "tag:=Z"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in out] == ["run_me", "second", "say"]
    assert main(["launch", "alpha", "missing.launch.yaml"]) == 1
    assert "'missing.launch.yaml' was not found" in capsys.readouterr().err
