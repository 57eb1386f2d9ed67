"""Marker configuration: which markers, where they start, what they look like, the calibration
and the tracking tolerances. Loaded from YAML (see docs/tracking.md) or built from
`NAME=X,Y` strings of the command line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from .calibration import Calibration
from .errors import TrackingError

POLARITIES = ("dark", "bright")
LEAVES = ("natural", "artificial")
PARTS = ("base", "center", "tip")
DEFAULT_MARKERS = tuple(f"{leaf}_{part}" for leaf in LEAVES for part in ("tip", "center", "base"))
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class MarkerSpec:
    name: str
    x_px: float
    y_px: float
    radius_px: float = 4.0
    polarity: str = "dark"

    def __post_init__(self) -> None:
        if not _NAME.match(self.name):
            raise TrackingError(
                f"marker name {self.name!r}: use letters, digits and _ (e.g. natural_tip)"
            )
        if not (math.isfinite(self.x_px) and math.isfinite(self.y_px)):
            raise TrackingError(
                f"marker {self.name}: position ({self.x_px}, {self.y_px}) must be finite"
            )
        if not 1.0 <= self.radius_px <= 50.0:
            raise TrackingError(
                f"marker {self.name}: radius_px={self.radius_px} is outside 1..50 px"
            )
        if self.polarity not in POLARITIES:
            raise TrackingError(
                f"marker {self.name}: polarity={self.polarity!r}; allowed are {POLARITIES}"
            )


@dataclass(frozen=True)
class TrackingParams:
    """Tolerances of the tracker (px unless said otherwise); None = derived from the radius."""

    search_px: float | None = None  # half-size of the search box around the prediction
    init_search_px: float = 15.0  # how far from the configured start a marker may be
    max_search_px: float = 80.0  # cap of the growing search box of a lost marker
    threshold_frac: float = 0.3  # centroid threshold, fraction of the local contrast
    min_contrast: float = 0.4  # valid if contrast >= this x the marker's reference
    recover_contrast: float = 0.6  # a lost marker must show this much to be recovered
    min_snr: float = 1.5  # contrast / pixel noise needed (first frame, recovery)
    reacquire_after: int = 20  # frames lost before full-frame detection is tried
    reacquire_every: int = 5  # ... and then every this many frames
    reacquire_gap: int = 20  # a gap of more frames re-assigns every marker jointly

    def __post_init__(self) -> None:
        bounds = {
            "init_search_px": (1, 500),
            "max_search_px": (2, 2000),
            "threshold_frac": (0.05, 0.9),
            "min_contrast": (0.05, 1.0),
            "recover_contrast": (0.05, 1.0),
            "min_snr": (0.5, 100.0),
            "reacquire_after": (1, 100000),
            "reacquire_every": (1, 100000),
            "reacquire_gap": (1, 100000),
        }
        for name, (lo, hi) in bounds.items():
            v = getattr(self, name)
            if not (isinstance(v, int | float) and lo <= v <= hi):
                raise TrackingError(f"tracking {name}={v!r} is outside {lo}..{hi}")
        if self.search_px is not None and not 1.0 <= self.search_px <= 500.0:
            raise TrackingError(f"tracking search_px={self.search_px} is outside 1..500 px")


@dataclass(frozen=True)
class TrackerConfig:
    markers: tuple[MarkerSpec, ...]
    calibration: Calibration = field(default_factory=Calibration)
    params: TrackingParams = field(default_factory=TrackingParams)
    fps: float | None = None

    def __post_init__(self) -> None:
        if not self.markers:
            raise TrackingError("no markers configured: give at least one (e.g. natural_tip)")
        names = [m.name for m in self.markers]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise TrackingError(f"marker names configured twice: {dup}")
        if self.fps is not None and not (math.isfinite(self.fps) and 0 < self.fps <= 1e6):
            raise TrackingError(f"fps={self.fps}: must be in (0, 1e6] frames per second")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.markers)


def _num(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise TrackingError(f"{where}={v!r}: expected a number")
    return float(v)


def _point(where: str, v: Any) -> tuple[float, float]:
    if isinstance(v, dict):
        v = [v.get("x"), v.get("y")]
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise TrackingError(f"{where}={v!r}: expected [x, y] in px")
    return _num(f"{where}[0]", v[0]), _num(f"{where}[1]", v[1])


def parse_calibration(d: dict[str, Any] | None) -> Calibration:
    """`calibration:` section: mm_per_px or stick {p1, p2, length_mm}; origin_px;
    axis_angle_deg."""
    if not d:
        return Calibration()
    if not isinstance(d, dict):
        raise TrackingError(f"calibration={d!r}: expected a mapping")
    unknown = set(d) - {"mm_per_px", "stick", "origin_px", "axis_angle_deg"}
    if unknown:
        raise TrackingError(
            f"calibration: unknown keys {sorted(unknown)}; allowed are "
            "mm_per_px, stick, origin_px, axis_angle_deg"
        )
    origin = _point("calibration.origin_px", d["origin_px"]) if "origin_px" in d else None
    angle = math.radians(_num("calibration.axis_angle_deg", d.get("axis_angle_deg", 0.0)))
    if "mm_per_px" in d and "stick" in d:
        raise TrackingError("calibration: give either mm_per_px or stick, not both")
    if "stick" in d:
        s = d["stick"]
        if not isinstance(s, dict) or set(s) != {"p1", "p2", "length_mm"}:
            raise TrackingError(
                f"calibration.stick={s!r}: expected {{p1: [x, y], p2: [x, y], length_mm: L}}"
            )
        return Calibration.from_stick(
            _point("calibration.stick.p1", s["p1"]),
            _point("calibration.stick.p2", s["p2"]),
            _num("calibration.stick.length_mm", s["length_mm"]),
            origin,
            angle,
        )
    scale = _num("calibration.mm_per_px", d["mm_per_px"]) if "mm_per_px" in d else None
    return Calibration(scale, origin, angle)


def config_from_dict(d: dict[str, Any], source: str = "config") -> TrackerConfig:
    """Build a TrackerConfig from the YAML structure (see docs/tracking.md)."""
    if not isinstance(d, dict):
        raise TrackingError(
            f"{source}: expected a mapping at the top level, got {type(d).__name__}"
        )
    unknown = set(d) - {"fps", "defaults", "markers", "calibration", "tracking"}
    if unknown:
        raise TrackingError(
            f"{source}: unknown keys {sorted(unknown)}; allowed are fps, "
            "defaults, markers, calibration, tracking"
        )
    defaults = d.get("defaults") or {}
    if not isinstance(defaults, dict) or set(defaults) - {"radius_px", "polarity"}:
        raise TrackingError(f"{source}: defaults={defaults!r}; allowed keys radius_px, polarity")
    raw = d.get("markers")
    if not isinstance(raw, dict) or not raw:
        raise TrackingError(f"{source}: 'markers' must map names to {{x, y}} or [x, y]")
    markers = []
    for name, spec in raw.items():
        opts = dict(defaults)
        if isinstance(spec, dict):
            extra = set(spec) - {"x", "y", "radius_px", "polarity"}
            if extra:
                raise TrackingError(
                    f"{source}: marker {name}: unknown keys {sorted(extra)}; "
                    "allowed are x, y, radius_px, polarity"
                )
            opts.update({k: spec[k] for k in ("radius_px", "polarity") if k in spec})
        x, y = _point(f"{source}: marker {name}", spec)
        markers.append(
            MarkerSpec(
                str(name),
                x,
                y,
                _num(f"marker {name} radius_px", opts.get("radius_px", 4.0)),
                str(opts.get("polarity", "dark")),
            )
        )
    tr = d.get("tracking") or {}
    allowed = {f.name for f in fields(TrackingParams)}
    if not isinstance(tr, dict) or set(tr) - allowed:
        raise TrackingError(f"{source}: tracking={tr!r}; allowed keys {sorted(allowed)}")
    fps = _num(f"{source}: fps", d["fps"]) if d.get("fps") is not None else None
    return TrackerConfig(
        tuple(markers), parse_calibration(d.get("calibration")), TrackingParams(**tr), fps
    )


def load_config(path: str | Path) -> TrackerConfig:
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise TrackingError(f"marker config {p}: cannot read ({e.strerror})") from e
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise TrackingError(f"marker config {p}: not valid YAML ({e})") from e
    return config_from_dict(data, str(p))


def parse_marker_arg(text: str, radius_px: float = 4.0, polarity: str = "dark") -> MarkerSpec:
    """`NAME=X,Y` (command line) -> MarkerSpec."""
    m = re.fullmatch(r"\s*([^=\s]+)\s*=\s*([^,]+),([^,]+)\s*", text)
    if not m:
        raise TrackingError(f"--marker {text!r}: expected NAME=X,Y (e.g. natural_tip=412.5,180)")
    try:
        x, y = float(m.group(2)), float(m.group(3))
    except ValueError as e:
        raise TrackingError(f"--marker {text!r}: X and Y must be numbers (px)") from e
    return MarkerSpec(m.group(1), x, y, radius_px, polarity)


def with_overrides(cfg: TrackerConfig, **kw: Any) -> TrackerConfig:
    return replace(cfg, **{k: v for k, v in kw.items() if v is not None})
