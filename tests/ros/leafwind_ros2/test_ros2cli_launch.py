"""`ros2 launch` of a YAML file with two nodes: start, SIGINT stop, one node dying."""

import os
import signal
import textwrap

import pytest
from ros2cli_helpers import pid_gone, ros2, run, wait_for_output

pytestmark = pytest.mark.ros

LAUNCH = """\
launch:
- arg: {name: rate, default: "5.0", description: "heartbeat rate [Hz]"}
- node:
    pkg: leaf_sim
    exec: heartbeat
    name: hb_a
    param: [{name: rate_hz, value: $(var rate)}]
- node:
    pkg: leaf_lab
    exec: heartbeat
    name: hb_b
    namespace: lw
    param: [{name: rate_hz, value: 2.0}]
"""
STARTED = r"\[INFO\] \[heartbeat-(\d)\]: process started with pid \[(\d+)\]"


@pytest.fixture
def launch_file(tmp_path):
    path = tmp_path / "two.launch.yaml"
    path.write_text(textwrap.dedent(LAUNCH))
    return path


def _pids(proc) -> dict[str, int]:
    return {f"heartbeat-{n}": int(pid) for n, pid in wait_for_output(proc, STARTED, 2)}


def _both_publishing(rclpy_node) -> bool:
    names = dict(rclpy_node.get_topic_names_and_types())
    return "/hb_a/heartbeat" in names and "/lw/hb_b/heartbeat" in names


def test_two_nodes_start_and_stop_on_sigint(start_process, rclpy_node, launch_file):
    proc = start_process([ros2(), "launch", str(launch_file), "rate:=4.0"])
    pids = _pids(proc)
    assert rclpy_node.spin_until(lambda: _both_publishing(rclpy_node), timeout=30), proc.output()
    assert proc.stop(timeout=30) == 0, proc.output()  # SIGINT, as Ctrl-C would
    assert all(pid_gone(pid) for pid in pids.values()), pids
    out = proc.output()
    assert "[WARNING] [launch]: user interrupted with ctrl-c (SIGINT)" in out
    for name, pid in pids.items():
        assert f"[INFO] [{name}]: process has finished cleanly [pid {pid}]" in out


def test_a_node_dying_leaves_the_other_running_as_the_real_launch(
    start_process, rclpy_node, launch_file
):
    """Without on_exit: shutdown the others go on (as the real launch); the exit code then
    says that a node died."""
    proc = start_process([ros2(), "launch", str(launch_file)])
    pids = _pids(proc)
    assert rclpy_node.spin_until(lambda: _both_publishing(rclpy_node), timeout=30), proc.output()
    os.kill(pids["heartbeat-2"], signal.SIGKILL)
    wait_for_output(proc, r"\[ERROR\] \[heartbeat-2\]: process has died \[pid \d+, exit code -9")
    rclpy_node.spin_until(lambda: False, timeout=1.0)
    assert proc.p.poll() is None and not pid_gone(pids["heartbeat-1"]), proc.output()
    assert proc.stop(timeout=30) == 1, proc.output()  # SIGINT to the group, as Ctrl-C
    assert pid_gone(pids["heartbeat-1"])
    out = proc.output()
    assert f"[INFO] [heartbeat-1]: process has finished cleanly [pid {pids['heartbeat-1']}]" in out
    assert "stopping the others" not in out


def test_prefixed_output_and_show_args(start_process, tmp_path, launch_file, ros_env):
    path = tmp_path / "say.launch.yaml"
    path.write_text(
        textwrap.dedent("""\
        launch:
        - arg: {name: word}
        - executable: {cmd: "echo $(var word) from $(env LW_SAY_WHO nobody)", name: say}
        """)
    )
    res = run(["launch", str(path), "word:=hello"], ros_env, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "[say-1] hello from nobody\n" in res.stdout
    res = run(["launch", str(path)], ros_env, timeout=60)
    assert res.returncode == 1
    assert "Required launch argument 'word'" in res.stderr
    res = run(["launch", "--show-args", str(launch_file)], ros_env, timeout=60)
    assert res.stdout == (
        "Arguments (pass arguments as '<name>:=<value>'):\n\n"
        "    'rate':\n        heartbeat rate [Hz]\n        (default: '5.0')\n"
    )
