"""Parameters of the comparison, with their bounds (one table used by the node's descriptors, its
on-set validation and `analyze`'s command line)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from leaf_lab.compare.errors import CompareError

# name -> (low, high, description). Bounds are inclusive.
BOUNDS: dict[str, tuple[float, float, str]] = {
    "window_s": (0.5, 600.0, "length of the sliding window [s]"),
    "rate_hz": (0.05, 50.0, "rate at which metrics are published [Hz]"),
    "time_offset_s": (
        -60.0,
        60.0,
        "offset added to measurement stamps to bring them to "
        "model time (base value; 'estimate' adds the "
        "cross-correlation lag) [s]",
    ),
    "max_lag_s": (
        0.001,
        5.0,
        "largest lag searched by the cross-correlation [s]; keep below half "
        "an oscillation period, beyond that the lag is ambiguous",
    ),
    "settle_s": (
        0.0,
        10.0,
        "a window ends this long before the newest sample of the slower "
        "stream, so that late messages are in it [s]",
    ),
    "event_tolerance_s": (
        0.0005,
        1.0,
        "largest time difference of a matched model/measured "
        "onset (or release) pair, after each source's median "
        "delay is removed [s]",
    ),
    "episode_gap_m": (
        0.0,
        0.05,
        "gap at or below which a gap-based contact episode (tracked, "
        "or the model's gap when it sends no events) has begun; it "
        "ends once the gap exceeds episode_gap_m + hysteresis_m, dated "
        "at the episode_gap_m crossing [m]",
    ),
    "offset_search_s": (
        0.0,
        5.0,
        "range of the first matching that estimates each measured "
        "source's median onset and release delay (0 = no delay "
        "estimate) [s]",
    ),
    "merge_gap_s": (
        0.0,
        1.0,
        "a release followed by a re-contact within this time is a "
        "bounce of one contact episode (all sources, leaf_common."
        "contacts) [s]",
    ),
    "charge_window_s": (
        0.0,
        1.0,
        "half window w of the predicted charge per contact: the "
        "electrometer detector's window_s; 0 = the detector's default "
        "for electrical_quantity (charge: leaf_electrometer.detection."
        "DEFAULT_WINDOW_S; current/voltage: each contact's own extent) [s]",
    ),
    "teng_area_m2": (1e-8, 1.0, "TENG contact area S of the predicted charge [m^2]"),
    "teng_sigma_c_m2": (1e-9, 1e-2, "TENG tribo-charge density sigma of the prediction [C/m^2]"),
    "teng_d0_m": (1e-8, 1e-2, "TENG effective dielectric thickness d0 of the prediction [m]"),
    "load_ohm": (
        1.0,
        1e15,
        "load of the predicted energy and power (the electrometer events' "
        "load_ohm is used when they state one) [Ohm]",
    ),
    "contact_gap_m": (0.0, 0.05, "gap at or below which the leaves count as in contact [m]"),
    "hysteresis_m": (0.0, 0.05, "gap above contact_gap_m needed to count as apart again [m]"),
    "flip_angle_rad": (
        0.0,
        math.pi,
        "artificial-leaf angle phi beyond which it has flipped [rad]",
    ),
    "freq_min_hz": (
        0.01,
        100.0,
        "lowest frequency of the dominant-frequency search [Hz]; "
        "above the 0.5 Hz gust of Eq. 8 so that the leaf's own "
        "oscillation is found, not the forcing",
    ),
    "freq_max_hz": (0.1, 500.0, "highest frequency of the dominant-frequency search [Hz]"),
    "resample_hz": (10.0, 5000.0, "uniform grid on which model and measurement are compared [Hz]"),
    "lever_natural_m": (0.001, 0.5, "natural leaf P->C distance l, to get the measured phi [m]"),
    "lever_artificial_m": (0.001, 0.5, "artificial leaf P->C distance l, for measured phi [m]"),
    "gap_ref_m": (
        0.001,
        1.0,
        "r_ref of the model's gap (gamma_A - gamma_N) * r_ref: |O C_A| "
        "of the unloaded artificial leaf, lP_A + l_A [m]",
    ),
    "score_angle_scale_rad": (1e-4, 3.0, "angle RMS error at which its score term is 0.5 [rad]"),
    "score_yc_scale_m": (1e-6, 0.5, "y_c RMS error at which its score term is 0.5 [m]"),
    "score_freq_rel": (1e-3, 10.0, "relative frequency error at which its term is 0.5 [-]"),
    "score_rate_scale_hz": (1e-3, 100.0, "impact-rate difference at which its term is 0.5 [Hz]"),
    "score_charge_rel": (
        1e-3,
        10.0,
        "relative charge-per-contact error at which its term is 0.5 [-]",
    ),
}
CHOICES: dict[str, tuple[str, ...]] = {
    "offset_mode": ("fixed", "estimate"),
    "match_source": ("auto", "electrical", "tracked"),
    "gap_source": ("pose", "separation"),
    "charge_estimator": ("detector", "step"),
}
DESCRIPTIONS: dict[str, str] = {
    "charge_estimator": "predicted charge per contact from the TENG's Q(t): detector = the "
    "electrometer detector's estimator for electrical_quantity (voltage, "
    "current: integral over +-w minus the side baseline; charge: the "
    "step), step = Q(onset - w) - Q(onset + w)",
    "offset_mode": "fixed: use time_offset_s; estimate: add the per-window cross-correlation lag",
    "match_source": "measured impacts matched against the model's: electrical events, tracked "
    "separation, or auto (electrical once any electrical event arrived)",
    "gap_source": "measured gap compared with the model's: pose = the model's own definition "
    "(gamma_A - gamma_N) * gap_ref_m from the tracked chord angles; separation = "
    "the tracker's tip-to-lamina distance (a different quantity)",
}


@dataclass(frozen=True)
class CompareConfig:
    window_s: float = 4.0
    rate_hz: float = 2.0
    time_offset_s: float = 0.0
    offset_mode: str = "fixed"
    max_lag_s: float = 0.1
    settle_s: float = 0.2
    event_tolerance_s: float = 0.02
    episode_gap_m: float = 0.2e-3
    offset_search_s: float = 0.06  # below half the period of the 5-7 Hz lamina flapping
    merge_gap_s: float = 0.03  # leaf_common.contacts.MERGE_GAP_S
    charge_window_s: float = 0.0  # 0: leaf_electrometer.detection.DEFAULT_WINDOW_S
    charge_estimator: str = "detector"
    # the TENG of the prediction: leaf_common.teng.TengParams defaults (= the virtual 6517B's)
    teng_area_m2: float = 5e-4
    teng_sigma_c_m2: float = 1.8e-6
    teng_d0_m: float = 50e-6
    load_ohm: float = 10e6
    contact_gap_m: float = 1.0e-3
    hysteresis_m: float = 0.5e-3
    flip_angle_rad: float = math.radians(55.0)  # leaf_sim.outcome.DEFAULT_FLIP_ANGLE_RAD
    match_source: str = "auto"
    freq_min_hz: float = 1.0
    freq_max_hz: float = 40.0
    resample_hz: float = 500.0
    lever_natural_m: float = 0.065
    lever_artificial_m: float = 0.050
    gap_source: str = "pose"
    gap_ref_m: float = 0.060  # leaf_sim: artificial lP 10 mm + l 50 mm
    score_angle_scale_rad: float = 0.05
    score_yc_scale_m: float = 0.002
    score_freq_rel: float = 0.1
    score_rate_scale_hz: float = 1.0
    score_charge_rel: float = 0.1

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        for name, (lo, hi, _) in BOUNDS.items():
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise CompareError(f"{name}={v!r} is outside {lo}..{hi}")
        for name, allowed in CHOICES.items():
            v = getattr(self, name)
            if v not in allowed:
                raise CompareError(f"{name}={v!r} is not one of {', '.join(allowed)}")
        if self.freq_min_hz >= self.freq_max_hz:
            raise CompareError(
                f"freq_min_hz={self.freq_min_hz} must be below freq_max_hz={self.freq_max_hz}"
            )

    def replace(self, **changes: object) -> CompareConfig:
        """A validated copy with some fields changed (raises CompareError naming the field)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise CompareError(f"unknown comparison parameter(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)


def field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(CompareConfig)]
