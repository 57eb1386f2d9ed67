"""Core samples/events of leaf_sim.live -> ROS messages.

The node side of leaf_sim (like leaf_tracking.ros_convert): it imports the message types so that
the core modules do not have to; times are integer nanoseconds, no rclpy.
"""

from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from sensor_msgs.msg import JointState

from leaf_common.cdr_template import CdrTemplate as _Template
from leaf_interfaces.msg import ContactEvent, HybridState, LeafState, SampleBlock
from leaf_sim.live import Sample
from leaf_sim.params import PairParams
from leaf_sim.solver import ContactEventData

JOINTS = ["natural_leaf", "artificial_leaf"]


def stamp(t0_ns: int, t_model_s: float) -> TimeMsg:
    """The stamp of model time t_model_s after the node's start t0_ns (ROS time, ns)."""
    sec, nanosec = divmod(t0_ns + int(round(t_model_s * 1e9)), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nanosec)


def _leaf(s: Sample, i: int) -> LeafState:
    fn, psi = s.normal_force_n[i], s.psi[i]
    # Ortiz et al. 2015: the force is normal to the plate, CD = CN sin psi, CL = CN cos psi.
    return LeafState(
        phi_rad=s.phi[i],
        phi_dot_rad_s=s.phi_dot[i],
        theta_e_rad=s.theta_e[i],
        gamma_rad=s.gamma[i],
        y_c_m=s.y_c[i],
        psi_rad=psi,
        drag_n=abs(fn) * math.sin(abs(psi)),
        lift_n=fn * math.cos(psi),
        torque_aero_nm=s.wind_moment_nm[i],
        lamina_x_m=[] if s.lamina_shape is None else s.lamina_shape[i, :, 0].tolist(),
        lamina_y_m=[] if s.lamina_shape is None else s.lamina_shape[i, :, 1].tolist(),
    )


def state_msgs(
    s: Sample, t0_ns: int, frame: str, pair: PairParams, p: dict
) -> tuple[JointState, HybridState]:
    st = stamp(t0_ns, s.t_s)
    js = JointState(name=JOINTS, position=list(s.phi), velocity=list(s.phi_dot))
    js.header.stamp, js.header.frame_id = st, frame
    hs = HybridState(
        t_model_s=s.t_s,
        natural=_leaf(s, 0),
        artificial=_leaf(s, 1),
        gap_m=s.gap_m,
        penetration_rad=s.penetration_rad,
        contact_force_n=s.contact_force_n,
        in_contact=s.penetration_rad > 0.0,
        wind_speed_mps=s.wind_speed_mps,
        wind_direction_rad=(
            math.nan if pair.wind.direction_rad is None else pair.wind.direction_rad
        ),
        mu=pair.mu,
        kappa=pair.kappa,
        lamina_gap_min_m=s.lamina_gap_min_m,
        lamina_gap_mean_m=s.lamina_gap_mean_m,
        laminae_in_contact=s.laminae_in_contact,
        petioles_in_contact=s.petioles_in_contact,
        valid=s.valid,
        invalid_reason=s.invalid_reason,
    )
    hs.header.stamp, hs.header.frame_id = st, frame
    return js, hs


def event_msg(
    ev: ContactEventData,
    t0_ns: int,
    frame: str,
    index: int,
    figures=None,
    load_ohm: float = math.nan,
) -> ContactEvent:
    """figures: leaf_sim.electrical.EventFigures (predicted charge, energy, peak current), or
    None (NaN)."""
    nan = math.nan
    kind = ContactEvent.IMPACT if ev.kind == "impact" else ContactEvent.SEPARATION
    charge, energy, peak = (
        (nan, nan, nan)
        if figures is None
        else (figures.charge_c, figures.energy_j, figures.peak_current_a)
    )
    msg = ContactEvent(
        kind=kind,
        source=ContactEvent.SOURCE_MODEL,
        index=index,
        relative_velocity_rad_s=ev.rel_velocity_rad_s,
        relative_velocity_mps=ev.rel_velocity_mps,
        charge_c=charge,
        peak_value=peak,
        peak_unit="A" if figures is not None else "",
        energy_j=energy,
        load_ohm=load_ohm if figures is not None else nan,
        valid=ev.valid,
        location=LOCATIONS.get(getattr(ev, "location", "unknown"), ContactEvent.LOCATION_UNKNOWN),
        position_along_m=float(getattr(ev, "position_along_m", nan)),
    )
    msg.header.stamp, msg.header.frame_id = stamp(t0_ns, ev.t_s), frame
    return msg


# the flexible model's event locations (leaf_sim.flex_live.LocatedEvent.location)
LOCATIONS = {
    "petiole": ContactEvent.LOCATION_PETIOLE,
    "lamina": ContactEvent.LOCATION_LAMINA,
    "tip": ContactEvent.LOCATION_TIP,
}


ELECTRICAL = (
    ("charge", "C", "charge_c"),
    ("voltage", "V", "voltage_v"),
    ("current", "A", "current_a"),
)


def float64_values(values) -> array.array:
    """A float64[] field's value as the array.array the message stores: a numpy array given
    as such is checked and converted element by element (~80 us of a 30-sample block)."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype="=f8").tobytes())
    return out


def sample_blocks(
    block, t0_ns: int, frame: str, first_index: int, period_s: float, source: str = "model:teng"
) -> list[SampleBlock]:
    """leaf_sim.electrical.Block -> one SampleBlock per quantity (charge, voltage, current)."""
    out = []
    for quantity, unit, attr in ELECTRICAL:
        msg = SampleBlock(
            source=source,
            quantity=quantity,
            unit=unit,
            sample_period_s=float(period_s),
            first_index=int(first_index),
            values=float64_values(getattr(block, attr)),
        )
        msg.header.stamp, msg.header.frame_id = stamp(t0_ns, float(block.t_s[0])), frame
        out.append(msg)
    return out


# -- many states at once: CDR bytes by filling a template ----------------------------------------

LEAF_FIELDS = (
    "phi_rad",
    "phi_dot_rad_s",
    "theta_e_rad",
    "gamma_rad",
    "y_c_m",
    "psi_rad",
    "drag_n",
    "lift_n",
    "torque_aero_nm",
)
HS_FLOATS = (
    "t_model_s",
    *(f"natural.{f}" for f in LEAF_FIELDS),
    *(f"artificial.{f}" for f in LEAF_FIELDS),
    "gap_m",
    "penetration_rad",
    "contact_force_n",
    "wind_speed_mps",
    "wind_direction_rad",
    "mu",
    "kappa",
    "lamina_gap_min_m",
    "lamina_gap_mean_m",
)
HS_BOOLS = ("in_contact", "laminae_in_contact", "petioles_in_contact", "valid")
JS_FLOATS = ("position.0", "position.1", "velocity.0", "velocity.1")


def shape_paths(n_points: int) -> tuple[str, ...]:
    """The flexible laminae's shape fields (after HS_FLOATS), n_points per lamina."""
    return tuple(
        f"{leaf}.lamina_{axis}_m.{k}"
        for leaf in ("natural", "artificial")
        for axis in ("x", "y")
        for k in range(n_points)
    )


class StateSerializer:
    """HybridState and JointState of a batch of LiveSim.due_columns() rows as serialised bytes
    for Publisher.publish(bytes): ~1 us a message instead of ~50 us to build and convert a
    message object (the offline node publishes 10^4-10^5 states per second of wall time).

    serialize is rclpy.serialization.serialize_message (passed in: no rclpy here). The byte
    layout comes from it, a template with a distinct sentinel per field, so it follows the
    message definitions; deserialising gives what state_msgs() builds (tests/ros/leaf_sim).
    """

    def __init__(self, serialize) -> None:
        self._serialize = serialize
        self._hs: dict[tuple[str, str], _Template] = {}
        self._js: dict[str, _Template] = {}

    def _templates(
        self, frame: str, reason: str, n_points: int = 0
    ) -> tuple[_Template, _Template]:
        key = (frame, reason, n_points)
        if key not in self._hs:
            if len(self._hs) > 8:
                self._hs.clear()
            msg = HybridState()
            msg.header.frame_id, msg.invalid_reason = frame, reason
            for leaf in (msg.natural, msg.artificial):  # fixed length: the template's layout
                leaf.lamina_x_m = [0.0] * n_points
                leaf.lamina_y_m = [0.0] * n_points
            floats = HS_FLOATS + shape_paths(n_points)
            self._hs[key] = _Template(self._serialize, msg, floats, HS_BOOLS)
        if frame not in self._js:
            js = JointState(name=JOINTS, position=[0.0, 0.0], velocity=[0.0, 0.0])
            js.header.frame_id = frame
            self._js[frame] = _Template(self._serialize, js, JS_FLOATS, ())
        return self._hs[key], self._js[frame]

    def serialize(
        self,
        cols: dict,
        t0_ns: int,
        frame: str,
        pair: PairParams,
        js_rows=None,
        hs_rows=None,
    ) -> tuple[list[bytes], list[bytes]]:
        """(JointState bytes, HybridState bytes): a HybridState per row of hs_rows, a
        JointState per row of js_rows (row indices into cols, increasing; None = every row)."""
        n = cols["t_s"].size
        stamps = t0_ns + np.rint(cols["t_s"] * 1e9).astype(np.int64)
        valid = np.asarray(cols["valid"], dtype=bool)
        direction = math.nan if pair.wind.direction_rad is None else pair.wind.direction_rad
        fn, psi = cols["normal_force_n"], cols["psi"]
        # one (N, HS_FLOATS) array filled by slices (was five column_stacks and a tile: their
        # per-call cost, not the rows, was most of a 10-state tick)
        floats = np.empty((n, len(HS_FLOATS)))
        floats[:, 0] = cols["t_s"]
        leaf = np.empty((n, 2, 9))  # natural's 9 LEAF_FIELDS, then artificial's
        for j, key in enumerate(("phi", "phi_dot", "theta_e", "gamma", "y_c")):
            leaf[:, :, j] = cols[key]
        leaf[:, :, 5] = psi
        # Ortiz et al. 2015: the force is normal to the plate, CD = CN sin psi, CL = CN cos psi.
        leaf[:, :, 6] = np.abs(fn) * np.sin(np.abs(psi))
        leaf[:, :, 7] = fn * np.cos(psi)
        leaf[:, :, 8] = cols["wind_moment_nm"]
        floats[:, 1:19] = leaf.reshape(n, 18)
        for j, key in enumerate(("gap_m", "penetration_rad", "contact_force_n", "wind_speed_mps")):
            floats[:, 19 + j] = cols[key]
        floats[:, 23:26] = (direction, pair.mu, pair.kappa)
        floats[:, 26] = cols["lamina_gap_min_m"]
        floats[:, 27] = cols["lamina_gap_mean_m"]
        shape = cols.get("lamina_shape")  # flexible: (N, 2, points, 2), in shape_paths order
        n_points = 0 if shape is None else shape.shape[2]
        if n_points:
            floats = np.column_stack([floats, shape.transpose(0, 1, 3, 2).reshape(n, -1)])
        bools = np.empty((n, 4), dtype=np.uint8)
        bools[:, 0] = cols["penetration_rad"] > 0.0
        bools[:, 1] = cols["laminae_in_contact"]
        bools[:, 2] = cols["petioles_in_contact"]
        bools[:, 3] = valid
        if hs_rows is not None:  # state_rate_hz below rate_hz (leaf_sim.state_rate)
            sel = np.asarray(hs_rows, dtype=np.int64)
            hs_stamps, floats, bools, valid = stamps[sel], floats[sel], bools[sel], valid[sel]
        else:
            hs_stamps = stamps
        n_hs = hs_stamps.size
        out_hs: list[bytes] = []
        # the rows before the run left its validity (a prefix) have no reason, the rest the
        # sticky one
        k = int(np.argmin(valid)) if not valid.all() else n_hs
        reason = str(cols.get("invalid_reason", ""))
        for sl, why in ((slice(0, k), ""), (slice(k, n_hs), reason)):
            if sl.start == sl.stop:
                continue
            hs_t, _ = self._templates(frame, why, n_points)
            out_hs += hs_t.fill(hs_stamps[sl], floats[sl], bools[sl])
        rows = slice(None) if js_rows is None else np.asarray(js_rows, dtype=np.int64)
        js_stamps = stamps[rows]
        if not js_stamps.size:
            return [], out_hs
        js_floats = np.column_stack([cols["phi"][rows], cols["phi_dot"][rows]])
        _, js_t = self._templates(frame, "", n_points)
        return js_t.fill(js_stamps, js_floats, np.zeros((js_stamps.size, 0), np.uint8)), out_hs
