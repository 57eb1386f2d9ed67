"""The sim node's parameters as data (leaf_common.node.spec): default, description, range,
whether it changes while running. No rclpy: the CLIs and the tests share the same ranges.
Parameters not marked dynamic are read at start-up (restart the node to change them).
"""

from __future__ import annotations

import math
from typing import Any

from leaf_common.node.spec import Param, ParamTable
from leaf_sim.laminate import MAX_SEGMENTS, MIN_SEGMENTS
from leaf_sim.params import LAMINA_MODELS, PairParams, load_pair

PARAMS: dict[str, Param] = {
    "natural_params_file": Param("", "YAML of the natural leaf (empty: packaged N. oleander)"),
    "artificial_params_file": Param("", "YAML of the artificial leaf (empty: packaged prototype)"),
    "model_params_file": Param("", "YAML of aero/wind/contact/solver defaults (empty: packaged)"),
    "mu": Param(
        1.0, "mass factor of the artificial leaf, mu*m_A (Eq. 7) [-]", 0.05, 5.0, dynamic=True
    ),
    "kappa": Param(
        1.0,
        "stiffness factor of the artificial petiole, kappa*Kt_A (Eq. 7) [-]",
        0.05,
        5.0,
        dynamic=True,
    ),
    "wind_speed": Param(6.0, "mean wind speed U [m/s]", 0.0, 30.0, dynamic=True),
    "gust_amplitude": Param(
        0.2, "relative gust a in U(1 + a sin(2 pi t/T_U)) (Eq. 8) [-]", 0.0, 1.0, dynamic=True
    ),
    "gust_period": Param(2.0, "gust period T_U (Eq. 8) [s]", 0.05, 120.0, dynamic=True),
    "wind_direction_deg": Param(
        math.nan,
        "direction of travel of the air in the side view, "
        "0 = +x [deg]; NaN = per leaf from psi0 (fixed convention only)",
        -180.0,
        180.0,
        nan_ok=True,
        dynamic=True,
    ),
    "lamina": Param(
        "rigid",
        "lamina model: rigid (Eq. 1-4) or flexible (bending laminae, contact along them; "
        "docs/model.md)",
        choices=LAMINA_MODELS,
    ),
    "lamina_segments": Param(
        3,
        "lamina:=flexible: bending hinges per lamina (pieces = hinges + 1) [-]",
        MIN_SEGMENTS,
        MAX_SEGMENTS,
    ),
    "psi0_natural_deg": Param(
        6.0, "initial angle between natural leaf and flow [deg]", -90.0, 90.0
    ),
    "psi0_artificial_deg": Param(
        12.0, "initial angle between artificial leaf and flow [deg]", -90.0, 90.0
    ),
    "psi_convention": Param(
        "leaf_frame",
        "Eq. S5 reading: leaf_frame or fixed (docs/model.md)",
        choices=("leaf_frame", "fixed"),
    ),
    "wind_from": Param("tip", "side the wind arrives from: tip or stem", choices=("tip", "stem")),
    "rate_hz": Param(
        500.0, "published states per second of model time [Hz]", 1.0, 10000.0, dynamic=True
    ),
    "state_rate_hz": Param(
        0.0,
        "/model/state at this rate: the first grid sample at or after each 1/this of model "
        "time (the virtual camera's frame selection); 0 or >= rate_hz = every grid sample; "
        "the grid, the electrical blocks and the contacts keep rate_hz [Hz]",
        0.0,
        10000.0,
        dynamic=True,
    ),
    "joint_states_rate_hz": Param(
        50.0,
        "/model/joint_states (display only: RViz, robot_state_publisher) at about this rate: "
        "every round(rate_hz / this)-th state; 0 = none; sent only while subscribed [Hz]",
        0.0,
        10000.0,
        dynamic=True,
    ),
    "electrical_block_s": Param(
        0.05,
        "/model/electrical: one SampleBlock per quantity once the ticks' samples span at "
        "least this (whole ticks: 60 ms at 50 Hz ticks); 0 = one per tick [s]",
        0.0,
        1.0,
    ),
    "realtime": Param(
        True,
        "lock model time to the node clock (honours use_sim_time); false = "
        "as fast as possible for duration_s",
    ),
    "duration_s": Param(0.0, "model time to run, 0 = forever (realtime only) [s]", 0.0, 1e6),
    "fast_chunk_s": Param(
        0.5,
        "when not realtime: model time per step of the loop (steps "
        "run back to back for up to 50 ms of wall time per tick) [s]",
        0.001,
        10.0,
        dynamic=True,
    ),
    "max_real_time_factor": Param(
        0.0,
        "when not realtime: cap model time at this multiple of "
        "wall time (0 = as fast as the solver allows; a recorder "
        "that cannot take ~10^4 states/s needs a cap) [-]",
        0.0,
        1e6,
        dynamic=True,
    ),
    "exit_when_done": Param(True, "exit after duration_s of model time"),
    "wait_for_subscribers_s": Param(
        0.0,
        "when not realtime: wait up to this long for a "
        "subscriber of /model/state and /model/contacts before "
        "running (a recorder started at the same time) [s]",
        0.0,
        600.0,
    ),
    "seed": Param(
        0,
        "seed of the turbulence (frequencies, phases): same seed, same wind",
        0,
        2**31 - 1,
        dynamic=True,
    ),
    "turbulence_intensity": Param(
        0.0,
        "free-stream turbulence sigma_u/U on top of Eq. 8 (0 = none; docs/model.md) [-]",
        0.0,
        1.0,
        dynamic=True,
    ),
    "turbulence_length_scale": Param(
        0.2, "integral length scale L of the turbulence [m]", 1e-3, 1e3, dynamic=True
    ),
    "turbulence_spectrum": Param(
        "von_karman",
        "turbulence spectrum: von_karman or kaimal",
        choices=("von_karman", "kaimal"),
        dynamic=True,
    ),
    "turbulence_cutoff_hz": Param(
        50.0, "highest turbulence frequency resolved [Hz]", 0.1, 1e3, dynamic=True
    ),
    "wind_source": Param(
        "model",
        "model (Eq. 8) or topic (measured anemometer on wind_topic)",
        choices=("model", "topic"),
        dynamic=True,
    ),
    "wind_topic": Param("/wind", "leaf_interfaces/WindSpeed topic used when wind_source=topic"),
    "electrical": Param(
        "teng",
        "/model/electrical: teng = the predicted charge, voltage and current blocks and the "
        "gap that drives them, contact events with their charge, energy and peak current; "
        "gap = the gap blocks only (no TENG here: the rig's world, whose TENG is the virtual "
        "6517B's), contact events without those figures (NaN)",
        choices=("teng", "gap"),
    ),
    # predicted electrical output: the virtual electrometer's TENG parameters (names, defaults)
    "area_m2": Param(5e-4, "TENG contact area S [m^2]", 1e-8, 1.0),
    "sigma_c_m2": Param(1.8e-6, "tribo-charge density sigma [C/m^2]", 1e-9, 1e-2),
    "d0_m": Param(50e-6, "effective dielectric thickness d0 = sum d_i/eps_ri [m]", 1e-8, 1e-2),
    "load_ohm": Param(10e6, "load resistor the TENG drives [Ohm]", 1.0, 1e15),
    "model_dt_s": Param(20e-6, "TENG integration step [s]", 1e-7, 1e-3),
    "charge_window_s": Param(
        0.01,
        "half window of the predicted charge per contact event, "
        "Q(t+w) - Q(t-w) (the virtual electrometer's truth_window_s) [s]",
        0.001,
        1.0,
    ),
    "frame_id": Param("leaf_pair", "header.frame_id of the published messages", dynamic=True),
    "reset_grid_s": Param(
        0.0,
        "on ~/reset, restart model time at the latest multiple of this "
        "period of the clock (0 = at the call): sims reset together within "
        "one period then share t0 exactly (the virtual rig) [s]",
        0.0,
        60.0,
        dynamic=True,
    ),
}
TABLE = ParamTable("sim_node", PARAMS)


def pair_from_parameters(p: dict[str, Any]) -> PairParams:
    """PairParams from the node parameters (files + overrides); ModelError when invalid."""
    overrides = {
        "mu": float(p["mu"]),
        "kappa": float(p["kappa"]),
        "wind.speed_mps": float(p["wind_speed"]),
        "wind.gust_amplitude": float(p["gust_amplitude"]),
        "wind.gust_period_s": float(p["gust_period"]),
        "wind.psi_convention": p["psi_convention"],
        "wind.wind_from": p["wind_from"],
        "natural.psi0_deg": float(p["psi0_natural_deg"]),
        "artificial.psi0_deg": float(p["psi0_artificial_deg"]),
        "wind.turbulence_intensity": float(p["turbulence_intensity"]),
        "wind.turbulence_length_scale_m": float(p["turbulence_length_scale"]),
        "wind.turbulence_spectrum": p["turbulence_spectrum"],
        "wind.turbulence_cutoff_hz": float(p["turbulence_cutoff_hz"]),
        "wind.turbulence_seed": int(p["seed"]),
        "lamina_model": p["lamina"],
        "lamina_segments": int(p["lamina_segments"]),
    }
    if not math.isnan(p["wind_direction_deg"]):
        overrides["wind.direction_rad"] = math.radians(p["wind_direction_deg"])
    return load_pair(
        p["natural_params_file"] or None,
        p["artificial_params_file"] or None,
        overrides,
        defaults_yaml=p["model_params_file"] or None,
    )
