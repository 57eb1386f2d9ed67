"""Ctrl-C on ./leafwind demo stops the whole launch and still prints the bag and the summary.

The launch is a stand-in `ros2` on PATH (no rig: seconds, not minutes): it writes a bag and a
summary only when SIGINT reaches it, as the real launch's recorder and compare_node do; so the
test fails if the demo leaves the launch running (the old behaviour: a KeyboardInterrupt
traceback and the launch's nodes kept recording)."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

FAKE_ROS2 = textwrap.dedent("""\
    #!{python}
    import json, os, signal, sys, time
    args = sys.argv[1:]
    if args[:2] == ["bag", "info"]:
        print("Files: fake.mcap")
        sys.exit(0)
    kw = dict(a.split(":=", 1) for a in args if ":=" in a)
    def stop(signum, frame):
        os.makedirs(kw["bag"], exist_ok=True)
        open(os.path.join(kw["bag"], "metadata.yaml"), "w").write("fake: 1\\n")
        os.makedirs(kw["report_dir"], exist_ok=True)
        run = {{"impact_rate_model_hz": 0.5, "impact_rate_electrical_hz": 0.5,
               "match_source": "electrical", "agreement_score": 0.97}}
        json.dump({{"whole_run": run}}, open(os.path.join(kw["report_dir"], "summary.json"), "w"))
        open(kw["bag"] + ".got_sigint", "w").write(str(signum))
        sys.exit(0)
    signal.signal(signal.SIGINT, stop)
    open(kw["bag"] + ".started", "w").write("1")
    time.sleep(120)
    sys.exit(3)
""")


def test_ctrl_c_stops_the_launch_and_prints_what_was_written(tmp_path):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    fake = bindir / "ros2"
    fake.write_text(FAKE_ROS2.format(python=sys.executable))
    fake.chmod(0o755)
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ['PATH']}")
    out = tmp_path / "runs"
    demo = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "leaf_lab.demo",
            "--duration",
            "60",
            "--out",
            str(out),
            "--name",
            "t",
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A terminal's foreground job has SIGINT at its default; a runner that started this test
        # in the background (`cmd &` without job control) passes SIGINT ignored, and Python keeps
        # an ignored SIGINT ignored, so the demo would never see the Ctrl-C this test sends.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    while not (out / "t.started").exists():
        assert time.monotonic() < deadline and demo.poll() is None, demo.communicate()
        time.sleep(0.1)
    demo.send_signal(signal.SIGINT)  # what Ctrl-C in the terminal sends the demo
    stdout, stderr = demo.communicate(timeout=90)
    assert (out / "t.got_sigint").read_text() == str(int(signal.SIGINT)), stderr
    assert demo.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr and "stopping the rig" in stderr, stderr
    assert "impacts / s" in stdout and "0.97" in stdout, stdout
    assert json.loads((out / "t_report" / "summary.json").read_text())["whole_run"]
