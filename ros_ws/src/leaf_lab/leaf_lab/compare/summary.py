"""The comparison summary written when a comparison stops: JSON + Markdown + PNG figures.

Figures: model vs measured deflection y_c of both leaves (the paper's Fig. 5), voltage and
tracked separation over time (Fig. 4C), and an event raster of predicted vs measured impacts.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from leaf_lab.compare import signals
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.window import MESSAGE_FIELDS, WindowMetrics, compute_window

HEADLINE = ("agreement_score", "rms_yc_artificial_m", "rms_yc_natural_m", "rms_phi_artificial_rad",
            "rms_phi_natural_rad", "freq_artificial_model_hz", "freq_artificial_measured_hz",
            "freq_natural_model_hz", "freq_natural_measured_hz", "impact_rate_model_hz",
            "impact_rate_tracked_hz", "impact_rate_electrical_hz", "event_precision",
            "event_recall", "phase_lag_s", "outcome_model", "outcome_measured")


def whole_run(data: CompareData, cfg: CompareConfig) -> WindowMetrics | None:
    """The comparison over everything recorded (one window from the first to the last sample)."""
    s0, s1 = data.measured.span()
    m0, m1 = data.model.span()
    if not all(math.isfinite(x) for x in (s0, s1, m0, m1)):
        return None
    t_end = min(s1, m1 - cfg.time_offset_s)
    t_start = max(s0, m0 - cfg.time_offset_s)
    if t_end <= t_start:
        return None
    return compute_window(data, t_end, cfg, window_s=t_end - t_start)


def _jsonable(x):
    if isinstance(x, float):
        return None if not math.isfinite(x) else x
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def _stats(windows: list[WindowMetrics]) -> dict[str, dict[str, float]]:
    out = {}
    for name in MESSAGE_FIELDS:
        vals = np.array([getattr(w, name) for w in windows], dtype=object)
        if not len(vals) or isinstance(vals[0], str):
            continue
        v = np.array([float(x) for x in vals])
        v = v[np.isfinite(v)]
        if len(v):
            out[name] = {"mean": float(v.mean()), "median": float(np.median(v)),
                         "min": float(v.min()), "max": float(v.max()), "n": int(len(v))}
    return out


def write_summary(out_dir: str | Path, data: CompareData, cfg: CompareConfig,
                  windows: list[WindowMetrics], label: str = "comparison") -> dict[str, Path]:
    """Write summary.json, summary.md and the figures into out_dir; returns the paths."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CompareError(f"cannot create the summary folder {out}: {e}") from e
    run = whole_run(data, cfg)
    paths = {"json": out / "summary.json", "markdown": out / "summary.md"}
    # plots use the offset the whole-run comparison applied (estimated or set)
    off = run.time_offset_s if run and math.isfinite(run.time_offset_s) else cfg.time_offset_s
    paths.update(_figures(out, data, cfg, off))
    doc = {
        "label": label,
        "config": cfg.__dict__,
        "whole_run": run.as_dict() if run else None,
        "windows": {"count": len(windows), "stats": _stats(windows)},
        "window_metrics": [w.as_dict() for w in windows],
        "samples": {"model": len(data.model), "measured": len(data.measured),
                    "model_impacts": len(data.model_impacts),
                    "electrical_impacts": len(data.electrical_impacts),
                    "voltage": len(data.voltage)},
        "figures": {k: v.name for k, v in paths.items() if k not in ("json", "markdown")},
    }
    paths["json"].write_text(json.dumps(_jsonable(doc), indent=1))
    paths["markdown"].write_text(_markdown(label, run, windows, doc, paths))
    return paths


def _fmt(v) -> str:
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return str(v) if v != "" else "–"


def _markdown(label, run, windows, doc, paths) -> str:
    lines = [f"# Model vs measurement: {label}", ""]
    lines += [f"Samples: model {doc['samples']['model']}, measured {doc['samples']['measured']}, "
              f"model impacts {doc['samples']['model_impacts']}, electrical impacts "
              f"{doc['samples']['electrical_impacts']}; {len(windows)} sliding windows.", ""]
    lines += ["| metric | whole run | windows median | windows min | windows max |",
              "|---|---|---|---|---|"]
    stats = doc["windows"]["stats"]
    for name in HEADLINE:
        s = stats.get(name, {})
        lines.append(f"| {name} | {_fmt(getattr(run, name)) if run else '–'} | "
                     f"{_fmt(s.get('median', math.nan))} | {_fmt(s.get('min', math.nan))} | "
                     f"{_fmt(s.get('max', math.nan))} |")
    if run:
        lines += ["", "Score terms (whole run): " + ", ".join(
            f"{k} {_fmt(v)}" for k, v in run.score_terms.items()),
            f"Outcome classifier: {run.outcome_source}; event match source: {run.match_source}."]
    lines += [""]
    for key, title in (("deflection", "Model vs measured deflection (cf. paper Fig. 5)"),
                       ("voltage_separation", "Voltage and tracked separation (cf. Fig. 4C)"),
                       ("events", "Predicted vs measured impacts")):
        if key in paths:
            lines += [f"## {title}", "", f"![{key}]({paths[key].name})", ""]
    return "\n".join(lines)


def _figures(out: Path, data: CompareData, cfg: CompareConfig, off: float) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")  # no display in the lab PC's service session
    import matplotlib.pyplot as plt

    paths: dict[str, Path] = {}
    mod, mea = data.model.all(), data.measured.all()
    if len(mod["t"]) or len(mea["t"]):
        t0 = min([x["t"][0] for x in (mod, mea) if len(x["t"])])
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for ax, col, leaf in zip(axes, ("yc_a", "yc_n"), ("artificial", "natural")):
            ax.plot(mea["t"] + off - t0, 1e3 * mea[col], "k.", ms=1.5, label="measured (tracked)")
            ax.plot(mod["t"] - t0, 1e3 * mod[col], color="tab:orange", lw=1.2, label="model")
            ax.set_ylabel(f"y_C {leaf} [mm]")
            ax.legend(loc="upper right", fontsize=8)
        axes[-1].set_xlabel(f"time [s] (model time; measurement shifted by {off:+.3f} s)")
        fig.suptitle("Vertical deflection of the lamina centre C")
        paths["deflection"] = _save(fig, out / "deflection.png")
    volt = data.voltage.all()
    if len(mea["t"]):
        fig, ax = plt.subplots(figsize=(8, 3.5))
        t0 = mea["t"][0]
        ax.plot(mea["t"] - t0, 1e3 * mea["sep_raw"], color="tab:blue", lw=1)
        ax.set_ylabel("tracked separation [mm]", color="tab:blue")
        ax.set_xlabel("time [s] (measurement time)")
        if len(volt["t"]):
            ax2 = ax.twinx()
            ax2.plot(volt["t"] - t0, volt["v"], color="tab:red", lw=0.8)
            ax2.set_ylabel("voltage [V]", color="tab:red")
        ax.set_title("Voltage and separation of the laminae")
        paths["voltage_separation"] = _save(fig, out / "voltage_separation.png")
    rows = []
    if data.model_event_messages:
        rows.append(("model", data.model_impacts.all()["t"] - off))
    elif len(mod["t"]):
        rows.append(("model (gap)", signals.impact_times(mod["t"], mod["gap"], cfg.contact_gap_m,
                                                         cfg.hysteresis_m) - off))
    if len(mea["t"]):
        rows.append(("tracked", signals.impact_times(mea["t"], mea["sep"], cfg.contact_gap_m,
                                                     cfg.hysteresis_m)))
    if data.electrical_event_messages:
        rows.append(("electrical", data.electrical_impacts.all()["t"]))
    if rows:
        fig, ax = plt.subplots(figsize=(8, 0.6 + 0.6 * len(rows)))
        starts = [r[1][0] for r in rows if len(r[1])]
        t0 = min(starts) if starts else 0.0
        ax.eventplot([r[1] - t0 for r in rows], colors=["tab:orange", "k", "tab:red"][:len(rows)],
                     lineoffsets=range(len(rows)), linelengths=0.8)
        ax.set_yticks(range(len(rows)), [r[0] for r in rows])
        ax.set_xlabel("time [s] (measurement time)")
        ax.set_title(f"Impacts (match tolerance {cfg.event_tolerance_s * 1e3:.0f} ms)")
        paths["events"] = _save(fig, out / "events.png")
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
