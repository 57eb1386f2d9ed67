"""The launch supervisor with plain processes (no ROS): output prefixes, failure, escalation."""

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from leafwind_ros2.launch_file import ProcessSpec
from leafwind_ros2.launch_runner import Supervisor

PY = sys.executable
TOOLS = Path(__file__).resolve().parents[3] / "tools"
# Prints, then waits (ignoring SIGINT when asked) so that only the supervisor can stop it.
SLEEPER = (
    "import signal, sys, time\n"
    "if 'ignore' in sys.argv: signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
    "print('ready', flush=True)\n"
    "time.sleep(60)\n"
)


def run(specs, **kw):
    out = io.StringIO()
    rc = Supervisor(specs, out=out, **kw).run()
    return rc, out.getvalue()


def test_output_is_prefixed_and_clean_exits_give_zero():
    rc, out = run(
        [
            ProcessSpec("talk", [PY, "-c", "print('one'); print('two')"]),
            ProcessSpec("talk", [PY, "-c", "print('three')"]),
        ]
    )
    assert rc == 0
    lines = out.splitlines()
    assert "[talk-1] one" in lines and "[talk-1] two" in lines and "[talk-2] three" in lines
    assert lines.index("[talk-1] one") < lines.index("[talk-1] two")
    assert sum("process has finished cleanly" in line for line in lines) == 2


def test_a_death_without_on_exit_does_not_stop_the_others_but_fails_the_launch():
    """As the real launch: the others go on; unlike it, the exit code says a process died."""
    rc, out = run(
        [
            ProcessSpec(
                "worker", [PY, "-c", "import time; time.sleep(1.0); print('done', flush=True)"]
            ),
            ProcessSpec("crash", [PY, "-c", "import sys; sys.exit(3)"]),
        ]
    )
    assert rc == 1
    assert "[ERROR] [crash-1]: process has died [pid " in out and "exit code 3" in out
    assert "sending signal" not in out
    assert "[worker-1] done" in out and "[INFO] [worker-1]: process has finished cleanly" in out


def test_on_exit_shutdown_stops_the_others_with_sigint():
    rc, out = run(
        [
            ProcessSpec("sleeper", [PY, "-c", SLEEPER]),
            ProcessSpec("crash", [PY, "-c", "import sys; sys.exit(3)"], shutdown_on_exit=True),
        ]
    )
    assert rc == 1
    assert (
        "[ERROR] [launch]: process crash-1 died with exit code 3 (on_exit: shutdown); "
        "stopping the others" in out
    )
    assert "[INFO] [sleeper-1]: sending signal 'SIGINT' to process[sleeper-1]" in out
    # The sleeper is ended by that SIGINT (KeyboardInterrupt -> exit code 1), and says so.
    assert "[ERROR] [sleeper-1]: process has died" in out


def test_sigint_ignored_escalates_to_sigterm_then_sigkill():
    term_ignored = SLEEPER.replace(
        "time.sleep(60)", "signal.signal(signal.SIGTERM, signal.SIG_IGN)\ntime.sleep(60)"
    )
    t0 = time.monotonic()
    rc, out = run(
        [
            ProcessSpec("stubborn", [PY, "-c", SLEEPER, "ignore"]),
            ProcessSpec("deaf", [PY, "-c", term_ignored, "ignore"]),
            ProcessSpec("stop", [PY, "-c", "import time; time.sleep(0.5)"], shutdown_on_exit=True),
        ],
        sigterm_timeout=0.5,
        sigkill_timeout=0.5,
    )
    assert rc == 1
    assert (
        "[ERROR] [stubborn-1]: process[stubborn-1] failed to terminate '0.5' seconds "
        "after receiving 'SIGINT', escalating to 'SIGTERM'" in out
    )
    assert "[WARNING] [stubborn-1]: sending signal 'SIGTERM' to process[stubborn-1]" in out
    assert "exit code -15" in out
    assert "[WARNING] [deaf-1]: sending signal 'SIGKILL' to process[deaf-1]" in out
    assert "exit code -9" in out
    assert time.monotonic() - t0 < 30


def test_respawn_and_on_exit_shutdown(tmp_path):
    counter = tmp_path / "n"
    # Fails twice (respawned each time), then stays up until SIGINT, which it handles.
    flaky = (
        "import pathlib, signal, sys, time\n"
        "signal.signal(signal.SIGINT, lambda *a: sys.exit(0))\n"
        f"p = pathlib.Path({str(counter)!r})\n"
        "n = int(p.read_text()) + 1 if p.exists() else 1\n"
        "p.write_text(str(n))\n"
        "print('attempt', n, flush=True)\n"
        "sys.exit(1) if n < 3 else time.sleep(60)\n"
    )
    # Exits cleanly once the third attempt is up; on_exit: shutdown then ends the launch.
    watcher = (
        "import pathlib, time\n"
        f"p = pathlib.Path({str(counter)!r})\n"
        "deadline = time.monotonic() + 30\n"
        "while time.monotonic() < deadline and not (p.exists() and p.read_text() == '3'):\n"
        "    time.sleep(0.05)\n"
        "time.sleep(0.3)\n"
    )
    rc, out = run(
        [
            ProcessSpec("flaky", [PY, "-c", flaky], respawn=True),
            ProcessSpec("watcher", [PY, "-c", watcher], shutdown_on_exit=True),
        ]
    )
    assert rc == 1, out  # two abnormal deaths during the run, even though respawned
    assert counter.read_text() == "3"
    assert "[flaky-1] attempt 3" in out
    assert out.count("[ERROR] [flaky-1]: process has died") == 2
    assert "[INFO] [flaky-1]: process has finished cleanly" in out
    assert "process watcher-1 exited cleanly (on_exit: shutdown)" in out


def test_a_command_that_cannot_start_stops_the_launch():
    rc, out = run(
        [
            ProcessSpec("sleeper", [PY, "-c", SLEEPER]),
            ProcessSpec("ghost", ["/nonexistent/lw-no-such-command", "x"]),
        ]
    )
    assert rc == 1
    assert "[ERROR] [launch]: cannot start '/nonexistent/lw-no-such-command x': " in out
    assert "[INFO] [sleeper-1]: sending signal 'SIGINT' to process[sleeper-1]" in out


# Counts the SIGINTs it gets, exits with the code given once the first one is 0.3 s old.
COUNTER = (
    "import signal, sys, time\n"
    "got = []\n"
    "signal.signal(signal.SIGINT, lambda *a: got.append(time.monotonic()))\n"
    "print('ready', flush=True)\n"
    "while not got or time.monotonic() - got[0] < 0.3:\n"
    "    time.sleep(0.02)\n"
    "print('sigints', len(got), flush=True)\n"
    "sys.exit(int(sys.argv[1]))\n"
)


def _group_sigint(codes: list[int], extra: str = "") -> tuple[int, str]:
    """A supervisor in its own session; SIGINT to its whole process group, as a terminal's
    Ctrl-C does."""
    specs = ", ".join(
        f"ProcessSpec('c{i}', [sys.executable, '-c', {COUNTER!r}, '{c}'])"
        for i, c in enumerate(codes)
    )
    script = (
        "import sys\n"
        "from leafwind_ros2.launch_file import ProcessSpec\n"
        "from leafwind_ros2.launch_runner import Supervisor\n"
        f"sys.exit(Supervisor([{specs}]{extra}).run())\n"
    )
    env = dict(os.environ, PYTHONPATH=str(TOOLS))
    proc = subprocess.Popen(
        [PY, "-c", script], stdout=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    lines = []
    while sum(line.endswith("] ready") for line in lines) < len(codes):
        line = proc.stdout.readline()
        assert line, "".join(lines)
        lines.append(line.rstrip("\n"))
    os.killpg(proc.pid, signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    return proc.returncode, "\n".join(lines) + "\n" + out


def test_sigint_to_the_group_reaches_each_process_once():
    rc, out = _group_sigint([0, 0])
    assert rc == 0, out
    assert "[WARNING] [launch]: user interrupted with ctrl-c (SIGINT)" in out
    assert "[c0-1] sigints 1" in out and "[c1-1] sigints 1" in out, out
    assert "sending signal" not in out  # the terminal's SIGINT is enough, as in launch


def test_a_process_failing_during_the_stop_fails_the_launch():
    rc, out = _group_sigint([0, 3])
    assert rc == 1, out
    assert "[ERROR] [c1-1]: process has died" in out and "exit code 3" in out


def test_noninteractive_sends_its_own_sigint():
    rc, out = _group_sigint([0], extra=", noninteractive=True")
    assert rc == 0, out
    assert "[INFO] [c0-1]: sending signal 'SIGINT' to process[c0-1]" in out
    assert "[c0-1] sigints 2" in out, out  # the group's and the launcher's
