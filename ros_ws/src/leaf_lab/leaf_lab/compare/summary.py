"""The comparison summary written when a comparison stops: JSON + Markdown, then PNG figures.

summary.json and summary.md are written first (a stop that kills the process while it plots
still leaves the numbers). Every figure has one time axis: seconds since the wind test started
(the model's latest reset), the measurement shifted by the whole run's time offset (stated on
the axis). Figures: model vs measured deflection y_c of both leaves (the paper's Fig. 5),
voltage and tracked separation (Fig. 4C), the contact episodes of model, tracking and
electrometer, the charge per contact (predicted vs measured) and the impact rate over time.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.window import (
    MESSAGE_FIELDS,
    Context,
    WindowMetrics,
    compute_window,
    context,
    electrical_end,
)

HEADLINE = (
    "agreement_score",
    "rms_yc_artificial_m",
    "rms_yc_natural_m",
    "rms_phi_artificial_rad",
    "rms_phi_natural_rad",
    "freq_artificial_model_hz",
    "freq_artificial_measured_hz",
    "freq_natural_model_hz",
    "freq_natural_measured_hz",
    "impact_rate_model_hz",
    "impact_rate_tracked_hz",
    "impact_rate_electrical_hz",
    "event_precision",
    "event_recall",
    "phase_lag_s",
    "outcome_model",
    "outcome_measured",
)


# The demo's headline and the first table of summary.md: contacts, charge, energy, score.
CONTACT_HEADLINE = (
    "impact_rate_model_hz",
    "impact_rate_electrical_hz",
    "impact_rate_tracked_hz",
    "episodes_model",
    "episodes_measured",
    "event_precision",
    "event_recall",
    "event_f1",
    "charge_per_contact_model_c",
    "charge_per_contact_measured_c",
    "energy_model_j",
    "energy_measured_j",
    "power_model_w",
    "power_measured_w",
    "load_ohm",
    "agreement_score",
    "outcome_model",
    "outcome_measured",
)
RATE_BIN_S = 2.0  # bins of the impact-rate figure [s]


def whole_run(
    data: CompareData, cfg: CompareConfig, ctx: Context | None = None
) -> WindowMetrics | None:
    """The comparison over everything recorded (one window from the first to the last sample;
    its electrical terms up to where the electrometer's events are complete)."""
    s0, s1 = data.measured.span()
    m0, m1 = data.model.span()
    if not all(math.isfinite(x) for x in (s0, s1, m0, m1)):
        return None
    t_end = min(s1, m1 - cfg.time_offset_s)
    t_start = max(s0, m0 - cfg.time_offset_s)
    if t_end <= t_start:
        return None
    # the electrical terms end where the electrometer's events are complete, as live, however
    # long before the others' end it stopped (its complete part is still the whole run's)
    return compute_window(
        data,
        t_end,
        cfg,
        window_s=t_end - t_start,
        ctx=ctx,
        t_end_electrical=electrical_end(data, t_end, stale_s=math.inf),
    )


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
            out[name] = {
                "mean": float(v.mean()),
                "median": float(np.median(v)),
                "min": float(v.min()),
                "max": float(v.max()),
                "n": int(len(v)),
            }
    return out


def time_zero(data: CompareData) -> float:
    """Start of the wind test in model time: the model's latest reset (else its first sample)."""
    if math.isfinite(data.run_start_s):
        return data.run_start_s
    m0, _ = data.model.span()
    return m0 if math.isfinite(m0) else 0.0


def write_summary(
    out_dir: str | Path,
    data: CompareData,
    cfg: CompareConfig,
    windows: list[WindowMetrics],
    label: str = "comparison",
    quantity: str = "voltage",
    extra: dict | None = None,
    figures: bool = True,
) -> dict[str, Path]:
    """Write summary.json and summary.md, then (figures=True) the figures into out_dir; returns
    the paths. `extra` is merged into summary.json (e.g. analyze's live_vs_offline)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CompareError(f"cannot create the summary folder {out}: {e}") from e
    ctx = context(data, cfg, quantity)
    run = whole_run(data, cfg, ctx)
    paths = {"json": out / "summary.json", "markdown": out / "summary.md"}
    # plots use the offset the whole-run comparison applied (estimated or set)
    off = run.time_offset_s if run and math.isfinite(run.time_offset_s) else cfg.time_offset_s
    t0 = time_zero(data)
    plan = _figure_plan(data, ctx, windows) if figures else []
    fig_paths = {k: out / f"{k}.png" for k in plan}
    doc = {
        "label": label,
        "config": dict(cfg.__dict__, electrical_quantity=quantity),
        "time_zero_s": t0,
        "time_offset_s": off,
        "whole_run": run.as_dict() if run else None,
        "windows": {"count": len(windows), "stats": _stats(windows)},
        "window_metrics": [w.as_dict() for w in windows],
        "samples": {
            "model": len(data.model),
            "measured": len(data.measured),
            "model_events": len(data.model_events),
            "electrical_events": len(data.electrical_events),
            "voltage": len(data.voltage),
            # share of the tracked frames with a valid pose of each leaf
            "tracked_fraction": _tracked_fraction(data),
        },
        "episodes": {
            "model": len(ctx.model.episodes),
            "tracked": len(ctx.tracked.episodes),
            "electrical": len(ctx.electrical.episodes),
            "merge_gap_s": cfg.merge_gap_s,
        },
        "figures": {k: v.name for k, v in fig_paths.items()},
    }
    doc.update(extra or {})
    _atomic_write(paths["json"], json.dumps(_jsonable(doc), indent=1))
    _atomic_write(paths["markdown"], _markdown(label, run, windows, doc, fig_paths))
    if plan:
        paths.update(_figures(out, plan, data, cfg, ctx, windows, off, t0))
    return paths


def _tracked_fraction(data: CompareData) -> dict[str, float]:
    mea = data.measured.all()
    n = len(mea["t"])
    return {
        leaf: float(np.isfinite(mea[col]).sum() / n) if n else math.nan
        for leaf, col in (("natural", "yc_n"), ("artificial", "yc_a"))
    }


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return str(v) if v != "" else "–"


SI = {
    "_c": ("nC", 1e9),
    "_j": ("µJ", 1e6),
    "_w": ("µW", 1e6),
    "_hz": ("Hz", 1.0),
    "_ohm": ("MΩ", 1e-6),
    "_m": ("mm", 1e3),
    "_rad": ("mrad", 1e3),
    "_s": ("ms", 1e3),
}


def fmt_unit(name: str, v) -> str:
    """A metric for a human: nC, µJ, µW, MΩ, mm, mrad, ms; '–' without data."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, str):
        return v or "–"
    for suffix, (unit, scale) in SI.items():
        if name.endswith(suffix):
            return f"{v * scale:.4g} {unit}"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _markdown(label, run, windows, doc, fig_paths) -> str:
    lines = [f"# Model vs measurement: {label}", ""]
    s = doc["samples"]
    lines += [
        f"Samples: model {s['model']}, measured {s['measured']}, model events "
        f"{s['model_events']}, electrical events {s['electrical_events']}; "
        f"{len(windows)} sliding windows. Time zero: the wind test's start "
        f"(model stamp {doc['time_zero_s']:.3f} s); measurement shifted by "
        f"{doc['time_offset_s'] * 1e3:+.2f} ms.",
        "",
    ]
    if run:
        lines += [
            "## Contacts, charge and energy (whole run)",
            "",
            "| | model | measured |",
            "|---|---|---|",
        ]
        src = run.match_source
        meas_rate = (
            run.impact_rate_electrical_hz if src == "electrical" else run.impact_rate_tracked_hz
        )
        for name, a, b in (
            ("impacts / s", run.impact_rate_model_hz, meas_rate),
            ("contact episodes", run.episodes_model, run.episodes_measured),
            (
                "charge per contact",
                run.charge_per_contact_model_c,
                run.charge_per_contact_measured_c,
            ),
            ("energy into the load", run.energy_model_j, run.energy_measured_j),
            ("mean power", run.power_model_w, run.power_measured_w),
            ("outcome class", run.outcome_model, run.outcome_measured),
        ):
            unit = {
                "charge per contact": "_c",
                "energy into the load": "_j",
                "mean power": "_w",
                "impacts / s": "_hz",
            }.get(name, "")
            lines.append(f"| {name} | {fmt_unit(unit, a)} | {fmt_unit(unit, b)} |")
        lines += [
            "",
            f"Measured = {src} (tracked impacts/s: "
            f"{fmt_unit('_hz', run.impact_rate_tracked_hz)}); load "
            f"{fmt_unit('_ohm', run.load_ohm)}; event precision "
            f"{_fmt(run.event_precision)}, recall {_fmt(run.event_recall)}, F1 "
            f"{_fmt(run.event_f1)} (tolerance {run.event_match_tolerance_s * 1e3:g} "
            f"ms, bounces merged below {doc['episodes']['merge_gap_s'] * 1e3:g} ms; "
            f"source delay removed: onsets "
            f"{fmt_unit('_s', run.event_onset_offset_s)}, releases "
            f"{fmt_unit('_s', run.event_release_offset_s)}); agreement score "
            f"{_fmt(run.agreement_score)}.",
            "",
        ]
    lines += [
        "## All metrics",
        "",
        "| metric | whole run | windows median | windows min | windows max |",
        "|---|---|---|---|---|",
    ]
    stats = doc["windows"]["stats"]
    for name in HEADLINE + tuple(k for k in CONTACT_HEADLINE if k not in HEADLINE):
        st = stats.get(name, {})
        lines.append(
            f"| {name} | {_fmt(getattr(run, name)) if run else '–'} | "
            f"{_fmt(st.get('median', math.nan))} | {_fmt(st.get('min', math.nan))} | "
            f"{_fmt(st.get('max', math.nan))} |"
        )
    if run:
        lines += [
            "",
            "Score terms (whole run): "
            + ", ".join(f"{k} {_fmt(v)}" for k, v in run.score_terms.items()),
            f"Outcome classifier: {run.outcome_source}; event match source: {run.match_source}.",
        ]
    lines += [""]
    titles = {
        "deflection": "Model vs measured deflection (cf. paper Fig. 5)",
        "voltage_separation": "Voltage and tracked separation (cf. Fig. 4C)",
        "events": "Contact episodes: model, tracked, electrical",
        "charge_per_contact": "Charge per contact, predicted vs measured",
        "impact_rate": "Impact rate over time",
    }
    for key, path in fig_paths.items():
        lines += [f"## {titles[key]}", "", f"![{key}]({path.name})", ""]
    return "\n".join(lines)


def preload_plotting() -> None:
    """Import matplotlib (Agg) now: its import is most of the figures' time (9 s of 18 s on the
    loaded 2-core machine), better spent at start than after the stop signal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401


def _figure_plan(data: CompareData, ctx: Context, windows) -> list[str]:
    plan = []
    has_mod, has_mea = len(data.model) > 0, len(data.measured) > 0
    if has_mod or has_mea:
        plan.append("deflection")
    if has_mea:
        plan.append("voltage_separation")
    if has_mod or has_mea or len(data.electrical_events):
        plan += ["events", "impact_rate"]
    if (
        np.isfinite(ctx.model.onset_charge_c).any()
        or np.isfinite(ctx.electrical.onset_charge_c).any()
    ):
        plan.append("charge_per_contact")
    return plan


COLORS = {"model": "tab:orange", "tracked": "k", "electrical": "tab:red"}


def _figures(
    out: Path,
    plan: list[str],
    data: CompareData,
    cfg: CompareConfig,
    ctx: Context,
    windows,
    off: float,
    t0: float,
) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")  # no display in the lab PC's service session
    import matplotlib.pyplot as plt

    paths: dict[str, Path] = {}
    mod, mea = data.model.all(), data.measured.all()
    xlabel = f"time since the wind test started [s] (measurement shifted by {off * 1e3:+.1f} ms)"
    tm, ts = mod["t"] - t0, mea["t"] + off - t0  # one time axis
    keep_m = tm >= 0  # no samples from before the run (model reset)
    if "deflection" in plan:
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for ax, col, leaf in zip(axes, ("yc_a", "yc_n"), ("artificial", "natural")):
            ax.plot(ts, 1e3 * mea[col], "k.", ms=1.5, label="measured (tracked)")
            ax.plot(tm[keep_m], 1e3 * mod[col][keep_m], color="tab:orange", lw=1.2, label="model")
            ax.set_ylabel(f"y_C {leaf} [mm]")
            ax.legend(loc="upper right", fontsize=8)
        axes[-1].set_xlabel(xlabel)
        fig.suptitle("Vertical deflection of the lamina centre C")
        paths["deflection"] = _save(fig, out / "deflection.png")
    if "voltage_separation" in plan:
        volt = data.voltage.all()
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(ts, 1e3 * mea["sep_raw"], color="tab:blue", lw=1)
        ax.set_ylabel("tracked separation [mm]", color="tab:blue")
        ax.set_xlabel(xlabel)
        tv = volt["t"] + off - t0
        sel = tv >= (ts[0] if len(ts) else 0.0)
        if np.any(sel):
            ax2 = ax.twinx()
            ax2.plot(tv[sel], volt["v"][sel], color="tab:red", lw=0.8)
            ax2.set_ylabel(f"electrometer ({data.voltage.names[0]}) [V]", color="tab:red")
        ax.set_title("Voltage and separation of the laminae")
        paths["voltage_separation"] = _save(fig, out / "voltage_separation.png")
    rows = [
        ("model" if data.model_event_messages else "model (gap)", "model", ctx.model, -t0),
        ("tracked", "tracked", ctx.tracked, off - t0),
    ]
    if data.electrical_event_messages:
        rows.append(("electrical", "electrical", ctx.electrical, off - t0))
    t_end = max([x[-1] for x in (tm, ts) if len(x)] or [1.0])
    if "events" in plan:
        fig, ax = plt.subplots(figsize=(8, 1.2 + 0.6 * len(rows)))
        for k, (name, color_key, src, shift) in enumerate(rows):
            on, rel = src.onsets + shift, src.releases + shift
            last = len(on) - 1
            spans, shown = [], 0
            for j, (o, r) in enumerate(zip(on, rel)):
                if (not math.isfinite(r) and j != last) or (not math.isfinite(o) and j != 0):
                    continue  # a release (onset) not seen between two contacts: no bar
                a = max(o, 0.0) if math.isfinite(o) else 0.0
                b = r if math.isfinite(r) else t_end
                if b > a and b >= 0:  # nothing from before the wind test started
                    spans.append((a, b - a))
                    shown += 1
            ax.broken_barh(spans, (k - 0.3, 0.6), color=COLORS[color_key], alpha=0.35)
            ax.plot(
                on[np.isfinite(on) & (on >= 0)],
                np.full(np.count_nonzero(np.isfinite(on) & (on >= 0)), k),
                "|",
                color=COLORS[color_key],
                ms=14,
                label=f"{name}: {shown} episodes (| = onset)",
            )
        ax.set_yticks(range(len(rows)), [r[0] for r in rows])
        ax.set_ylim(-0.6, len(rows) - 0.4)
        ax.set_xlim(0, t_end)
        ax.set_xlabel(xlabel)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.45), ncol=len(rows), fontsize=7)
        ax.set_title(
            f"Contact episodes (bar: onset to release; bounces < "
            f"{cfg.merge_gap_s * 1e3:g} ms merged; match tolerance "
            f"{cfg.event_tolerance_s * 1e3:g} ms)",
            fontsize=9,
        )
        paths["events"] = _save(fig, out / "events.png")
    if "impact_rate" in plan:
        edges = np.arange(0.0, t_end + RATE_BIN_S, RATE_BIN_S)
        fig, ax = plt.subplots(figsize=(8, 3.2))
        for name, color_key, src, shift in rows:
            on = src.onsets + shift
            counts, _ = np.histogram(on[np.isfinite(on)], edges)
            ax.step(
                edges[:-1],
                counts / RATE_BIN_S,
                where="post",
                color=COLORS[color_key],
                label=name,
                lw=1.5,
            )
        ax.set_ylabel("impacts / s")
        ax.set_xlabel(xlabel)
        ax.set_title(f"Impact rate (episode onsets per {RATE_BIN_S:g} s bin)")
        ax.legend(fontsize=8)
        paths["impact_rate"] = _save(fig, out / "impact_rate.png")
    if "charge_per_contact" in plan:
        fig, ax = plt.subplots(figsize=(8, 3.2))
        for name, src, shift, marker, color in (
            ("predicted (model)", ctx.model, -t0, "o", COLORS["model"]),
            ("measured (electrometer)", ctx.electrical, off - t0, "x", COLORS["electrical"]),
        ):
            on, q = src.onsets + shift, src.onset_charge_c
            ok = np.isfinite(on) & np.isfinite(q) & (on >= 0)
            if ok.any():
                ax.plot(
                    on[ok],
                    1e9 * q[ok],
                    marker,
                    color=color,
                    ms=6,
                    mfc="none",
                    label=f"{name}: mean {1e9 * np.mean(q[ok]):.3g} nC",
                )
        ax.set_ylabel("charge per contact [nC]")
        ax.set_xlabel(xlabel)
        ax.set_ylim(bottom=0)
        from leaf_lab.compare.episodes import charge_reading

        w, how = charge_reading(cfg, ctx.quantity)
        ax.set_title(f"Charge per contact ({how} estimate over ±{w * 1e3:g} ms around the onset)")
        ax.legend(fontsize=8)
        paths["charge_per_contact"] = _save(fig, out / "charge_per_contact.png")
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
