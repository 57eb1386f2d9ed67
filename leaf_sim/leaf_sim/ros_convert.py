"""Core samples/events of leaf_sim.live -> ROS messages.

The node side of leaf_sim (like leaf_tracking.ros_convert): it imports the message types so that
the core modules do not have to; times are integer nanoseconds, no rclpy.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time as TimeMsg
from sensor_msgs.msg import JointState

from leaf_interfaces.msg import ContactEvent, HybridState, LeafState
from leaf_sim.live import Sample
from leaf_sim.params import PairParams
from leaf_sim.solver import ContactEventData

JOINTS = ['natural_leaf', 'artificial_leaf']


def stamp(t0_ns: int, t_model_s: float) -> TimeMsg:
    """The stamp of model time t_model_s after the node's start t0_ns (ROS time, ns)."""
    sec, nanosec = divmod(t0_ns + int(round(t_model_s * 1e9)), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nanosec)


def _leaf(s: Sample, i: int) -> LeafState:
    fn, psi = s.normal_force_n[i], s.psi[i]
    # Ortiz et al. 2015: the force is normal to the plate, CD = CN sin psi, CL = CN cos psi.
    return LeafState(phi_rad=s.phi[i], phi_dot_rad_s=s.phi_dot[i], theta_e_rad=s.theta_e[i],
                     gamma_rad=s.gamma[i], y_c_m=s.y_c[i], psi_rad=psi,
                     drag_n=abs(fn) * math.sin(abs(psi)), lift_n=fn * math.cos(psi),
                     torque_aero_nm=s.wind_moment_nm[i])


def state_msgs(s: Sample, t0_ns: int, frame: str, pair: PairParams,
               p: dict) -> tuple[JointState, HybridState]:
    st = stamp(t0_ns, s.t_s)
    js = JointState(name=JOINTS, position=list(s.phi), velocity=list(s.phi_dot))
    js.header.stamp, js.header.frame_id = st, frame
    hs = HybridState(t_model_s=s.t_s, natural=_leaf(s, 0), artificial=_leaf(s, 1),
                     gap_m=s.gap_m, penetration_rad=s.penetration_rad,
                     contact_force_n=s.contact_force_n, in_contact=s.penetration_rad > 0.0,
                     wind_speed_mps=s.wind_speed_mps,
                     wind_direction_rad=(math.nan if pair.wind.direction_rad is None
                                         else pair.wind.direction_rad),
                     mu=pair.mu, kappa=pair.kappa,
                     lamina_gap_min_m=s.lamina_gap_min_m, lamina_gap_mean_m=s.lamina_gap_mean_m,
                     laminae_in_contact=s.laminae_in_contact,
                     petioles_in_contact=s.petioles_in_contact, valid=s.valid,
                     invalid_reason=s.invalid_reason)
    hs.header.stamp, hs.header.frame_id = st, frame
    return js, hs


def event_msg(ev: ContactEventData, t0_ns: int, frame: str, index: int) -> ContactEvent:
    nan = math.nan
    kind = ContactEvent.IMPACT if ev.kind == 'impact' else ContactEvent.SEPARATION
    msg = ContactEvent(kind=kind,
                       source=ContactEvent.SOURCE_MODEL, index=index,
                       relative_velocity_rad_s=ev.rel_velocity_rad_s,
                       relative_velocity_mps=ev.rel_velocity_mps, charge_c=nan, peak_value=nan,
                       peak_unit='', energy_j=nan, load_ohm=nan, valid=ev.valid)
    msg.header.stamp, msg.header.frame_id = stamp(t0_ns, ev.t_s), frame
    return msg
