"""The live comparison on the virtual rig, measured: `virtual_wind_test.launch.yaml` (world sim ->
virtual camera -> tracker, world gap -> virtual 6517B -> electrometer driver, model sim,
compare_node, recorder) for `--duration` s of wind, once with the world equal to the model
(`world_like_model:=true`) and once with the default, deliberately different world; both at
U = 6 m/s in the repeated-impact regime (mu = 0.6, kappa = 1). Prints the whole-run contact
metrics and the CPU of the rig (psutil over the launch's process tree, 100 % = one core).

    python bench/compare.py --duration 12
    python bench/compare.py --parts-only    # compare_node's tick and intake ratios only
Before the rig runs it prints compare_node's per-tick and per-message costs, old way against new
way in this process (bench/compare_parts.py).
Last line: BENCH compare score_equal=... score_different=... event_f1_equal=... ...
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import compare_parts  # bench/compare_parts.py: the tick and the intake, old vs new
import machine  # bench/machine.py: states the CPU and the load before the run
import psutil

NAN = float("nan")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(label: str, world_like_model: bool, args, out: Path, env: dict) -> tuple[dict, float]:
    ros2 = shutil.which("ros2")
    if ros2 is None:
        raise SystemExit("bench/compare.py: no ros2 on PATH; source ros_ws/setup.bash")
    bag, report = out / label, out / f"{label}_report"
    cmd = [
        ros2,
        "launch",
        "leaf_lab",
        "virtual_wind_test.launch.yaml",
        f"duration:={args.duration}",
        f"mu:={args.mu}",
        f"kappa:={args.kappa}",
        f"wind_speed:={args.wind_speed}",
        f"bag:={bag}",
        f"report_dir:={report}",
        f"scpi_port:={_free_port()}",
        f"world_like_model:={'true' if world_like_model else 'false'}",
    ]
    with (out / f"{label}.log").open("w") as log:
        p = subprocess.Popen(
            cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        root = psutil.Process(p.pid)
        samples: list[float] = []
        procs: dict[int, psutil.Process] = {}
        while p.poll() is None:
            try:
                for c in root.children(recursive=True):
                    if c.pid not in procs:
                        procs[c.pid] = c
                        c.cpu_percent(None)
            except psutil.NoSuchProcess:
                break
            time.sleep(1.0)
            total = 0.0
            for c in list(procs.values()):
                try:
                    total += c.cpu_percent(None)
                except psutil.NoSuchProcess:
                    procs.pop(c.pid, None)
            samples.append(total)
        p.wait()
    summary = report / "summary.json"
    if not summary.exists():
        raise SystemExit(f"no summary from the {label} run; see {out}/{label}.log")
    # the busy middle of the run (start-up and stop excluded)
    busy = sorted(samples)[len(samples) // 2 :] if samples else [NAN]
    return json.loads(summary.read_text()), sum(busy) / len(busy)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--mu", type=float, default=0.6)
    ap.add_argument("--kappa", type=float, default=1.0)
    ap.add_argument("--wind-speed", type=float, default=6.0)
    ap.add_argument("--out", default=None, help="folder for the bags (default: a new temp dir)")
    ap.add_argument("--parts-only", action="store_true", help="the ratios only, no rig runs")
    a = ap.parse_args()
    parts = compare_parts.run()
    ratios = (
        f"tick_ratio={parts['compare_tick']:.1f} "
        f"tick_ratio_300s={parts['compare_tick_300s']:.1f} "
        f"intake_ratio={parts['model_intake']:.1f}"
    )
    if a.parts_only:
        print(f"BENCH compare {ratios}")
        return 0
    a.out = a.out or tempfile.mkdtemp(prefix="bench_compare_")
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {}
    for label, like in (("equal", True), ("different", False)):
        doc, cpu = run(label, like, a, out, env)
        w = doc["whole_run"] or {}
        res[label] = (w, cpu)
        print(
            f"{label:9s}: score {w.get('agreement_score')}, terms {w.get('score_terms')}, "
            f"impacts/s model {w.get('impact_rate_model_hz')} electrical "
            f"{w.get('impact_rate_electrical_hz')} tracked {w.get('impact_rate_tracked_hz')}, "
            f"event P {w.get('event_precision')} R {w.get('event_recall')}, charge/contact "
            f"{w.get('charge_per_contact_model_c')} / {w.get('charge_per_contact_measured_c')}"
            f" C, energy {w.get('energy_model_j')} / {w.get('energy_measured_j')} J, rms_yc "
            f"a/n {w.get('rms_yc_artificial_m')}/{w.get('rms_yc_natural_m')} m, outcome "
            f"{w.get('outcome_model')}/{w.get('outcome_measured')}, cpu {cpu:.0f} %",
            flush=True,
        )
    print(f"bags and summaries in {out}")
    e, d = res["equal"][0], res["different"][0]

    def g(w, k):
        v = w.get(k)
        return NAN if v is None else v

    qm, qs = g(e, "charge_per_contact_model_c"), g(e, "charge_per_contact_measured_c")
    ratio = qs / qm if qm else NAN
    print(
        f"BENCH compare score_equal={g(e, 'agreement_score'):.3f} "
        f"score_different={g(d, 'agreement_score'):.3f} "
        f"event_f1_equal={g(e, 'event_f1'):.3f} event_f1_different={g(d, 'event_f1'):.3f} "
        f"charge_ratio_equal={ratio:.3f} "
        f"cpu_percent={res['equal'][1]:.0f} duration_s={a.duration:g} mu={a.mu:g} {ratios}"
    )
    return 0


if __name__ == "__main__":
    machine.announce()
    sys.exit(main())
