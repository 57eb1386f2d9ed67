"""The README's main job: a virtual wind test, end to end, for a fixed duration.

Starts `ros2 launch leaf_lab virtual_wind_test.launch.yaml` (virtual rig + model + tracker +
electrometer + comparison + recorder), lets the wind blow for `--duration` seconds, stops
everything with SIGINT (as Ctrl-C would), and prints where the bag and the report are, the
bag's `ros2 bag info` and the headline metrics of the comparison.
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


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='./leafwind demo', description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=20.0, help='seconds of wind (default 20)')
    ap.add_argument('--wind-speed', type=float, default=6.0, help='U [m/s] (default 6)')
    ap.add_argument('--mu', type=float, default=1.0, help='artificial-leaf mass factor')
    ap.add_argument('--kappa', type=float, default=1.0, help='artificial-petiole stiffness factor')
    ap.add_argument('--out', default='runs', help='folder for bags and reports (default runs/)')
    ap.add_argument('--name', default=None, help='test name (default wind_test_<time>)')
    ap.add_argument('--world-like-model', action='store_true',
                    help="give the virtual world the model's own leaf parameters")
    ap.add_argument('--live-view', action='store_true',
                    help='also start the Foxglove WebSocket endpoint on 127.0.0.1:8765')
    return ap


def _ros2() -> str:
    exe = shutil.which('ros2')
    if exe is None:
        raise SystemExit('demo: no ros2 command; run `source ros_ws/setup.bash` '
                         '(or ./leafwind demo)')
    return exe


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if not 1.0 <= args.duration <= 24 * 3600:
        print(f'demo: --duration {args.duration} s: allowed 1 s .. 24 h', file=sys.stderr)
        return 2
    if not 0.0 <= args.wind_speed <= 30.0:
        print(f'demo: --wind-speed {args.wind_speed} m/s: allowed 0..30 m/s', file=sys.stderr)
        return 2
    name = args.name or datetime.now().strftime('wind_test_%Y%m%d_%H%M%S')
    out = Path(args.out).resolve()
    bag, report = out / name, out / f'{name}_report'
    if bag.exists() or report.exists():
        print(f'demo: {bag} exists; choose another --name (nothing is overwritten)',
              file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    cmd = [_ros2(), 'launch', 'leaf_lab', 'virtual_wind_test.launch.yaml',
           f'wind_speed:={args.wind_speed}', f'mu:={args.mu}', f'kappa:={args.kappa}',
           f'duration:={args.duration}', f'bag:={bag}', f'report_dir:={report}',
           f'world_like_model:={"true" if args.world_like_model else "false"}',
           f'live_view:={"true" if args.live_view else "false"}']
    print(f'virtual wind test "{name}": U = {args.wind_speed} m/s, {args.duration:g} s '
          f'(+{STARTUP_S:g} s start-up)', flush=True)
    log_path = out / f'{name}_launch.log'
    with log_path.open('w') as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        # The world sim ends the launch after `duration` s of wind (on_exit: shutdown); the
        # timeout only guards against a start-up that never completes.
        code = _wait(proc, STARTUP_S + args.duration, grace_s=STARTUP_S * 8)
    if code is not None and code != 0:
        print(f'demo: the launch stopped early (exit {code}); its log: {log_path}',
              file=sys.stderr)
        print(_tail(log_path), file=sys.stderr)
        return 1
    return _summarise(bag, report, log_path)


def _wait(proc: subprocess.Popen, seconds: float, grace_s: float) -> int | None:
    """Wait for the launch to end by itself (progress bar over the expected `seconds`); after
    seconds + grace_s stop it with SIGINT and return None."""
    from tqdm import tqdm

    t0 = time.monotonic()
    with tqdm(total=int(seconds), unit='s', desc='wind test', file=sys.stderr,
              bar_format='{desc}: {bar} {n_fmt}/{total_fmt} s') as bar:
        while time.monotonic() - t0 < seconds + grace_s:
            if proc.poll() is not None:
                bar.n = int(seconds)
                bar.refresh()
                return proc.returncode
            time.sleep(0.25)
            bar.n = min(int(time.monotonic() - t0), int(seconds))
            bar.refresh()
    print('demo: the test did not end by itself; stopping it', file=sys.stderr)
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    return None


def _tail(path: Path, n: int = 30) -> str:
    return '\n'.join(path.read_text(errors='replace').splitlines()[-n:])


def _summarise(bag: Path, report: Path, log_path: Path) -> int:
    ok = True
    print(f'\nbag:    {bag}')
    if (bag / 'metadata.yaml').exists():
        subprocess.run([_ros2(), 'bag', 'info', str(bag)], check=False)
    else:
        ok = False
        print(f'  (no bag written; launch log: {log_path})')
    summary = report / 'summary.json'
    print(f'report: {report}')
    if summary.exists():
        data = json.loads(summary.read_text())
        metrics = data.get('whole_run', data)
        keys = ('agreement_score', 'rms_yc_artificial_m', 'rms_yc_natural_m',
                'freq_artificial_model_hz', 'freq_artificial_measured_hz',
                'impact_rate_model_hz', 'impact_rate_tracked_hz', 'impact_rate_electrical_hz',
                'outcome_model', 'outcome_measured')
        print('headline metrics:')
        for k in keys:
            if k in metrics:
                v = metrics[k]
                if v is None:
                    v = 'n/a (no data in this run)'
                print(f'  {k:30s} {v:.4g}' if isinstance(v, float) else f'  {k:30s} {v}')
        md = report / 'summary.md'
        if md.exists():
            print(f'  full report: {md}')
    else:
        ok = False
        print(f'  (no summary written; launch log: {log_path})')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
