"""Virtual rig vs model, measured: world sim_node (its own mu) -> virtual_camera -> tracker_node,
model sim_node (mu = 1), compare_node; for `--duration` s each with the world equal to the model
and deliberately different. Prints the whole-run metrics and the CPU of the rig.

    python bench/compare.py --duration 20
Last line: BENCH compare score_equal=... score_different=... cpu_percent=...
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / "ros_ws" / "install"


def exe(pkg: str, name: str) -> str:
    return str(INSTALL / pkg / "lib" / pkg / name)


def run(world_mu: float, duration: float, out: Path, env: dict) -> tuple[dict, float]:
    out.mkdir(parents=True, exist_ok=True)
    cal = out / "tracker.yaml"
    procs: list[subprocess.Popen] = []

    def start(args: list[str], log: str) -> subprocess.Popen:
        p = subprocess.Popen(args, env=env, stdout=open(out / log, "w"),
                             stderr=subprocess.STDOUT, start_new_session=True)
        procs.append(p)
        return p

    sim = exe("leaf_sim", "sim_node")
    start([sim, "--ros-args", "-r", "__node:=world", "-r", "/model/state:=/rig/world/state",
           "-r", "/model/joint_states:=/rig/world/joint_states",
           "-r", "/model/contacts:=/rig/world/contacts", "-p", f"mu:={world_mu}",
           "-p", "reset_grid_s:=0.5"], "world.log")
    start([sim, "--ros-args", "-r", "__node:=model", "-p", "mu:=1.0", "-p", "reset_grid_s:=0.5"],
          "model.log")
    # the camera resets world and model, configures the tracker from the initial state and
    # starts publishing (after a second reset) once the tracker subscribes
    start([exe("leaf_lab", "virtual_camera"), "--ros-args", "-p", "fps:=100.0",
           "-p", "reset_grid_s:=0.5",
           "-p", f"calibration_file:={cal}", "-p", "reset_services:=[/world/reset,/model/reset]",
           "-p", "start_when_subscribed_by:=tracker_node"], "camera.log")
    start([exe("leaf_lab", "compare_node"), "--ros-args", "-p", f"output_dir:={out}/summary",
           "-p", "offset_mode:=estimate", "-p", "max_lag_s:=0.5"], "compare.log")
    deadline = time.monotonic() + 60
    while not cal.exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    if not cal.exists():
        raise SystemExit(f"virtual_camera wrote no {cal}; see {out}/camera.log")
    start([exe("leaf_tracking", "tracker_node"), "--ros-args", "-p", f"config:={cal}"],
          "tracker.log")
    ps = [psutil.Process(p.pid) for p in procs]
    for p in ps:
        p.cpu_percent(None)
    time.sleep(duration)
    cpu = sum(p.cpu_percent(None) for p in ps if p.is_running())
    for p in reversed(procs):  # compare first: its summary must see everything
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)
    return json.loads((out / "summary" / "summary.json").read_text()), cpu


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--different-mu", type=float, default=0.6)
    ap.add_argument("--out", default=tempfile.mkdtemp(prefix="bench_compare_"))
    a = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    res = {}
    for label, mu in (("equal", 1.0), ("different", a.different_mu)):
        doc, cpu = run(mu, a.duration, Path(a.out) / label, env)
        w = doc["whole_run"] or {}
        res[label] = (w, cpu, doc["windows"]["stats"].get("agreement_score", {}))
        print(f"{label:9s} world mu={mu}: score {w.get('agreement_score')}, window score median "
              f"{res[label][2].get('median')}, terms {w.get('score_terms')}, rms_yc_a "
              f"{w.get('rms_yc_artificial_m')}, rms_yc_n {w.get('rms_yc_natural_m')}, freq a "
              f"{w.get('freq_artificial_model_hz')}/{w.get('freq_artificial_measured_hz')} Hz, "
              f"outcome {w.get('outcome_model')}/{w.get('outcome_measured')}, lag "
              f"{w.get('phase_lag_s')} s, cpu {cpu:.0f} %", flush=True)
    print(f"summaries in {a.out}")
    e, d = res["equal"], res["different"]
    print(f"BENCH compare score_equal={e[0].get('agreement_score', float('nan')):.3f} "
          f"score_different={d[0].get('agreement_score', float('nan')):.3f} "
          f"window_median_equal={e[2].get('median', float('nan')):.3f} "
          f"window_median_different={d[2].get('median', float('nan')):.3f} "
          f"cpu_percent={e[1]:.0f} duration_s={a.duration:g}")


if __name__ == "__main__":
    sys.exit(main())
