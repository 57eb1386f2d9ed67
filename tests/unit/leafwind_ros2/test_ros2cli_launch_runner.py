"""The launch supervisor with plain processes (no ROS): output prefixes, failure, escalation."""

import io
import sys

from leafwind_ros2.launch_file import ProcessSpec
from leafwind_ros2.launch_runner import Supervisor

PY = sys.executable
# Prints, then waits (ignoring SIGINT when asked) so that only the supervisor can stop it.
SLEEPER = ("import signal, sys, time\n"
           "if 'ignore' in sys.argv: signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
           "print('ready', flush=True)\n"
           "time.sleep(60)\n")


def run(specs, **kw):
    out = io.StringIO()
    rc = Supervisor(specs, out=out, **kw).run()
    return rc, out.getvalue()


def test_output_is_prefixed_and_clean_exits_give_zero():
    rc, out = run([ProcessSpec("talk", [PY, "-c", "print('one'); print('two')"]),
                   ProcessSpec("talk", [PY, "-c", "print('three')"])])
    assert rc == 0
    lines = out.splitlines()
    assert "[talk-1] one" in lines and "[talk-1] two" in lines and "[talk-2] three" in lines
    assert lines.index("[talk-1] one") < lines.index("[talk-1] two")
    assert sum("process has finished cleanly" in line for line in lines) == 2


def test_one_process_dying_stops_the_others():
    rc, out = run([ProcessSpec("sleeper", [PY, "-c", SLEEPER]),
                   ProcessSpec("crash", [PY, "-c", "import sys; sys.exit(3)"])])
    assert rc == 1
    assert "[ERROR] [crash-1]: process has died [pid " in out
    assert "exit code 3" in out
    assert "[ERROR] [launch]: process crash-1 died with exit code 3; stopping the others" in out
    assert "[INFO] [sleeper-1]: sending signal 'SIGINT' to process[sleeper-1]" in out
    # The sleeper is ended by that SIGINT (KeyboardInterrupt -> exit code 1), and says so.
    assert "[ERROR] [sleeper-1]: process has died" in out


def test_sigint_ignored_escalates_to_sigterm():
    rc, out = run([ProcessSpec("stubborn", [PY, "-c", SLEEPER, "ignore"]),
                   ProcessSpec("crash", [PY, "-c", "import time, sys; time.sleep(0.5); "
                                                   "sys.exit(2)"])],
                  sigterm_timeout=0.5, sigkill_timeout=5.0)
    assert rc == 1
    assert "[WARNING] [stubborn-1]: sending signal 'SIGTERM' to process[stubborn-1]" in out
    assert "exit code -15" in out


def test_respawn_and_on_exit_shutdown(tmp_path):
    counter = tmp_path / "n"
    # Fails twice (respawned each time), then stays up.
    flaky = ("import pathlib, sys, time\n"
             f"p = pathlib.Path({str(counter)!r})\n"
             "n = int(p.read_text()) + 1 if p.exists() else 1\n"
             "p.write_text(str(n))\n"
             "print('attempt', n, flush=True)\n"
             "sys.exit(1) if n < 3 else time.sleep(60)\n")
    # Exits cleanly once the third attempt is up; on_exit: shutdown then ends the launch.
    watcher = ("import pathlib, time\n"
               f"p = pathlib.Path({str(counter)!r})\n"
               "deadline = time.monotonic() + 30\n"
               "while time.monotonic() < deadline and not (p.exists() and p.read_text() == '3'):\n"
               "    time.sleep(0.05)\n")
    rc, out = run([ProcessSpec("flaky", [PY, "-c", flaky], respawn=True),
                   ProcessSpec("watcher", [PY, "-c", watcher], shutdown_on_exit=True)])
    assert rc == 0, out
    assert counter.read_text() == "3"
    assert "[flaky-1] attempt 3" in out
    assert out.count("[ERROR] [flaky-1]: process has died") == 2 + 1  # 2 failures + final SIGINT
    assert "process watcher-1 exited (on_exit: shutdown)" in out


def test_a_command_that_cannot_start_stops_the_launch():
    rc, out = run([ProcessSpec("sleeper", [PY, "-c", SLEEPER]),
                   ProcessSpec("ghost", ["/nonexistent/lw-no-such-command", "x"])])
    assert rc == 1
    assert "[ERROR] [launch]: cannot start '/nonexistent/lw-no-such-command x': " in out
    assert "[INFO] [sleeper-1]: sending signal 'SIGINT' to process[sleeper-1]" in out
