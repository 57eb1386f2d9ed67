"""analyze BAG: the model-vs-measurement comparison computed offline from a recorded bag.

Reads the bag as fast as the disk allows (leaf_bag.BagReader, CDR deserialised with rclpy),
feeds the very same leaf_lab.compare core as compare_node and writes the same summary. When the
bag holds the live node's /compare/metrics, the windows are recomputed at the recorded window
ends and compared with the live values (`live_vs_offline` in summary.json).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from pathlib import Path

from leaf_common import topics as T
from leaf_lab.compare import ingest
from leaf_lab.compare.config import BOUNDS, CHOICES, CompareConfig, field_names
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.summary import HEADLINE, whole_run, write_summary
from leaf_lab.compare.window import MESSAGE_FIELDS, compute_window, window_end

TOPICS = (T.MODEL_STATE, T.MODEL_CONTACTS, T.TRACKING_LEAVES, T.ELECTROMETER_EVENTS,
          T.ELECTROMETER_SAMPLES, T.COMPARE_METRICS)
# Stated tolerance of the live/offline equality: windows whose sample counts agree are the same
# computation on the same floats; only summation order could differ, so 1e-9 relative.
REL_TOL = 1e-9


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="analyze", description=__doc__.split("\n")[0])
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--out", help="summary folder (default: <bag>_analysis beside the bag)")
    p.add_argument("--electrical-quantity", default="voltage")
    d = CompareConfig()
    for name in field_names():
        kind = str if name in CHOICES else float
        help_ = BOUNDS[name][2] if name in BOUNDS else f"one of {', '.join(CHOICES[name])}"
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=None,
                       help=f"{help_} (default {getattr(d, name)})")
    return p


def _cls(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def read_bag(path: str, cfg: CompareConfig, quantity: str = "voltage"):
    """(CompareData, recorded ComparisonMetrics list) from the bag."""
    from rclpy.serialization import deserialize_message

    from leaf_bag.errors import BagError
    from leaf_bag.reader import BagReader

    try:
        reader = BagReader(path)
    except BagError as e:
        raise CompareError(f"cannot read bag {path}: {e}") from e
    present = [t for t in TOPICS if t in reader.topics]
    if T.MODEL_STATE not in present or T.TRACKING_LEAVES not in present:
        raise CompareError(f"bag {path} lacks /model/state or /tracking/leaves (has: "
                           f"{', '.join(sorted(reader.topics)) or 'no topics'}); nothing to "
                           "compare")
    classes = {t: _cls(reader.topics[t].type) for t in present}
    data, recorded = CompareData(), []
    add = {T.MODEL_STATE: lambda m: ingest.add_model_state(data, m),
           T.MODEL_CONTACTS: lambda m: ingest.add_model_contact(data, m),
           T.TRACKING_LEAVES: lambda m: ingest.add_tracked_leaves(data, m, cfg),
           T.ELECTROMETER_EVENTS: lambda m: ingest.add_electrical_event(data, m),
           T.ELECTROMETER_SAMPLES: lambda m: ingest.add_sample_block(data, m, quantity),
           T.COMPARE_METRICS: recorded.append}
    for bm in reader.messages(present):
        add[bm.topic](deserialize_message(bm.data, classes[bm.topic]))
    return data, recorded, reader.problems


def _close(a, b) -> bool:
    if isinstance(b, str) or isinstance(a, str):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= REL_TOL * max(1.0, abs(a), abs(b))


def _nan(v) -> bool:
    return isinstance(v, float) and math.isnan(v)


def analyze(bag: str, cfg: CompareConfig, out: str | Path, quantity: str = "voltage") -> dict:
    data, recorded, problems = read_bag(bag, cfg, quantity)
    windows, mismatched, compared, skipped = [], {}, 0, 0
    inputs_differ: dict[str, int] = {}
    if recorded:
        # the live node's window and tolerance travel in its messages
        cfg = cfg.replace(window_s=recorded[-1].window_s,
                          event_tolerance_s=recorded[-1].event_match_tolerance_s)
        for live in recorded:
            t_end = ingest.stamp_s(live.header)
            w = compute_window(data, t_end, cfg)
            windows.append(w)
            if (w.samples_model, w.samples_measured) != (live.samples_model,
                                                         live.samples_measured):
                skipped += 1  # the live node had not (yet) received all of that window
                continue
            compared += 1
            for name in MESSAGE_FIELDS:
                if _nan(getattr(live, name)) != _nan(getattr(w, name)):
                    # data offline but none live (or the reverse): an input stream the window
                    # counts do not cover (e.g. an electrometer event published before the live
                    # node had discovered it) reached only the recorder; not a computation
                    # mismatch, so reported apart
                    inputs_differ[name] = inputs_differ.get(name, 0) + 1
                    continue
                if not _close(getattr(live, name), getattr(w, name)):
                    mismatched[name] = mismatched.get(name, 0) + 1
    else:
        end = window_end(data, cfg)
        s0 = max(data.measured.span()[0], data.model.span()[0] - cfg.time_offset_s)
        t = s0 + cfg.window_s
        while math.isfinite(end) and t <= end + 1e-12:
            windows.append(compute_window(data, ingest.round_to_stamp(t), cfg))
            t += 1.0 / cfg.rate_hz
    paths = write_summary(out, data, cfg, windows, label=f"analyze {bag}")
    doc = json.loads(paths["json"].read_text())
    doc["bag"] = str(bag)
    doc["bag_problems"] = problems
    doc["live_vs_offline"] = {
        "recorded_windows": len(recorded), "compared": compared,
        "skipped_sample_count_differs": skipped, "relative_tolerance": REL_TOL,
        "mismatched_fields": mismatched, "inputs_differ": inputs_differ,
        "equal": bool(recorded) and not mismatched}
    paths["json"].write_text(json.dumps(doc, indent=1))
    return {"paths": paths, "doc": doc, "run": whole_run(data, cfg)}


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        cfg = CompareConfig().replace(**{n: getattr(args, n) for n in field_names()
                                         if getattr(args, n) is not None})
        bag = Path(args.bag)
        out = Path(args.out) if args.out else bag.parent / f"{bag.stem or bag.name}_analysis"
        res = analyze(str(bag), cfg, out, args.electrical_quantity)
    except CompareError as e:
        print(f"analyze: error: {e}", file=sys.stderr)
        return 2
    run, lv = res["run"], res["doc"]["live_vs_offline"]
    print(f"analyze: summary in {res['paths']['markdown'].parent}")
    if run:
        print("  " + "  ".join(f"{k}={getattr(run, k):.4g}" if isinstance(getattr(run, k), float)
                               else f"{k}={getattr(run, k)}" for k in HEADLINE))
    if lv["recorded_windows"]:
        print(f"  live vs offline: {lv['compared']} windows compared "
              f"({lv['skipped_sample_count_differs']} skipped), "
              f"{'equal' if lv['equal'] else 'MISMATCH ' + str(lv['mismatched_fields'])} "
              f"within {REL_TOL:g} relative")
    return 0


if __name__ == "__main__":
    sys.exit(main())
