"""Benchmark of the leaf_sim model core (not a test: prints figures and ratios).

1. a 10 s hybrid run at U = 6 m/s (default pair, Eq. 8 gust): wall time and real-time factor of
   leaf_sim.solver.simulate (compiled Dormand-Prince 5(4), numba);
2. the reference: the same equations (the same source, imported without numba) integrated by
   scipy.integrate.solve_ivp(method='Radau', rtol=1e-6, atol=1e-9) in the same process;
   speedup = its wall time / ours; max |delta phi| between the two on the 1 ms output grid.
   For scale also Radau and LSODA driving our compiled RHS (the integrator-only ratio);
3. the paper's 45-run sweep (10 s each) on all cores;
4. offline sim_node (realtime:=false, defaults: 500 states/s of model time published, the TENG
   prediction at 20 us) in this process: model time per wall second and per CPU second of the
   process (the fair figure on a shared machine), against the solver alone (its ceiling);
5. the flexible-lamina model (leaf_sim.flex_solver, lamina_segments 3, strip wind, contact
   along the laminae) on a 10 s run at U = 6 m/s, mu = 0.6: real-time factor per process CPU
   second (one core) and per wall second of simulate_flexible (Rosenbrock-W, numba), against
   scipy.integrate.solve_ivp(method='Radau', rtol=1e-6, atol=1e-9) driving the same compiled
   right-hand side from the same start state (the integrator-only ratio; a plain-Python RHS
   would only make the ratio larger), with max |delta phi| on the 1 ms output grid.

``--only flexible`` runs item 5 alone, ``--only offline`` item 4 alone (their keys only).
Last line: BENCH model rtf=... sweep45_s=... speedup=... max_dphi_rad=... flex_rtf_cpu=...
"""

from __future__ import annotations

import os
import sys
import time

import machine  # bench/machine.py: states the CPU and the load before the run
import numpy as np
from scipy.integrate import solve_ivp

from leaf_sim import assemble, dynamics
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate
from leaf_sim.sweep import run_sweep


def pure_python_rhs():
    """The same model source imported with numba.njit replaced by the identity: a plain Python
    right-hand side (the issue's 'straightforward implementation'), in this process."""
    import importlib

    import numba

    names = ["leaf_sim.aero", "leaf_sim.wind", "leaf_sim.contact", "leaf_sim.dynamics"]
    saved = {n: sys.modules.pop(n) for n in names}
    real_njit = numba.njit

    def identity(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

    numba.njit = identity
    try:
        pure = importlib.import_module("leaf_sim.dynamics")
    finally:
        numba.njit = real_njit
        for n in names:
            sys.modules[n] = saved[n]
    return pure.rhs


def best_of(n: int, fn):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def offline_sim_node(duration_s: float = 60.0) -> dict:
    """sim_node with realtime:=false in this process on a private ROS domain, default
    parameters (500 states/s of model time, the TENG at 20 us): model time per wall and per CPU
    second of the process, and the solver alone on the same run for the ceiling."""
    import random

    os.environ["ROS_DOMAIN_ID"] = str(random.randint(100, 200))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from leaf_sim.sim_node import SimNode

    rclpy.init(
        args=[
            "--ros-args",
            "-p",
            "realtime:=false",
            "-p",
            f"duration_s:={duration_s}",
            "-p",
            "exit_when_done:=false",
        ]
    )
    try:
        node = SimNode()
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        c0, w0 = time.process_time(), time.perf_counter()
        while not node.done:
            ex.spin_once(timeout_sec=0.1)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        n_states = node.n_pub
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    pair = load_pair()
    c0 = time.process_time()
    simulate(pair, duration_s)
    solver_cpu = time.process_time() - c0
    return {
        "node_rtf_wall": duration_s / wall,
        "node_rtf_cpu": duration_s / cpu,
        "solver_rtf_cpu": duration_s / solver_cpu,
        "states": n_states,
    }


def flexible_bench(t_end: float = 10.0) -> dict:
    """Item 5: the flexible model against Radau on the same equations (see the docstring)."""
    from leaf_sim import flex_solver as fs
    from leaf_sim import flexible as fx

    pair = load_pair(overrides={"lamina_model": "flexible", "wind.speed_mps": 6.0, "mu": 0.6})
    fs.simulate_flexible(pair, 0.01)  # load the numba cache / compile once, not timed
    cpu, wall, res = [], [], None
    for _ in range(3):  # min of 3: load on a shared machine
        c0, w0 = time.process_time(), time.perf_counter()
        res = fs.simulate_flexible(pair, t_end)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    m = fs.build(pair)
    y0 = fs.start_state(pair, m)
    fs.freeze_wind_direction(m, y0)

    def f(t, y):
        return fx.rhs(t, y, m.p, m.ch, m.fp, m.ts, m.us)

    f(0.0, y0)  # load (or compile) the RHS kernel before the clock starts
    c0, w0 = time.process_time(), time.perf_counter()
    ref = solve_ivp(f, (0.0, t_end), y0, method="Radau", rtol=1e-6, atol=1e-9, t_eval=res.t_s)
    ref_cpu, ref_wall = time.process_time() - c0, time.perf_counter() - w0
    if not ref.success:
        raise RuntimeError(f"reference Radau failed: {ref.message}")
    n1 = m.n + 1
    dphi = float(np.max(np.abs(ref.y[[0, n1]].T - res.phi)))
    out = {
        "flex_rtf_cpu": t_end / min(cpu),
        "flex_rtf_wall": t_end / min(wall),
        "flex_speedup": ref_cpu / min(cpu),
        "flex_max_dphi_rad": dphi,
    }
    print(
        f"flexible model U=6 m/s mu=0.6, {t_end:g} s, lamina_segments {m.n} ({m.ny} states): "
        f"process CPU {min(cpu) * 1e3:.0f} ms (wall {min(wall) * 1e3:.0f} ms), real-time "
        f"factor {out['flex_rtf_cpu']:.0f} per CPU second ({out['flex_rtf_wall']:.0f} wall), "
        f"{res.n_steps} steps, {len(res.events)} contact events, status {res.status}"
    )
    print(
        f"reference solve_ivp Radau rtol=1e-6 atol=1e-9, same compiled RHS: CPU {ref_cpu:.2f} s "
        f"(wall {ref_wall:.2f} s), {ref.nfev} RHS calls; speedup {out['flex_speedup']:.1f}x "
        f"(CPU); max |dphi| = {dphi:.2e} rad"
    )
    return out


def _print_offline(node: dict) -> None:
    print(
        f"offline sim_node (rigid), 60 s of model time, {node['states']} states published: "
        f"real-time factor {node['node_rtf_wall']:.0f} (wall), {node['node_rtf_cpu']:.0f} "
        f"(process CPU; issue 16: >= 100); the solver alone {node['solver_rtf_cpu']:.0f} (CPU): "
        f"node/solver {node['node_rtf_cpu'] / node['solver_rtf_cpu']:.2f}"
    )


def main() -> int:
    if sys.argv[1:] == ["--only", "flexible"]:
        fl = flexible_bench()
        print("BENCH model " + " ".join(f"{k}={v:.3g}" for k, v in fl.items()))
        return 0
    if sys.argv[1:] == ["--only", "offline"]:
        node = offline_sim_node(60.0)
        _print_offline(node)
        print(
            f"BENCH model node_rtf_cpu={node['node_rtf_cpu']:.0f} "
            f"node_rtf_wall={node['node_rtf_wall']:.0f} "
            f"solver_rtf_cpu={node['solver_rtf_cpu']:.0f}"
        )
        return 0
    t_end = 10.0
    pair = load_pair(overrides={"wind.speed_mps": 6.0})
    simulate(pair, 0.01)  # load the numba cache / compile once, not timed
    wall, res = best_of(5, lambda: simulate(pair, t_end))
    rtf = t_end / wall
    print(
        f"hybrid run U=6 m/s, {t_end:g} s model time: wall {wall * 1e3:.1f} ms, "
        f"real-time factor {rtf:.0f}, {res.n_steps} steps, {len(res.events)} contact events, "
        f"status {res.status}"
    )

    p, ts, us, nat, art = assemble.pack(pair)
    y0 = assemble.start_state(pair, p, nat, art)
    assemble.freeze_wind_direction(p, y0)
    rhs_c = dynamics.rhs

    def f_compiled(t, y):
        return rhs_c(t, y, p, ts, us)

    rhs_py = pure_python_rhs()

    def f_python(t, y):
        return rhs_py(t, y, p, ts, us)

    def radau(f):
        return solve_ivp(f, (0.0, t_end), y0, method="Radau", rtol=1e-6, atol=1e-9, t_eval=res.t_s)

    wall_ref, ref = best_of(3, lambda: radau(f_python))  # min of 3: load on a shared machine
    if not ref.success:
        print(f"reference Radau failed: {ref.message}")
        return 1
    dphi = float(np.max(np.abs(ref.y[:2].T - res.phi)))
    speedup = wall_ref / wall
    print(
        f"reference solve_ivp Radau rtol=1e-6, plain Python RHS: wall {wall_ref:.3f} s, "
        f"{ref.nfev} RHS calls; speedup {speedup:.1f}x; max |dphi| = {dphi:.2e} rad"
    )
    wall_c, ref_c = best_of(2, lambda: radau(f_compiled))  # first call may compile a layout
    print(
        f"solve_ivp Radau rtol=1e-6 with our compiled RHS (integrator-only ratio): wall "
        f"{wall_c:.3f} s; speedup {wall_c / wall:.1f}x; max |dphi| "
        f"{np.max(np.abs(ref_c.y[:2].T - res.phi)):.2e} rad"
    )
    wall_lsoda, ls = best_of(
        2,
        lambda: solve_ivp(
            f_compiled, (0.0, t_end), y0, method="LSODA", rtol=1e-6, atol=1e-9, t_eval=res.t_s
        ),
    )
    print(
        f"solve_ivp LSODA rtol=1e-6 (compiled RHS): wall {wall_lsoda:.3f} s; "
        f"max |dphi| vs ours {np.max(np.abs(ls.y[:2].T - res.phi)):.2e} rad"
    )

    # the same comparison on a multiple-impact point of Fig. 6 (U = 5, mu = 0.6), for scale
    pair_i = load_pair(overrides={"wind.speed_mps": 5.0, "mu": 0.6})
    simulate(pair_i, 0.01)
    wall_i, res_i = best_of(3, lambda: simulate(pair_i, t_end))
    p_i, ts_i, us_i, nat_i, art_i = assemble.pack(pair_i)
    y0_i = assemble.start_state(pair_i, p_i, nat_i, art_i)
    assemble.freeze_wind_direction(p_i, y0_i)
    wall_ri, ref_i = best_of(
        2,
        lambda: solve_ivp(
            lambda t, y: rhs_py(t, y, p_i, ts_i, us_i),
            (0.0, t_end),
            y0_i,
            method="Radau",
            rtol=1e-6,
            atol=1e-9,
            t_eval=res_i.t_s,
        ),
    )
    print(
        f"impact run U=5 mu=0.6: ours {wall_i * 1e3:.1f} ms ({len(res_i.events)} events), "
        f"plain Radau {wall_ri:.3f} s, speedup {wall_ri / wall_i:.1f}x, max |dphi| "
        f"{np.max(np.abs(ref_i.y[:2].T - res_i.phi)):.2e} rad"
    )

    cores = os.cpu_count() or 1
    t0 = time.perf_counter()
    runs = run_sweep(t_end_s=10.0)
    sweep_s = time.perf_counter() - t0
    counts = {}
    for r in runs:
        counts[r.outcome] = counts.get(r.outcome, 0) + 1
    print(f"45-run sweep (10 s each) on {cores} cores: {sweep_s:.2f} s; outcomes {counts}")
    node = offline_sim_node(60.0)
    _print_offline(node)
    fl = flexible_bench()
    print(
        f"BENCH model rtf={rtf:.0f} sweep45_s={sweep_s:.2f} speedup={speedup:.1f} "
        f"max_dphi_rad={dphi:.1e} node_rtf_cpu={node['node_rtf_cpu']:.0f} "
        f"node_rtf_wall={node['node_rtf_wall']:.0f} "
        + " ".join(f"{k}={v:.3g}" for k, v in fl.items())
    )
    return 0


if __name__ == "__main__":
    machine.announce()
    sys.exit(main())
