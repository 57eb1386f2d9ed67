"""End-to-end latency and CPU of the whole virtual wind test (issue 8).

Runs `ros2 launch leaf_lab virtual_wind_test.launch.yaml world_like_model:=true` on a private
domain (world + model sim_node at 500 Hz; the world's states sent at the camera's fps, its
500 Hz grid in the gap blocks; virtual camera at --camera-fps, tracker, virtual
electrometer + driver, compare_node, recorder) and measures, on the steady part of the run:

* latency of a metric: for each /compare/metrics message, its receive time (wall clock of this
  process) minus the stamp of the newest /tracking/leaves measurement inside its window (the
  newest measurement stamp <= the window end in header.stamp). Stamps are the world's
  acquisition times (the sim's realtime clock = the system clock), so this is the age of the
  newest measurement when the metric that includes it arrives: sim publishing (20 ms ticks) +
  camera + tracker + DDS + compare's settle_s + waiting for its next tick + the window
  computation. compare_node is set to --rate-hz / --settle-s for this (launch default: 2 Hz,
  0.2 s, i.e. >= 0.2 s by construction);
  The metric's mechanical terms cover the window up to header.stamp; its electrical terms end
  electrical_lag_s earlier (where the electrometer's events are complete): reported beside it
  as electrical_lag_p50_ms / electrical_lag_p95_ms;
* latency of a measurement: receive time of /tracking/leaves minus its stamp;
* tracked rate: /tracking/leaves messages per second of wall time (and the tracker's dropped
  frames diagnostic); the camera renders one frame per world state at most, so <= 500 fps;
* CPU: psutil over the launch's process tree, summed (100 % = one core; the machine has
  psutil.cpu_count() cores).

    python bench/e2e.py [--duration 30] [--camera-fps 100] [--no-parts]
Last line: BENCH e2e latency_p95_ms=... cpu_percent=... tracked_fps=... ...
"""

from __future__ import annotations

import argparse
import bisect
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import e2e_parts  # bench/e2e_parts.py: old vs new per-message paths, in this process
import machine  # bench/machine.py: states the CPU and the load before the run
import numpy as np
import psutil

STARTUP_TIMEOUT_S = 120.0
SKIP_S = 3.0  # after the first metric: the rate/settle change settles, numba caches are warm


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _set_compare_params(node, executor, rate_hz: float, settle_s: float) -> bool:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    cli = node.create_client(SetParameters, "/compare_node/set_parameters")
    if not cli.wait_for_service(timeout_sec=20.0):
        return False
    req = SetParameters.Request(
        parameters=[
            Parameter(
                name=n, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
            )
            for n, v in (("rate_hz", rate_hz), ("settle_s", settle_s))
        ]
    )
    fut = cli.call_async(req)
    executor.spin_until_future_complete(fut, timeout_sec=20.0)
    return fut.done() and all(r.successful for r in fut.result().results)


def _tree(pid: int) -> list[psutil.Process]:
    try:
        root = psutil.Process(pid)
        return [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--duration",
        type=float,
        default=30.0,
        help="seconds to measure (default 30); the world runs longer",
    )
    ap.add_argument(
        "--camera-fps",
        type=float,
        default=100.0,
        help="virtual camera rate (<= the world's 500 Hz; default 100, the launch's;"
        " 900 is out of reach: docs/rig.md)",
    )
    ap.add_argument("--rate-hz", type=float, default=20.0, help="compare_node rate (default 20)")
    ap.add_argument("--settle-s", type=float, default=0.02, help="compare_node settle_s")
    ap.add_argument(
        "--startup-timeout",
        type=float,
        default=STARTUP_TIMEOUT_S,
        help=f"seconds to wait for the first metric (default {STARTUP_TIMEOUT_S:g})",
    )
    ap.add_argument(
        "--no-parts",
        action="store_true",
        help="skip the in-process old-vs-new ratios of bench/e2e_parts.py",
    )
    a = ap.parse_args(argv)
    a.parts = {} if a.no_parts else e2e_parts.run()
    ros2 = shutil.which("ros2")
    if ros2 is None:
        print("bench e2e: no ros2 on PATH; source ros_ws/setup.bash", file=sys.stderr)
        return 2
    out = Path(tempfile.mkdtemp(prefix="bench_e2e_"))
    domain = 101 + os.getpid() % 50  # outside the tests' 1..100
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    cmd = [
        ros2,
        "launch",
        "leaf_lab",
        "virtual_wind_test.launch.yaml",
        "world_like_model:=true",
        # the world's wind lasts past a slow start-up (on a loaded machine the camera's reset
        # came a minute late and the world's run was over before the first metric); the bench
        # stops the launch itself after measuring
        f"duration:={float(a.duration + a.startup_timeout)}",
        f"camera_fps:={float(a.camera_fps)}",
        f"bag:={out / 'bag'}",
        f"report_dir:={out / 'report'}",
        f"scpi_port:={_free_port()}",
    ]
    log = open(out / "launch.log", "w")
    launch = subprocess.Popen(
        cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    try:
        return _measure(a, launch, out)
    finally:
        if launch.poll() is None:
            os.killpg(launch.pid, signal.SIGINT)
            try:
                launch.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
                launch.wait(5)
        log.close()


def _measure(a, launch: subprocess.Popen, out: Path) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile

    from leaf_interfaces.msg import ComparisonMetrics, TrackedLeaves

    rclpy.init()
    node = rclpy.create_node("bench_e2e")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    ns = time.time_ns
    tracked: list[tuple[int, int]] = []  # (stamp ns, receive ns)
    metrics: list[tuple[int, int]] = []
    elec_lag: list[float] = []  # electrical_lag_s of each metric
    diag: dict[str, str] = {}
    cdiag: dict[str, str] = {}

    def stamp(h) -> int:
        return h.stamp.sec * 1_000_000_000 + h.stamp.nanosec

    node.create_subscription(
        TrackedLeaves,
        "/tracking/leaves",
        lambda m: tracked.append((stamp(m.header), ns())),
        QoSProfile(depth=2000),
    )

    def on_metric(m) -> None:
        metrics.append((stamp(m.header), ns()))
        elec_lag.append(m.electrical_lag_s)

    node.create_subscription(
        ComparisonMetrics,
        "/compare/metrics",
        on_metric,
        100,
    )

    def on_diag(m) -> None:
        for s in m.status:
            if s.name == "/tracker_node":
                diag.update({kv.key: kv.value for kv in s.values})
            elif s.name == "/compare_node":
                cdiag.update({kv.key: kv.value for kv in s.values})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
    deadline = time.monotonic() + a.startup_timeout
    while not metrics and time.monotonic() < deadline and launch.poll() is None:
        ex.spin_once(timeout_sec=0.1)
    if not metrics:
        print(
            f"bench e2e: no /compare/metrics within {a.startup_timeout:g} s; log "
            f"{out / 'launch.log'}",
            file=sys.stderr,
        )
        return 1
    if not _set_compare_params(node, ex, a.rate_hz, a.settle_s):
        print("bench e2e: could not set compare_node rate_hz/settle_s", file=sys.stderr)
        return 1
    t_set = ns()
    t_skip = time.monotonic() + SKIP_S
    while time.monotonic() < t_skip:
        ex.spin_once(timeout_sec=0.05)
    procs = _tree(launch.pid)
    for p in procs:
        p.cpu_percent(None)
    n0, t0 = len(tracked), time.monotonic()
    m0 = len(metrics)
    while launch.poll() is None and time.monotonic() - t0 < a.duration:
        ex.spin_once(timeout_sec=0.05)
        # steady state: stop before the world's duration ends the launch
        if metrics and (metrics[-1][1] - t_set) / 1e9 > a.duration - SKIP_S - 2.0:
            break
    cpu, per = 0.0, []
    for p in procs:
        try:
            c = p.cpu_percent(None)
            args = p.cmdline()
        except psutil.NoSuchProcess:
            continue
        cpu += c
        name = next((a.split(":=", 1)[1] for a in args if a.startswith("__node:=")), None)
        per.append((c, name or Path(args[1] if len(args) > 1 else args[0]).name))
    t1 = time.monotonic()
    fps = (len(tracked) - n0) / (t1 - t0)
    stamps = [s for s, _ in tracked]
    lat_metric = []
    for t_end, recv in metrics[m0:]:
        i = bisect.bisect_right(stamps, t_end) - 1  # newest measurement inside the window
        if i >= 0:
            lat_metric.append((recv - stamps[i]) / 1e6)
    lat_meas = [(r - s) / 1e6 for s, r in tracked[n0:]]
    # the electrical terms' window ends this much before the metric's (NaN: none, stale)
    el = np.array(elec_lag[m0:], float)
    el_ok = el[np.isfinite(el)]
    el_p50, el_p95 = (
        (np.median(el_ok) * 1e3, np.percentile(el_ok, 95) * 1e3) if len(el_ok) else (np.nan,) * 2
    )
    node.destroy_node()
    rclpy.try_shutdown()
    if not lat_metric:
        print("bench e2e: no metric in the steady part", file=sys.stderr)
        return 1
    lm, lt = np.array(lat_metric), np.array(lat_meas)
    print(
        f"rig: world/model 500 Hz (world states at the camera's fps), camera "
        f"{a.camera_fps:g} fps requested, 560x560; compare rate {a.rate_hz:g} Hz, settle "
        f"{a.settle_s:g} s; {t1 - t0:.1f} s measured"
    )
    print(
        f"tracked {fps:.0f} fps achieved (tracker diagnostics: fps {diag.get('fps')}, dropped "
        f"frames {diag.get('dropped_frames')} of {diag.get('frames')} tracked, of them "
        f"{diag.get('skipped_frames')} skipped evenly by the tracker's pacing, longest run "
        f"{diag.get('longest_skip_run')}, keep ratio {diag.get('keep_ratio')})"
    )
    print(
        f"measurement latency (stamp -> /tracking/leaves here): p50 {np.median(lt):.1f} ms, "
        f"p95 {np.percentile(lt, 95):.1f} ms, n={len(lt)}"
    )
    print(
        f"metric latency (newest measurement in the window -> /compare/metrics here): p50 "
        f"{np.median(lm):.1f} ms, p95 {np.percentile(lm, 95):.1f} ms, max {lm.max():.1f} ms, "
        f"n={len(lm)}"
    )
    print(
        f"electrical terms (electrometer's events complete): their window ends "
        f"{el_p50:.1f} ms (p50) / {el_p95:.1f} ms (p95) before the metric's, "
        f"{len(el) - len(el_ok)} of {len(el)} metrics without them (electrometer stale/waiting)"
    )
    print(
        f"CPU of the rig ({len(procs)} processes): {cpu:.0f} % of one core "
        f"({cpu / psutil.cpu_count():.0f} % of the {psutil.cpu_count()}-core machine); "
        f"machine load average {os.getloadavg()[0]:.1f}"
    )
    print("  per process: " + ", ".join(f"{n} {c:.0f} %" for c, n in sorted(per, reverse=True)))
    print(
        f"compare_node (its /diagnostics): {cdiag.get('behind_s')} s behind the measurement, "
        f"{cdiag.get('compute_ms')} ms per window"
    )
    print(f"run folder {out}")
    cpus = " ".join(f"cpu_{n}={c:.0f}" for c, n in sorted(per, reverse=True) if n != "ros2")
    ratios = " ".join(f"{k}_ratio={v:.1f}" for k, v in a.parts.items())
    print(
        f"BENCH e2e latency_p95_ms={np.percentile(lm, 95):.1f} cpu_percent={cpu:.0f} "
        f"latency_p50_ms={np.median(lm):.1f} electrical_lag_p50_ms={el_p50:.1f} "
        f"electrical_lag_p95_ms={el_p95:.1f} tracking_latency_p95_ms="
        f"{np.percentile(lt, 95):.1f} tracked_fps={fps:.0f} camera_fps={a.camera_fps:g} "
        f"model_hz=500 dropped_frames={diag.get('dropped_frames')} "
        f"longest_skip_run={diag.get('longest_skip_run')} {cpus} {ratios}".rstrip()
    )
    return 0


if __name__ == "__main__":
    machine.announce()
    sys.exit(main())
