"""Compile the numba kernels once at set-up so that no node pays it at start.

numba stores compiled code next to the sources (``__pycache__``, ``cache=True``). On a fresh
clone the first processes otherwise compile concurrently: seven rig nodes starting together on
two cores then take tens of seconds to come up, and a tracker that starts late sees the leaves
move by more than its search window. Run by ``./leafwind setup`` after a build.
"""

from __future__ import annotations

import time

import numpy as np


def main() -> None:
    t0 = time.monotonic()
    from leaf_sim.params import load_pair
    from leaf_sim.solver import Stepper, simulate

    pair = load_pair()
    simulate(pair, 0.05)
    Stepper(pair).advance_to(0.01)

    from leaf_tracking.config import TrackerConfig, parse_marker_arg
    from leaf_tracking.tracker import warm_up

    warm_up(TrackerConfig((parse_marker_arg("natural_tip=20,20", 4.0, "dark"),)))
    from leaf_common.teng import TengCircuit, TengParams
    from leaf_electrometer.detection import EventDetector

    TengCircuit(TengParams(), 1e-5).step(np.full(16, 1e-3))
    EventDetector("current", 1e-3).warm_up()
    print(f"warm_caches: numba kernels compiled/loaded in {time.monotonic() - t0:.1f} s")


if __name__ == "__main__":
    main()
