"""The samples a comparison works on: model state, tracked leaves, events, electrical samples.

Rows are plain floats in SI units; invalid measurements are NaN. `leaf_lab.compare.ingest` fills
this from messages, tests fill it from synthetic series directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from leaf_lab.compare.series import Series

LEAF_COLUMNS = ("theta_n", "theta_a", "yc_n", "yc_a")


@dataclass
class CompareData:
    # model: lamina angles theta_E, centre heights y_c, gap, artificial phi (model time stamps)
    model: Series = field(default_factory=lambda: Series(LEAF_COLUMNS + ("gap", "phi_a")))
    # measured: tracked lamina angles, y_c, the gap compared with the model's (see
    # CompareConfig.gap_source), artificial phi derived from the pose, the tracker's separation
    measured: Series = field(default_factory=lambda: Series(LEAF_COLUMNS + ("sep", "phi_a",
                                                                            "sep_raw")))
    model_impacts: Series = field(default_factory=lambda: Series(("index",)))
    electrical_impacts: Series = field(default_factory=lambda: Series(("peak",)))
    voltage: Series = field(default_factory=lambda: Series(("v",)))
    model_event_messages: int = 0  # 0: derive model impacts from the model gap instead
    electrical_event_messages: int = 0
