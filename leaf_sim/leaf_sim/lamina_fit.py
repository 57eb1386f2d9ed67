"""Identification of a lamina's bending from a drop test's tracked markers (issue 16).

The leaf is released at rest from phi0 with a straight lamina (paper, Fig. 5), contact off, no
wind; the tracker follows its base (petiole apex P), centre (arc length l) and tip (arc length
L) markers in the world frame (origin the petiole joint O, x along the leaves, y up, metres).
The flexible model (leaf_sim.flex_solver, one leaf) predicts the same three points; a least-
squares fit of all six coordinates over the record gives the lamina's bending stiffness EI,
its damping ratio and, since the petiole swings with the bending lamina, the petiole's Kt and
R as well -- the drop-test calibration with the lamina's distributed inertia J_P and its
bending, which Eq. 1's fit (leaf_sim.identify.fit_drop, a rigid lamina) does not have.
Uncertainties are 1-sigma from the Jacobian at the optimum, cov = s^2 (J^T J)^-1; a value
whose relative uncertainty exceeds UNIDENTIFIABLE is reported as not identified.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from leaf_sim.errors import ModelError
from leaf_sim.flex_drop import points_at, run_drop
from leaf_sim.params import LeafParams

MARKERS = ("base", "center", "tip")
UNIDENTIFIABLE = 0.5  # relative 1-sigma above which a fitted value is not reported as found
FIT_NAMES = ("ei_nm2", "damping_ratio", "kt_nm_per_rad", "damping_nms_per_rad")


@dataclass(frozen=True)
class LaminaFit:
    values: dict  # FIT_NAMES -> fitted value (SI)
    std: dict  # FIT_NAMES -> 1-sigma
    identified: dict  # FIT_NAMES -> relative 1-sigma <= UNIDENTIFIABLE
    residual_rms_m: float
    segments: int
    n_samples: int
    success: bool
    message: str


def drop_markers(
    leaf: LeafParams,
    t_s,
    *,
    g: float = 9.806,
    segments: int = 3,
    phi_start_rad: float | None = None,
) -> np.ndarray:
    """(N, 3, 2) base, centre and tip positions [m] of the leaf's flexible drop at t_s."""
    t = np.asarray(t_s, dtype=float)
    res = run_drop(
        leaf,
        t[-1],
        np.min(np.diff(t)),
        g=g,
        segments=segments,
        phi_start_rad=phi_start_rad,
        rtol=1e-7,
    )
    pts = points_at(res.shape[:, 0], (0.0, leaf.lever_m, leaf.lamina_length_m))
    return np.stack(
        [
            np.stack([np.interp(t, res.t_s, pts[:, j, c]) for c in (0, 1)], axis=1)
            for j in range(3)
        ],
        axis=1,
    )


def _with(leaf: LeafParams, x: np.ndarray) -> LeafParams:
    lam = dict(leaf.lamina)
    lam["ei_nm2"] = float(x[0])
    lam["damping_ratio"] = float(x[1])
    return dataclasses.replace(
        leaf,
        lamina=lam,
        kt_nm_per_rad=float(x[2]),
        damping_nms_per_rad=float(x[3]),
        flexible_calibration={},  # exactly these values: no calibrated petiole over them
    )


def fit_lamina_drop(
    t_s,
    markers,
    leaf: LeafParams,
    *,
    g: float = 9.806,
    segments: int = 3,
    phi_start_rad: float | None = None,
) -> LaminaFit:
    """Fit EI, the lamina damping ratio, Kt and R to tracked markers (N, 3, 2) [m] (NaN where a
    marker was not tracked). leaf supplies geometry, mass, thetaE and the start guesses."""
    from leaf_sim.flex_calibration import calibrated
    from leaf_sim.laminate import lamina_ei

    # start from the flexible model's own petiole; the fitted Kt, R replace it (not re-applied)
    leaf = calibrated(leaf, g)
    t = np.asarray(t_s, dtype=float).reshape(-1)
    mk = np.asarray(markers, dtype=float)
    if t.size < 50 or mk.shape != (t.size, 3, 2):
        raise ModelError(
            f"lamina fit: need >= 50 samples of (base, centre, tip) x (x, y); got t {t.shape},"
            f" markers {mk.shape}"
        )
    if np.any(np.diff(t) <= 0) or t[0] < 0:
        raise ModelError("lamina fit: t_s must start at the release (>= 0) and increase")
    ok = np.isfinite(mk)
    if ok.mean() < 0.5:
        raise ModelError(f"lamina fit: only {ok.mean():.0%} of the marker coordinates are valid")
    try:
        ei0 = lamina_ei(leaf)
    except ModelError:
        ei0 = 1e-4  # no prior: the order of the artificial laminate's
    zeta0 = float(leaf.lamina.get("damping_ratio", 0.05))
    if leaf.damping_nms_per_rad is None:
        raise ModelError("lamina fit: leaf.damping_nms_per_rad must be set (effective leaf)")
    x0 = np.log([ei0, zeta0, leaf.kt_nm_per_rad, leaf.damping_nms_per_rad])

    def residual(p: np.ndarray) -> np.ndarray:
        sim = drop_markers(
            _with(leaf, np.exp(p)), t, g=g, segments=segments, phi_start_rad=phi_start_rad
        )
        return (sim - mk)[ok]

    # bounded a factor e^3 either way of the start: wild trial steps would make the chain stiff
    sol = least_squares(
        residual, x0, method="trf", bounds=(x0 - 3.0, x0 + 3.0), x_scale=0.3, diff_step=1e-3
    )
    n, k = int(ok.sum()), x0.size
    s2 = float(sol.fun @ sol.fun) / max(1, n - k)
    try:
        sd_log = np.sqrt(np.diag(np.linalg.inv(sol.jac.T @ sol.jac) * s2))
    except np.linalg.LinAlgError:
        sd_log = np.full(k, np.inf)
    val = np.exp(sol.x)
    std = val * sd_log  # d(e^p) = e^p dp
    return LaminaFit(
        values=dict(zip(FIT_NAMES, map(float, val))),
        std=dict(zip(FIT_NAMES, map(float, std))),
        identified={nm: bool(sd_log[i] <= UNIDENTIFIABLE) for i, nm in enumerate(FIT_NAMES)},
        residual_rms_m=math.sqrt(float(np.mean(sol.fun**2))),
        segments=int(segments),
        n_samples=int(t.size),
        success=bool(sol.success),
        message=str(sol.message),
    )


def read_marker_csv(path: str | Path, leaf_name: str) -> tuple[np.ndarray, np.ndarray]:
    """(t_s, (N, 3, 2) base/centre/tip [m]) of one leaf from the tracker's tracks.csv (one row
    per marker per frame: frame, t_s, marker, ..., valid, x_mm, y_mm); NaN where not valid."""
    p = Path(path)
    if not p.exists():
        raise ModelError(f"--data {path}: no such file")
    with p.open(newline="") as fh:
        reader = csv.DictReader(fh)
        need = {"t_s", "marker", "valid", "x_mm", "y_mm"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            raise ModelError(
                f"--data {path}: a tracker tracks.csv with columns {sorted(need)} is needed for"
                f" the lamina fit; found {reader.fieldnames}"
            )
        names = {f"{leaf_name}_{m}": i for i, m in enumerate(MARKERS)}
        rows: dict[float, np.ndarray] = {}
        for r in reader:
            i = names.get(r["marker"])
            if i is None:
                continue
            try:
                t = float(r["t_s"])
                xy = (float(r["x_mm"]) * 1e-3, float(r["y_mm"]) * 1e-3)
            except ValueError:
                continue
            if not math.isfinite(t):
                continue
            cell = rows.setdefault(t, np.full((3, 2), np.nan))
            if r["valid"] in ("1", "True", "true") and all(map(math.isfinite, xy)):
                cell[i] = xy
    if not rows:
        raise ModelError(f"--data {path}: no rows of markers {sorted(names)}")
    ts = np.array(sorted(rows))
    return ts, np.stack([rows[t] for t in ts])
