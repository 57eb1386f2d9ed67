"""Model parameters as data: YAML files with value/unit/source, loaded into validated dataclasses.

The defaults live in ``leaf_sim/data/*.yaml``. Each value carries its unit and its source
(``paper``, ``notes-inferred`` or ``calibrated``); ``docs/model.md`` explains the calibration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from leaf_sim.errors import ModelError

PSI_CONVENTIONS = ("leaf_frame", "fixed")
WIND_SIDES = ("tip", "stem")
AERO_MODELS = ("sine", "kpkv")
MOMENT_ARMS = ("paper", "exact")
STARTS = ("equilibrium", "unloaded")
STIFFNESS_SOURCES = ("petiole", "table")
TURBULENCE_SPECTRA = ("von_karman", "kaimal")  # leaf_sim.turbulence.SPECTRA
LAMINA_MODELS = ("rigid", "flexible")


@dataclass(frozen=True)
class ThetaE:
    """thetaE(phi) = sum c_k (phi - phi0)^k inside range_rad, linear extrapolation outside."""

    phi0_rad: float
    coeffs: tuple[float, float, float, float]
    range_rad: tuple[float, float]

    def __call__(self, phi: Any) -> Any:
        import numpy as np

        phi = np.asarray(phi, dtype=float)
        lo, hi = self.range_rad
        c0, c1, c2, c3 = self.coeffs

        def poly(x):
            return c0 + x * (c1 + x * (c2 + x * c3))

        def dpoly(x):
            return c1 + x * (2 * c2 + 3 * c3 * x)

        x = np.clip(phi, lo, hi) - self.phi0_rad
        xe = phi - np.clip(phi, lo, hi)
        return poly(x) + dpoly(x) * xe


@dataclass(frozen=True)
class LeafParams:
    """One leaf of Eq. 1: lamina of mass m at lever l beyond the petiole apex P."""

    name: str
    mass_kg: float
    lever_m: float
    petiole_chord_m: float
    lamina_length_m: float
    area_m2: float
    damping_ratio: float
    kt_nm_per_rad: float
    theta_e: ThetaE
    psi0_rad: float
    damping_nms_per_rad: float | None = None  # None: from damping_ratio and K_eff
    petiole: dict = field(default_factory=dict)
    stiffness_source: str = "table"
    lamina: dict = field(default_factory=dict)  # bending data of the flexible model
    inertia_kgm2: float | None = None  # None: Eq. 1's point mass m l^2
    # the flexible model's own petiole values (leaf_sim.flex_calibration); the rigid model
    # never reads them
    flexible_calibration: dict = field(default_factory=dict)

    @property
    def jt_kgm2(self) -> float:
        """Jt = m l^2 (paper, Eq. 1), or the given inertia about P (e.g. distributed mass)."""
        if self.inertia_kgm2 is not None:
            return self.inertia_kgm2
        return self.mass_kg * self.lever_m**2


@dataclass(frozen=True)
class AeroParams:
    rho_kg_m3: float = 1.22
    model: str = "sine"
    cn90: float = 1.45
    kv: float = math.pi
    alpha_m_deg: float = 40.0
    moment_arm: str = "paper"


@dataclass(frozen=True)
class WindParams:
    speed_mps: float = 6.0
    gust_amplitude: float = 0.2
    gust_period_s: float = 2.0
    psi_convention: str = "leaf_frame"
    wind_from: str = "tip"
    direction_rad: float | None = None
    # free-stream turbulence on top of Eq. 8 (leaf_sim.turbulence); intensity 0 = none
    turbulence_intensity: float = 0.0
    turbulence_length_scale_m: float = 0.2
    turbulence_spectrum: str = "von_karman"
    turbulence_cutoff_hz: float = 50.0
    turbulence_modes: int = 64
    turbulence_seed: int = 0


@dataclass(frozen=True)
class ContactParams:
    enabled: bool = True
    kc_nm_per_rad: float = 2.0
    damping_ratio: float = 0.5


@dataclass(frozen=True)
class SolverParams:
    rtol: float = 1e-6
    atol: float = 1e-8
    max_step_s: float = 5e-3
    output_dt_s: float = 1e-3


@dataclass(frozen=True)
class PairParams:
    """The hybrid pair. mu scales the artificial leaf's mass, kappa its Kt (Eq. 7)."""

    natural: LeafParams
    artificial: LeafParams
    mu: float = 1.0
    kappa: float = 1.0
    gravity_mps2: float = 9.806
    start: str = "equilibrium"
    aero: AeroParams = AeroParams()
    wind: WindParams = WindParams()
    contact: ContactParams = ContactParams()
    solver: SolverParams = SolverParams()
    lamina_model: str = "rigid"  # 'rigid' (Eq. 1) or 'flexible' (leaf_sim.flexible)
    lamina_segments: int = 3  # flexible: bending hinges per lamina (leaf_sim.laminate)

    def leaf(self, index: int) -> LeafParams:
        return (self.natural, self.artificial)[index]

    def effective_leaves(self) -> tuple[LeafParams, LeafParams]:
        """(natural, artificial) as simulated: mu, kappa applied, damping R resolved."""
        from leaf_sim.assemble import effective_leaves

        return effective_leaves(self)

    def replace(self, overrides: dict[str, Any]) -> PairParams:
        """A copy with dotted-key overrides, e.g. {"mu": 0.6, "wind.speed_mps": 5}.

        Leaves with stiffness_source 'petiole' get Kt/thetaE recomputed (cached NMSA); setting
        <leaf>.kt_nm_per_rad or <leaf>.theta_e switches that leaf to 'table'."""
        from leaf_sim.lumped_stiffness import resolve_stiffness

        return resolve_stiffness(validate_pair(_apply_overrides(self, overrides)))


# ---------------------------------------------------------------------------------------------
# loading


def _value(entry: Any) -> Any:
    """A YAML entry is either {value, unit, source, note} or a bare value."""
    if isinstance(entry, dict) and "value" in entry:
        return entry["value"]
    return entry


def _number_or_text(v: Any) -> Any:
    """YAML 1.1 reads 3.5e9 (no exponent sign) as text: accept it as the number it means."""
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


def _read_yaml(path: str | Path | None, default_name: str) -> dict:
    if path is None:
        text = resources.files("leaf_sim").joinpath("data", default_name).read_text()
        where = f"leaf_sim/data/{default_name}"
    else:
        p = Path(path)
        if not p.is_file():
            raise ModelError(f"parameter file {str(p)!r} does not exist")
        text, where = p.read_text(), str(p)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ModelError(f"parameter file {where}: not valid YAML ({exc})") from exc
    if not isinstance(data, dict):
        raise ModelError(f"parameter file {where}: expected a mapping at top level")
    return data


def _leaf_from_dict(d: dict, where: str) -> LeafParams:
    try:
        te = d["theta_e"]
        theta = ThetaE(
            phi0_rad=float(_value(te["phi0_rad"])),
            coeffs=tuple(float(c) for c in _value(te["coeffs"])),
            range_rad=tuple(float(c) for c in _value(te["range_rad"])),
        )
        petiole = {k: _number_or_text(_value(v)) for k, v in (d.get("petiole") or {}).items()}
        damping = _value(d.get("damping_nms_per_rad"))
        lamina = {k: _number_or_text(_value(v)) for k, v in (d.get("lamina") or {}).items()}
        inertia = _value(d.get("inertia_kgm2"))
        flex_cal = {
            k: _number_or_text(_value(v)) for k, v in (d.get("flexible_calibration") or {}).items()
        }
        return LeafParams(
            name=str(d.get("name", Path(where).stem)),
            mass_kg=float(_value(d["mass_kg"])),
            lever_m=float(_value(d["lever_m"])),
            petiole_chord_m=float(_value(d["petiole_chord_m"])),
            lamina_length_m=float(_value(d["lamina_length_m"])),
            area_m2=float(_value(d["area_m2"])),
            damping_ratio=float(_value(d["damping_ratio"])),
            kt_nm_per_rad=float(_value(d["kt_nm_per_rad"])),
            theta_e=theta,
            psi0_rad=math.radians(float(_value(d["psi0_deg"]))),
            damping_nms_per_rad=None if damping is None else float(damping),
            petiole=petiole,
            stiffness_source=str(_value(d.get("stiffness_source", "table"))),
            lamina=lamina,
            inertia_kgm2=None if inertia is None else float(inertia),
            flexible_calibration=flex_cal,
        )
    except KeyError as exc:
        raise ModelError(f"parameter file {where}: missing key {exc.args[0]!r}") from exc
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ModelError):
            raise
        raise ModelError(f"parameter file {where}: bad value ({exc})") from exc


def _section(cls: type, d: dict | None) -> Any:
    d = {k: _value(v) for k, v in (d or {}).items()}
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(d) - names
    if unknown:
        raise ModelError(
            f"unknown {cls.__name__} key(s) {sorted(unknown)}; allowed: {sorted(names)}"
        )
    return cls(**d)


def load_pair(
    natural_yaml: str | Path | None = None,
    artificial_yaml: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
    defaults_yaml: str | Path | None = None,
) -> PairParams:
    """Load both leaves and the pair settings; defaults from the package data; validate.

    Leaves with ``stiffness_source: petiole`` get Kt and thetaE(phi) from the NMSA beam solver
    (``leaf_sim.petiole``) when it is importable; otherwise the tabulated values are used.
    """
    nat = _leaf_from_dict(
        _read_yaml(natural_yaml, "natural_oleander.yaml"),
        str(natural_yaml or "leaf_sim/data/natural_oleander.yaml"),
    )
    art = _leaf_from_dict(
        _read_yaml(artificial_yaml, "artificial_prototype.yaml"),
        str(artificial_yaml or "leaf_sim/data/artificial_prototype.yaml"),
    )
    g = _read_yaml(defaults_yaml, "model_defaults.yaml")
    pair = PairParams(
        natural=nat,
        artificial=art,
        mu=float(_value(g.get("mu", 1.0))),
        kappa=float(_value(g.get("kappa", 1.0))),
        gravity_mps2=float(_value(g.get("gravity_mps2", 9.806))),
        start=str(_value(g.get("start", "equilibrium"))),
        aero=_section(AeroParams, g.get("aero")),
        wind=_section(WindParams, g.get("wind")),
        contact=_section(ContactParams, g.get("contact")),
        solver=_section(SolverParams, g.get("solver")),
        lamina_model=str(_value(g.get("lamina_model", "rigid"))),
        lamina_segments=int(_value(g.get("lamina_segments", 3))),
    )
    if overrides:
        pair = _apply_overrides(pair, overrides)
    pair = validate_pair(pair)
    from leaf_sim.lumped_stiffness import resolve_stiffness  # params <- stiffness: no cycle

    return resolve_stiffness(pair)


def _apply_overrides(pair: PairParams, overrides: dict[str, Any]) -> PairParams:
    for key, val in overrides.items():
        parts = key.split(".")
        pair = _set_path(pair, parts, val, key)
    for leaf in ("natural", "artificial"):
        direct = any(k.startswith((f"{leaf}.kt_nm_per_rad", f"{leaf}.theta_e")) for k in overrides)
        if direct and f"{leaf}.stiffness_source" not in overrides:
            # a Kt/thetaE given by hand must not be overwritten by the beam solver
            pair = _set_path(pair, [leaf, "stiffness_source"], "table", leaf)
        pair = _override_wins(pair, leaf, overrides)
    return pair


_STIFFNESS_KEYS = ("kt_nm_per_rad", "theta_e", "petiole", "stiffness_source")


def _override_wins(pair: PairParams, leaf: str, overrides: dict[str, Any]) -> PairParams:
    """A petiole stiffness or damping given as an override replaces the flexible model's
    calibrated one (leaf_sim.flex_calibration) too: what the user sets is what runs."""
    obj = getattr(pair, leaf)
    cal = dict(obj.flexible_calibration)
    if not cal or any(k.startswith(f"{leaf}.flexible_calibration") for k in overrides):
        return pair
    if any(k.startswith(tuple(f"{leaf}.{s}" for s in _STIFFNESS_KEYS)) for k in overrides):
        for key in ("e_pa", "d_m", "kt_nm_per_rad"):
            cal.pop(key, None)
    damping = (f"{leaf}.damping_nms_per_rad", f"{leaf}.damping_ratio")
    if any(k.startswith(damping) for k in overrides):
        cal.pop("damping_nms_per_rad", None)
    return dataclasses.replace(pair, **{leaf: dataclasses.replace(obj, flexible_calibration=cal)})


def _set_path(obj: Any, parts: list[str], val: Any, key: str) -> Any:
    if isinstance(obj, dict):
        new = dict(obj)
        new[parts[0]] = val if len(parts) == 1 else _set_path(obj[parts[0]], parts[1:], val, key)
        return new
    names = {f.name for f in dataclasses.fields(obj)}
    head = parts[0]
    if head == "psi0_deg" and isinstance(obj, LeafParams):
        head, val = "psi0_rad", math.radians(float(val))
    if head not in names:
        raise ModelError(f"override {key!r}: unknown field {head!r}; allowed: {sorted(names)}")
    if len(parts) == 1:
        return dataclasses.replace(obj, **{head: val})
    return dataclasses.replace(obj, **{head: _set_path(getattr(obj, head), parts[1:], val, key)})


# ---------------------------------------------------------------------------------------------
# validation

_LEAF_RANGES = {  # name: (lo, hi, unit) -- plausible physical ranges, inclusive
    "mass_kg": (1e-5, 0.1, "kg"),
    "lever_m": (1e-3, 0.5, "m"),
    "petiole_chord_m": (1e-4, 0.1, "m"),
    "lamina_length_m": (1e-3, 1.0, "m"),
    "area_m2": (1e-6, 0.1, "m^2"),
    "damping_ratio": (0.0, 2.0, "1"),
    "kt_nm_per_rad": (1e-6, 10.0, "N m/rad"),
    "psi0_rad": (-math.pi / 2, math.pi / 2, "rad"),
}
_LAMINA_RANGES = {
    "ei_nm2": (1e-8, 1e2, "N m^2"),
    "width_m": (1e-3, 0.5, "m"),
    "tip_length_m": (0.0, 0.5, "m"),
    "damping_ratio": (0.0, 2.0, "1"),
}
_E_RANGES = {"artificial": (0.5e9, 10e9), "natural": (1e6, 2e9)}  # Pa: polymers / plant tissue


def check_range(name: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
    """Return float(value) or raise ModelError naming the parameter, the value and the range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ModelError(
            f"{name} = {value!r} is not a number; allowed {lo:g}..{hi:g} {unit}"
        ) from None
    if not math.isfinite(x) or not lo <= x <= hi:
        raise ModelError(
            f"{name} = {value!r} {unit} is out of range; allowed {lo:g}..{hi:g} {unit}"
        )
    return x


def _check_choice(name: str, value: Any, allowed: tuple) -> None:
    if value not in allowed:
        raise ModelError(f"{name} = {value!r} is not allowed; choose one of {list(allowed)}")


def validate_leaf(leaf: LeafParams, prefix: str) -> None:
    for key, (lo, hi, unit) in _LEAF_RANGES.items():
        check_range(f"{prefix}.{key}", getattr(leaf, key), lo, hi, unit)
    if leaf.damping_nms_per_rad is not None:
        check_range(
            f"{prefix}.damping_nms_per_rad", leaf.damping_nms_per_rad, 0.0, 1.0, "N m s/rad"
        )
    te = leaf.theta_e
    if len(te.coeffs) != 4:
        raise ModelError(f"{prefix}.theta_e.coeffs has {len(te.coeffs)} values; 4 needed (c0..c3)")
    for i, c in enumerate(te.coeffs):
        check_range(f"{prefix}.theta_e.coeffs[{i}]", c, -100.0, 100.0)
    check_range(f"{prefix}.theta_e.phi0_rad", te.phi0_rad, -math.pi, math.pi, "rad")
    lo, hi = te.range_rad
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < te.phi0_rad < hi):
        raise ModelError(
            f"{prefix}.theta_e.range_rad = {te.range_rad!r}: need lo < phi0 ({te.phi0_rad:g}) < hi"
        )
    _check_choice(f"{prefix}.stiffness_source", leaf.stiffness_source, STIFFNESS_SOURCES)
    if "e_pa" in leaf.petiole:
        elo, ehi = _E_RANGES.get(leaf.petiole.get("kind", prefix), (1e5, 1e11))
        check_range(f"{prefix}.petiole.e_pa", leaf.petiole["e_pa"], elo, ehi, "Pa")
    if leaf.inertia_kgm2 is not None:
        check_range(f"{prefix}.inertia_kgm2", leaf.inertia_kgm2, 1e-10, 1.0, "kg m^2")
    for key, (lo, hi, unit) in _LAMINA_RANGES.items():
        if leaf.lamina.get(key) is not None:
            check_range(f"{prefix}.lamina.{key}", leaf.lamina[key], lo, hi, unit)
    if "d_m" in leaf.petiole:
        check_range(f"{prefix}.petiole.d_m", leaf.petiole["d_m"], 2e-4, 2e-2, "m")
    if leaf.flexible_calibration:
        from leaf_sim.flex_calibration import validate

        validate(leaf.flexible_calibration, prefix)


def validate_pair(pair: PairParams) -> PairParams:
    validate_leaf(pair.natural, "natural")
    validate_leaf(pair.artificial, "artificial")
    check_range("mu", pair.mu, 0.05, 20.0)
    check_range("kappa", pair.kappa, 0.05, 20.0)
    check_range("gravity_mps2", pair.gravity_mps2, 0.0, 30.0, "m/s^2")
    _check_choice("start", pair.start, STARTS)
    _check_choice("lamina_model", pair.lamina_model, LAMINA_MODELS)
    from leaf_sim.laminate import MAX_SEGMENTS, MIN_SEGMENTS

    if not (
        isinstance(pair.lamina_segments, int)
        and not isinstance(pair.lamina_segments, bool)
        and MIN_SEGMENTS <= pair.lamina_segments <= MAX_SEGMENTS
    ):
        raise ModelError(
            f"lamina_segments = {pair.lamina_segments!r} is not allowed; integers "
            f"{MIN_SEGMENTS}..{MAX_SEGMENTS}"
        )
    a, w, c, s = pair.aero, pair.wind, pair.contact, pair.solver
    check_range("aero.rho_kg_m3", a.rho_kg_m3, 0.0, 2.0, "kg/m^3")
    _check_choice("aero.model", a.model, AERO_MODELS)
    check_range("aero.cn90", a.cn90, 0.0, 3.0)
    check_range("aero.kv", a.kv, 0.0, 10.0)
    check_range("aero.alpha_m_deg", a.alpha_m_deg, 5.0, 80.0, "deg")
    _check_choice("aero.moment_arm", a.moment_arm, MOMENT_ARMS)
    check_range("wind.speed_mps", w.speed_mps, 0.0, 60.0, "m/s")
    check_range("wind.gust_amplitude", w.gust_amplitude, 0.0, 1.0)
    check_range("wind.gust_period_s", w.gust_period_s, 1e-3, 1e4, "s")
    _check_choice("wind.psi_convention", w.psi_convention, PSI_CONVENTIONS)
    _check_choice("wind.wind_from", w.wind_from, WIND_SIDES)
    if w.direction_rad is not None:
        check_range("wind.direction_rad", w.direction_rad, -2 * math.pi, 2 * math.pi, "rad")
    check_range("wind.turbulence_intensity", w.turbulence_intensity, 0.0, 1.0)
    check_range("wind.turbulence_length_scale_m", w.turbulence_length_scale_m, 1e-3, 1e3, "m")
    _check_choice("wind.turbulence_spectrum", w.turbulence_spectrum, TURBULENCE_SPECTRA)
    check_range("wind.turbulence_cutoff_hz", w.turbulence_cutoff_hz, 0.1, 1e3, "Hz")
    for name, lo, hi in (("turbulence_modes", 4, 4096), ("turbulence_seed", 0, 2**63 - 1)):
        v = getattr(w, name)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ModelError(f"wind.{name} = {v!r}: allowed an integer {lo}..{hi}")
    if not isinstance(c.enabled, bool):
        raise ModelError(f"contact.enabled = {c.enabled!r}; allowed true or false")
    check_range("contact.kc_nm_per_rad", c.kc_nm_per_rad, 0.0, 1e4, "N m/rad")
    check_range("contact.damping_ratio", c.damping_ratio, 0.0, 5.0)
    check_range("solver.rtol", s.rtol, 1e-12, 1e-2)
    check_range("solver.atol", s.atol, 1e-15, 1e-2)
    check_range("solver.max_step_s", s.max_step_s, 1e-6, 1.0, "s")
    check_range("solver.output_dt_s", s.output_dt_s, 1e-6, 1.0, "s")
    return pair
