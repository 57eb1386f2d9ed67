"""compare_node's CPU per window, old way against new way in this process, on a realistic stream
at the e2e bench's 20 windows/s (4 s windows, offset_mode estimate, as the virtual rig runs it).

The stream: leaf_sim's model (mu = 0.6, repeated impacts, 500 Hz) against a slightly different
world (mu = 0.66) sampled like the tracker (100 Hz, 30 um / 1 mrad noise, 1 % lost frames), the
model's contact events, electrical events from the world's impacts and 50 ms electrometer
blocks. Each tick is compare_node's own `_tick_locked` (a CompareNode in this process, on a
private ROS domain, nothing subscribed): window end, the shared episodes, the window, the
metrics message and its publication, /diagnostics and /compare/intake. Old and new run on the
same data at each tick, alternating which goes first; CPU by time.thread_time (the tick's
thread: the publications are written in it); the medians carry the claim. Old = the code before
issue 15's compare work (old_way below); the windows of both must agree.

    python bench/compare_window.py [--duration 30] [--ticks 200]
Last line: BENCH compare_window tick_old_ms=... tick_new_ms=... ratio=... cpu_percent_new=...
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import random
import sys
import time

import numpy as np

T0 = 1000.0  # stamps far from 0
RATE_HZ = 20.0


def _count_impacts_loop(gap, contact_gap, release_gap):
    """leaf_sim.outcome._count_impacts before issue 15: the state machine sample by sample."""
    in_contact = bool(gap[0] <= contact_gap)
    n = 0
    for g in gap[1:]:
        if in_contact:
            if g > release_gap:
                in_contact = False
        elif g <= contact_gap:
            in_contact = True
            n += 1
    return n


def _match_times_old(a, b, tolerance_s):
    """leaf_common.contacts.match_times before issue 15: the assignment solved per cluster, a
    cluster of one time per side included."""
    from scipy.optimize import linear_sum_assignment

    a, b = np.asarray(a, float), np.asarray(b, float)
    ia_all, ib_all = np.flatnonzero(np.isfinite(a)), np.flatnonzero(np.isfinite(b))
    if not len(ia_all) or not len(ib_all):
        return []
    times = np.concatenate([a[ia_all], b[ib_all]])
    side = np.concatenate([np.zeros(len(ia_all), int), np.ones(len(ib_all), int)])
    index = np.concatenate([ia_all, ib_all])
    order = np.argsort(times, kind="stable")
    pairs = []
    for cl in np.split(order, np.flatnonzero(np.diff(times[order]) > tolerance_s) + 1):
        ia, ib = index[cl][side[cl] == 0], index[cl][side[cl] == 1]
        if not len(ia) or not len(ib):
            continue
        dist = np.abs(a[ia][:, None] - b[ib][None, :])
        big = 1.0 + tolerance_s * (len(ia) + len(ib))
        rows, cols = linear_sum_assignment(np.where(dist <= tolerance_s, dist, big))
        pairs += [
            (int(ia[r]), int(ib[c])) for r, c in zip(rows, cols) if dist[r, c] <= tolerance_s
        ]
    return sorted(pairs)


@contextlib.contextmanager
def old_way(node_module):
    """The code before this work: the four spectra one by one, the impact count's loop, the
    assignment solver for every cluster of event times, the
    node's /diagnostics and /compare/intake published with every window, a new metrics
    message per window."""
    from leaf_common import contacts
    from leaf_lab.compare import signals
    from leaf_sim import outcome

    saved = (
        contacts.match_times,
        signals.dominant_frequencies,
        outcome._count_impacts,
        node_module.INTAKE_PERIOD_S,
        node_module.DIAG_PERIOD_S,
        node_module.metrics_to_msg,
    )
    to_msg = node_module.metrics_to_msg

    def one_by_one(xs, dt, f_min, f_max):
        return [signals.dominant_frequency(x, dt, f_min, f_max) for x in xs]

    signals.dominant_frequencies = one_by_one
    contacts.match_times = _match_times_old
    outcome._count_impacts = _count_impacts_loop
    node_module.INTAKE_PERIOD_S = node_module.DIAG_PERIOD_S = 0.0
    node_module.metrics_to_msg = lambda m, msg=None: to_msg(m)  # a new message per window
    try:
        yield
    finally:
        (
            contacts.match_times,
            signals.dominant_frequencies,
            outcome._count_impacts,
            node_module.INTAKE_PERIOD_S,
            node_module.DIAG_PERIOD_S,
            node_module.metrics_to_msg,
        ) = saved


def stream(duration_s: float):
    """(model rows, measured rows, model events, electrical events, voltage rows), time-sorted
    arrays with stamps from T0 (see the module doc)."""
    from leaf_sim.params import load_pair
    from leaf_sim.solver import simulate

    base = {"wind.speed_mps": 6.0, "kappa": 1.0}
    model = simulate(load_pair().replace(dict(base, mu=0.6)), duration_s, output_dt_s=2e-3)
    world = simulate(load_pair().replace(dict(base, mu=0.66)), duration_s, output_dt_s=2e-3)
    rng = np.random.default_rng(5)
    t = T0 + model.t_s
    mod = np.column_stack(
        [t, model.theta_e, model.y_c, model.gap_m, model.phi[:, 1], np.maximum(model.gap_m, 0)]
    )
    k = slice(0, None, 5)  # 100 Hz frames
    tw = T0 + world.t_s[k] + 0.003  # the camera's own phase
    n = len(tw)
    ang = world.theta_e[k] + rng.normal(0, 1e-3, (n, 2))
    yc = world.y_c[k] + rng.normal(0, 30e-6, (n, 2))
    sep = world.gap_m[k] + rng.normal(0, 30e-6, n)
    mea = np.column_stack([tw, ang, yc, sep, world.phi[k, 1], sep])
    mea[rng.random(n) < 0.01, 1:] = np.nan  # lost frames
    kind = {"impact": 0, "separation": 1}
    mev = np.array([(T0 + e.t_s, kind[e.kind]) for e in model.events]).reshape(-1, 2)
    eev = np.array(
        [(T0 + e.t_s + 0.001, kind[e.kind]) for e in world.events if e.t_s > 0]
    ).reshape(-1, 2)
    tv = T0 + np.arange(0.0, duration_s, 2e-3)
    volts = np.interp(tv, T0 + world.t_s, np.maximum(world.gap_m, 0)) * 1e3
    volts += rng.normal(0, 5e-3, len(tv))
    return mod, mea, mev, eev, np.column_stack([tv, volts])


def feed(data, parts, t0: float, t1: float) -> None:
    """Rows stamped in [t0, t1) into data, as the node's intake takes them."""
    mod, mea, mev, eev, volt = parts
    for row in mod[(mod[:, 0] >= t0) & (mod[:, 0] < t1)]:
        data.model.append(*row)
    for row in mea[(mea[:, 0] >= t0) & (mea[:, 0] < t1)]:
        data.measured.append(*row)
    for ts, kind in mev[(mev[:, 0] >= t0) & (mev[:, 0] < t1)]:
        data.model_events.append(ts, kind, np.nan, np.nan, np.nan)
        data.model_event_messages += 1
    for ts, kind in eev[(eev[:, 0] >= t0) & (eev[:, 0] < t1)]:
        charge = 0.7e-9 if kind == 0 else -0.7e-9
        data.electrical_events.append(ts, kind, charge, np.nan, 10e6)
        data.electrical_event_messages += 1
    v = volt[(volt[:, 0] >= t0) & (volt[:, 0] < t1)]
    if len(v):
        data.voltage.extend(v[:, 0], v[:, 1], np.full(len(v), 2e-3))
        data.electrometer_blocks += 1
        data.electrometer_complete_s = float(v[-1, 0])


def _same(a, b) -> bool:
    from leaf_lab.compare.window import MESSAGE_FIELDS

    for name in MESSAGE_FIELDS:
        if name == "lag_s":
            continue
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, float):
            if math.isnan(x) != math.isnan(y):
                return False
            if not math.isnan(x) and abs(x - y) > 1e-9 * max(1.0, abs(x), abs(y)):
                return False
        elif x != y:
            return False
    return True


def run(duration_s: float, ticks: int) -> dict:
    # a private ROS domain on loopback: a rig running on this machine must not feed this node
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(150, 220))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy

    from leaf_lab import compare_node as cn
    from leaf_lab.compare.data import CompareData

    parts = stream(duration_s)
    rclpy.init(args=["--ros-args", "-p", f"rate_hz:={RATE_HZ}", "-p", "offset_mode:=estimate"])
    node = cn.CompareNode()
    try:
        node._timer.cancel()  # the ticks are called here
        node.data = data = CompareData()
        data.run_start_s = T0
        n_ticks = int(duration_s * RATE_HZ)
        first = max(0, n_ticks - ticks)
        times: dict[bool, list[float]] = {True: [], False: []}
        for k in range(n_ticks):
            feed(data, parts, T0 + k / RATE_HZ, T0 + (k + 1) / RATE_HZ)
            if k < first:
                if k % 10 == 0:  # the run so far, so that the shared parts are as live
                    node._last_end, node._next_tick = -math.inf, -math.inf
                    node._tick_locked()
                continue
            got = {}
            for old in (k % 2 == 0, k % 2 == 1):
                node._last_end, node._next_tick = -math.inf, -math.inf
                n0 = len(node.windows)
                with old_way(cn) if old else contextlib.nullcontext():
                    c0 = time.thread_time()
                    node._tick_locked()
                    c1 = time.thread_time()
                if len(node.windows) > n0:
                    times[old].append(c1 - c0)
                    got[old] = node.windows[-1]
            if len(got) == 2 and not _same(got[True], got[False]):
                raise SystemExit(f"bench compare_window: old and new windows differ at tick {k}")
    finally:
        node.destroy_node()
        rclpy.shutdown()
    old, new = float(np.median(times[True])), float(np.median(times[False]))
    return {
        "tick_old_ms": 1e3 * old,
        "tick_new_ms": 1e3 * new,
        "ratio": old / new,
        "ticks": len(times[False]),
        # one core = 100 %: the windows alone at 20 windows/s
        "cpu_percent_old": 100 * old * RATE_HZ,
        "cpu_percent_new": 100 * new * RATE_HZ,
    }


def prediction_extend(run_s: float = 180.0) -> tuple[float, float]:
    """(old, new) CPU seconds per tick to extend the whole-run prediction arrays (t, g, q, p of
    the TENG on the model's gap: episodes.py) by one tick's 25 samples, run_s into a run:
    joining new arrays (old) against the growable ones (new)."""
    from leaf_lab.compare.episodes import _Grow

    n, k = int(run_s * 500), 25
    new_vals = np.ones(k)

    def old():
        arrs = [np.zeros(n) for _ in range(4)]
        c0 = time.thread_time()
        for _ in range(40):
            arrs = [np.concatenate([a, new_vals]) for a in arrs]
        return (time.thread_time() - c0) / 40

    def new():
        arrs = [_Grow(np.zeros(n)) for _ in range(4)]
        c0 = time.thread_time()
        for _ in range(40):
            for a in arrs:
                a.extend(new_vals)
        return (time.thread_time() - c0) / 40

    return min(old() for _ in range(5)), min(new() for _ in range(5))


def leaves_intake() -> tuple[float, float]:
    """(old, new) CPU seconds per /tracking/leaves message taken: deserialized then added
    (old) against read from its CDR bytes (new, compare/raw_state.py)."""
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import TrackedLeaves
    from leaf_lab.compare import ingest
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData

    cfg, raws = CompareConfig(), []
    for k in range(100):
        m = TrackedLeaves()
        m.header.stamp.sec, m.header.stamp.nanosec = 100, k * 10_000_000
        m.header.frame_id, m.frame_index = "camera", k
        m.natural.valid = m.artificial.valid = m.separation_valid = True
        raws.append(serialize_message(m))

    def best(take) -> float:
        out = []
        for _ in range(5):
            d = CompareData()
            c0 = time.thread_time()
            for r in raws:
                take(d, r)
            out.append((time.thread_time() - c0) / len(raws))
        return min(out)

    old = best(
        lambda d, r: ingest.add_tracked_leaves(d, deserialize_message(r, TrackedLeaves), cfg)
    )
    return old, best(lambda d, r: ingest.add_tracked_leaves_raw(d, r, cfg))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=30.0, help="stream length [s]")
    ap.add_argument("--ticks", type=int, default=200, help="ticks measured (the last ones)")
    a = ap.parse_args()
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import machine  # bench/machine.py: states the CPU and the load before the run

    machine.announce()
    r = run(a.duration, a.ticks)
    l_old, l_new = leaves_intake()
    r["leaves_ratio"] = l_old / l_new
    print(
        f"/tracking/leaves per message: old {l_old * 1e6:.1f} us, new {l_new * 1e6:.1f} us CPU: "
        f"ratio {l_old / l_new:.1f}x",
        flush=True,
    )
    p_old, p_new = prediction_extend()
    r["extend_ratio"] = p_old / p_new
    print(
        f"prediction arrays extended per tick 180 s into a run: old {p_old * 1e6:.0f} us, "
        f"new {p_new * 1e6:.1f} us CPU: ratio {p_old / p_new:.0f}x",
        flush=True,
    )
    print(
        f"compare_node tick (4 s window, estimate, {RATE_HZ:g} windows/s), median of "
        f"{r['ticks']} ticks: old {r['tick_old_ms']:.2f} ms, new {r['tick_new_ms']:.2f} ms CPU "
        f"per window: ratio {r['ratio']:.2f}x; the windows alone: {r['cpu_percent_old']:.1f} % "
        f"-> {r['cpu_percent_new']:.1f} % of one core",
        flush=True,
    )
    print(
        f"BENCH compare_window tick_old_ms={r['tick_old_ms']:.2f} "
        f"tick_new_ms={r['tick_new_ms']:.2f} ratio={r['ratio']:.2f} "
        f"cpu_percent_old={r['cpu_percent_old']:.1f} cpu_percent_new={r['cpu_percent_new']:.1f} "
        f"extend_ratio={r['extend_ratio']:.0f} leaves_ratio={r['leaves_ratio']:.1f} "
        f"load={os.getloadavg()[0]:.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
