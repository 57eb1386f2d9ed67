"""The sim node's parameters, declared once: default, description, range, read-only flag.

Kept apart from the node so the sweep/drop-test CLIs and the tests share the same ranges.
Plain Python except `declare_all`, which takes the node (rclpy types are imported there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from leaf_sim.params import PairParams, load_pair


@dataclass(frozen=True)
class Spec:
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    restart: bool = False  # read-only while running
    nan_ok: bool = False

    def check(self, value: Any) -> str:
        """'' when fine, else the reason (which value, what is allowed)."""
        if self.choices and value not in self.choices:
            return f'{value!r} is not one of {", ".join(self.choices)}'
        if self.lo is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            if math.isnan(value):
                return '' if self.nan_ok else f'{value!r} is not a number'
            if not self.lo <= value <= self.hi:
                return f'{value!r} is outside {self.lo}..{self.hi}'
        return ''


PARAMS: dict[str, Spec] = {
    'natural_params_file': Spec('', 'YAML of the natural leaf (empty: packaged N. oleander)',
                                restart=True),
    'artificial_params_file': Spec('', 'YAML of the artificial leaf (empty: packaged prototype)',
                                   restart=True),
    'model_params_file': Spec('', 'YAML of aero/wind/contact/solver defaults (empty: packaged)',
                              restart=True),
    'mu': Spec(1.0, 'mass factor of the artificial leaf, mu*m_A (Eq. 7) [-]', 0.05, 5.0),
    'kappa': Spec(1.0, 'stiffness factor of the artificial petiole, kappa*Kt_A (Eq. 7) [-]',
                  0.05, 5.0),
    'wind_speed': Spec(6.0, 'mean wind speed U [m/s]', 0.0, 30.0),
    'gust_amplitude': Spec(0.2, 'relative gust a in U(1 + a sin(2 pi t/T_U)) (Eq. 8) [-]',
                           0.0, 1.0),
    'gust_period': Spec(2.0, 'gust period T_U (Eq. 8) [s]', 0.05, 120.0),
    'wind_direction_deg': Spec(math.nan, 'direction of travel of the air in the side view, '
                               '0 = +x [deg]; NaN = per leaf from psi0 (fixed convention only)',
                               -180.0, 180.0, nan_ok=True),
    'psi0_natural_deg': Spec(6.0, 'initial angle between natural leaf and flow [deg]',
                             -90.0, 90.0, restart=True),
    'psi0_artificial_deg': Spec(12.0, 'initial angle between artificial leaf and flow [deg]',
                                -90.0, 90.0, restart=True),
    'psi_convention': Spec('leaf_frame', 'Eq. S5 reading: leaf_frame or fixed (docs/model.md)',
                           choices=('leaf_frame', 'fixed'), restart=True),
    'wind_from': Spec('tip', 'side the wind arrives from: tip or stem',
                      choices=('tip', 'stem'), restart=True),
    'rate_hz': Spec(500.0, 'published states per second of model time [Hz]', 1.0, 10000.0),
    'realtime': Spec(True, 'lock model time to the node clock (honours use_sim_time); false = '
                     'as fast as possible for duration_s', restart=True),
    'duration_s': Spec(0.0, 'model time to run, 0 = forever (realtime only) [s]', 0.0, 1e6,
                       restart=True),
    'fast_chunk_s': Spec(0.05, 'model time per loop tick when not realtime [s]', 0.001, 10.0),
    'exit_when_done': Spec(True, 'exit after duration_s of model time', restart=True),
    'wait_for_subscribers_s': Spec(0.0, 'when not realtime: wait up to this long for a '
                                   'subscriber of /model/state and /model/contacts before '
                                   'running (a recorder started at the same time) [s]',
                                   0.0, 600.0, restart=True),
    'seed': Spec(0, 'random seed of the turbulence', 0, 2**31 - 1, restart=True),
    'turbulence_intensity': Spec(0.0, 'seeded free-stream turbulence, std/U [-]', 0.0, 1.0,
                                 restart=True),
    'wind_source': Spec('model', 'model (Eq. 8) or topic (measured anemometer on wind_topic)',
                        choices=('model', 'topic')),
    'wind_topic': Spec('/wind', 'leaf_interfaces/WindSpeed topic used when wind_source=topic',
                       restart=True),
    'frame_id': Spec('leaf_pair', 'header.frame_id of the published messages'),
    'reset_grid_s': Spec(0.0, 'on ~/reset, restart model time at the latest multiple of this '
                         'period of the clock (0 = at the call): sims reset together within '
                         'one period then share t0 exactly (the virtual rig) [s]', 0.0, 60.0),
}


def declare_all(node, specs: dict[str, Spec]) -> None:
    """Declare every parameter with a descriptor (description, range, read-only)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    for name, spec in specs.items():
        desc = ParameterDescriptor(description=spec.description)
        if spec.choices:
            desc.additional_constraints = 'one of: ' + ', '.join(spec.choices)
        if spec.lo is not None and not spec.nan_ok:
            if isinstance(spec.default, bool):
                pass
            elif isinstance(spec.default, int):
                desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                                   step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                                to_value=float(spec.hi))]
        elif spec.nan_ok:
            desc.additional_constraints = f'{spec.lo}..{spec.hi} or NaN'
        node.declare_parameter(name, spec.default, desc)
        reason = spec.check(node.get_parameter(name).value)
        if reason:
            from leaf_sim.errors import ModelError
            raise ModelError(f'parameter {name}: {reason}')


def pair_from_parameters(p: dict[str, Any]) -> PairParams:
    """PairParams from the node parameters (files + overrides); ModelError when invalid."""
    overrides = {
        'mu': float(p['mu']),
        'kappa': float(p['kappa']),
        'wind.speed_mps': float(p['wind_speed']),
        'wind.gust_amplitude': float(p['gust_amplitude']),
        'wind.gust_period_s': float(p['gust_period']),
        'wind.psi_convention': p['psi_convention'],
        'wind.wind_from': p['wind_from'],
        'natural.psi0_deg': float(p['psi0_natural_deg']),
        'artificial.psi0_deg': float(p['psi0_artificial_deg']),
    }
    if not math.isnan(p['wind_direction_deg']):
        overrides['wind.direction_rad'] = math.radians(p['wind_direction_deg'])
    return load_pair(p['natural_params_file'] or None, p['artificial_params_file'] or None,
                     overrides, defaults_yaml=p['model_params_file'] or None)
