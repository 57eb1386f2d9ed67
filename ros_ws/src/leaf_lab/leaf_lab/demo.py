"""The README's main job: a virtual wind test, end to end, for a fixed duration.

Starts `ros2 launch leaf_lab virtual_wind_test.launch.yaml` (virtual rig + model + tracker +
electrometer + comparison + recorder), lets the wind blow for `--duration` seconds (the world
ends the launch), and prints where the bag and the report are, the bag's `ros2 bag info` and the
headline table of the comparison. By default the pair is the paper's recommended design
(mu = 0.6, kappa = 1 at 6 m/s), which makes repeated contact-separation: the harvester at work.
Ctrl-C stops the whole rig (SIGINT to the launch, which stops its nodes; the recorder closes the
bag, compare_node writes the summary) and still prints what was written.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

STARTUP_S = 8.0  # nodes load numba caches and discover each other before the wind test counts
# sim_node's bounds (leaf_sim/node_params.py): the same range is checked here, with one line
MU_RANGE = KAPPA_RANGE = (0.05, 5.0)
STOP_TIMEOUT_S = 60.0
# the world ends the launch after --duration s of wind; beyond that only a hang is caught (at a
# load average of 20-30 on the 2-core machine the start-up alone took 40-80 s)
GRACE_S = 300.0  # after Ctrl-C: the launch's own stop (SIGINT, then SIGTERM) fits in this


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="./leafwind demo", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="seconds of wind (default 20)")
    ap.add_argument("--wind-speed", type=float, default=6.0, help="U [m/s] (default 6)")
    ap.add_argument(
        "--mu",
        type=float,
        default=0.6,
        help="artificial-leaf mass factor (default 0.6: repeated contact-separation "
        "at 6 m/s; 1.0 with kappa 1.0 is constant contact)",
    )
    ap.add_argument(
        "--kappa", type=float, default=1.0, help="artificial-petiole stiffness factor (default 1)"
    )
    ap.add_argument(
        "--lamina",
        choices=("rigid", "flexible"),
        default="rigid",
        help="lamina model of the model sim (and of the world with --world-like-model): rigid "
        "(Eq. 1-4, default) or flexible (bending laminae; docs/model.md)",
    )
    ap.add_argument("--out", default="runs", help="folder for bags and reports (default runs/)")
    ap.add_argument("--name", default=None, help="test name (default wind_test_<time>)")
    ap.add_argument(
        "--world-like-model",
        action="store_true",
        help="give the virtual world the model's own leaf parameters",
    )
    ap.add_argument(
        "--live-view",
        action="store_true",
        help="also start the Foxglove WebSocket endpoint on 127.0.0.1:8765",
    )
    return ap


def _ros2() -> str:
    exe = shutil.which("ros2")
    if exe is None:
        raise SystemExit(
            "demo: no ros2 command; run `source ros_ws/setup.bash` (or ./leafwind demo)"
        )
    return exe


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if not 1.0 <= args.duration <= 24 * 3600:
        print(f"demo: --duration {args.duration} s: allowed 1 s .. 24 h", file=sys.stderr)
        return 2
    if not 0.0 <= args.wind_speed <= 30.0:
        print(f"demo: --wind-speed {args.wind_speed} m/s: allowed 0..30 m/s", file=sys.stderr)
        return 2
    for flag, value, (lo, hi) in (
        ("--mu", args.mu, MU_RANGE),
        ("--kappa", args.kappa, KAPPA_RANGE),
    ):
        if not lo <= value <= hi:
            print(f"demo: {flag} {value}: allowed {lo:g}..{hi:g}", file=sys.stderr)
            return 2
    name = args.name or datetime.now().strftime("wind_test_%Y%m%d_%H%M%S")
    out = Path(args.out).resolve()
    bag, report = out / name, out / f"{name}_report"
    if bag.exists() or report.exists():
        print(
            f"demo: {bag} exists; choose another --name (nothing is overwritten)", file=sys.stderr
        )
        return 2
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    cmd = [
        _ros2(),
        "launch",
        "leaf_lab",
        "virtual_wind_test.launch.yaml",
        f"wind_speed:={args.wind_speed}",
        f"mu:={args.mu}",
        f"kappa:={args.kappa}",
        f"duration:={args.duration}",
        f"bag:={bag}",
        f"report_dir:={report}",
        f"world_like_model:={'true' if args.world_like_model else 'false'}",
        f"live_view:={'true' if args.live_view else 'false'}",
        f"lamina:={args.lamina}",
        f"world_lamina:={args.lamina if args.world_like_model else 'rigid'}",
    ]
    print(
        f'virtual wind test "{name}": U = {args.wind_speed:g} m/s, mu = {args.mu:g}, '
        f"kappa = {args.kappa:g}, {args.lamina} laminae ({_regime(args)}), world "
        f"{'= the model' if args.world_like_model else 'with its own leaves'}, "
        f"{args.duration:g} s (+{STARTUP_S:g} s start-up); Ctrl-C stops the rig",
        flush=True,
    )
    log_path = out / f"{name}_launch.log"
    with log_path.open("w") as log:
        proc = subprocess.Popen(
            cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        # The world sim ends the launch after `duration` s of wind (on_exit: shutdown); the
        # timeout only guards against a start-up that never completes.
        try:
            code = _wait(proc, STARTUP_S + args.duration, grace_s=GRACE_S)
        except KeyboardInterrupt:
            code = _stop(proc)
            print("demo: stopped by Ctrl-C; what was recorded so far:", file=sys.stderr)
            return _summarise(bag, report, log_path) or 130
    if code is not None and code != 0:
        print(
            f"demo: the launch stopped early (exit {code}); its log: {log_path}", file=sys.stderr
        )
        print(_tail(log_path), file=sys.stderr)
        return 1
    return _summarise(bag, report, log_path)


def _regime(args) -> str:
    """What the configuration is known to do at 6 m/s (docs/rig.md); elsewhere: not stated."""
    if getattr(args, "lamina", "rigid") != "rigid":
        return "flexible laminae: see the report for the regime"
    if args.wind_speed == 6.0 and args.kappa == 1.0 and args.mu == 0.6:
        return "the paper's recommended design: repeated contact-separation"
    if args.wind_speed == 6.0 and args.kappa == 1.0 and args.mu == 1.0:
        return "constant contact: no impacts expected"
    return "see the report for the regime"


def _stop(proc: subprocess.Popen) -> int | None:
    """Ctrl-C: SIGINT to the launch's process group (the launch stops its nodes in order: the
    recorder closes the bag, compare_node writes the summary); further Ctrl-C are ignored
    meanwhile so they cannot cut that short; SIGKILL only if it hangs."""
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        print(
            "\ndemo: Ctrl-C: stopping the rig (the bag and the summary are being written)",
            file=sys.stderr,
            flush=True,
        )
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
        try:
            return proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            print(
                f"demo: the rig did not stop within {STOP_TIMEOUT_S:g} s; killing it",
                file=sys.stderr,
            )
            os.killpg(proc.pid, signal.SIGKILL)
            return proc.wait()
    finally:
        signal.signal(signal.SIGINT, old)


def _wait(proc: subprocess.Popen, seconds: float, grace_s: float) -> int | None:
    """Wait for the launch to end by itself (progress bar over the expected `seconds`); after
    seconds + grace_s stop it with SIGINT and return None."""
    from tqdm import tqdm

    t0 = time.monotonic()
    with tqdm(
        total=int(seconds),
        unit="s",
        desc="wind test",
        file=sys.stderr,
        bar_format="{desc}: {bar} {n_fmt}/{total_fmt} s",
    ) as bar:
        while time.monotonic() - t0 < seconds + grace_s:
            if proc.poll() is not None:
                bar.n = int(seconds)
                bar.refresh()
                return proc.returncode
            time.sleep(0.25)
            bar.n = min(int(time.monotonic() - t0), int(seconds))
            bar.refresh()
    print("demo: the test did not end by itself; stopping it", file=sys.stderr)
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    return None


def _tail(path: Path, n: int = 30) -> str:
    return "\n".join(path.read_text(errors="replace").splitlines()[-n:])


def _summarise(bag: Path, report: Path, log_path: Path) -> int:
    ok = True
    print(f"\nbag:    {bag}")
    if (bag / "metadata.yaml").exists():
        subprocess.run([_ros2(), "bag", "info", str(bag)], check=False)
    else:
        ok = False
        print(f"  (no bag written; launch log: {log_path})")
    summary = report / "summary.json"
    print(f"report: {report}")
    if summary.exists():
        data = json.loads(summary.read_text())
        print(headline_table(data.get("whole_run") or {}))
        frac = (data.get("samples") or {}).get("tracked_fraction") or {}
        if frac:
            print(
                "  tracked (valid pose) in "
                + ", ".join(
                    f"{v:.1%} of the frames ({k})" if v is not None else f"n/a ({k})"
                    for k, v in frac.items()
                )
            )
        md = report / "summary.md"
        if md.exists():
            print(f"  full report: {md}")
    else:
        ok = False
        print(f"  (no summary written; launch log: {log_path})")
    return 0 if ok else 1


def _q(v, scale: float, unit: str) -> str:
    return "n/a" if v is None else f"{v * scale:.4g} {unit}".strip()


def headline_table(run: dict) -> str:
    """The demo's headline: impacts/s, event F1, charge per contact, energy, score, outcomes,
    model vs measured ('n/a': no data of that kind in this run)."""
    src = run.get("match_source") or "electrical"
    meas_rate = run.get(
        "impact_rate_electrical_hz" if src == "electrical" else "impact_rate_tracked_hz"
    )
    rows = [
        ("impacts / s", _q(run.get("impact_rate_model_hz"), 1, ""), _q(meas_rate, 1, "")),
        (
            "contact episodes",
            str(run.get("episodes_model", "n/a")),
            str(run.get("episodes_measured", "n/a")),
        ),
        (
            "charge per contact",
            _q(run.get("charge_per_contact_model_c"), 1e9, "nC"),
            _q(run.get("charge_per_contact_measured_c"), 1e9, "nC"),
        ),
        (
            "energy into the load",
            _q(run.get("energy_model_j"), 1e6, "uJ"),
            _q(run.get("energy_measured_j"), 1e6, "uJ"),
        ),
        (
            "mean power",
            _q(run.get("power_model_w"), 1e6, "uW"),
            _q(run.get("power_measured_w"), 1e6, "uW"),
        ),
        ("outcome class", run.get("outcome_model") or "n/a", run.get("outcome_measured") or "n/a"),
    ]
    w = max(len(r[0]) for r in rows)
    lines = [
        f"headline (whole run; measured = {src}, load {_q(run.get('load_ohm'), 1e-6, 'MOhm')}):",
        f"  {'':{w}}  {'model':>14}  {'measured':>16}",
    ]
    lines += [f"  {a:{w}}  {b:>14}  {c:>16}" for a, b, c in rows]
    terms = run.get("score_terms") or {}
    weak = [f"{k} {v:.2f}" for k, v in terms.items() if v is not None and v < 0.9]
    lines.append(
        f"  event F1 {_q(run.get('event_f1'), 1, '')} (precision "
        f"{_q(run.get('event_precision'), 1, '')}, recall "
        f"{_q(run.get('event_recall'), 1, '')})"
    )
    lines.append(
        f"  agreement score {_q(run.get('agreement_score'), 1, '')}"
        + (f"; terms below 0.9: {', '.join(weak)}" if weak else "; every score term >= 0.9")
    )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
