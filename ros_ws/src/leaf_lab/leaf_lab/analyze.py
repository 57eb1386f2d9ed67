"""analyze BAG: the model-vs-measurement comparison computed offline from a recorded bag.

Reads the bag as fast as the disk allows (leaf_bag.BagReader, CDR deserialised with rclpy),
feeds the very same leaf_lab.compare core as compare_node and writes the same summary. The
configuration is the one the live comparison ran with, read from the bag's /compare/config
(latched, published by compare_node); options override it; a bag without it gets the defaults
(both said on the console and in summary.json `config_source`). When the bag holds the live
node's /compare/metrics, the windows are recomputed at the recorded window ends, the electrical
terms at the recorded T_e (header.stamp - electrical_lag_s), and compared with the live values
(`live_vs_offline` in summary.json); without them, on a grid, T_e by the same completeness rule
applied to the whole recorded stream.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from pathlib import Path

from leaf_common import topics as T
from leaf_common.atomic import cli_errors
from leaf_lab.compare import ingest
from leaf_lab.compare.config import BOUNDS, CHOICES, CompareConfig, field_names
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.intake import INTAKE_TOPIC, cdr_stamp_ns, compare_with_bag
from leaf_lab.compare.summary import HEADLINE, whole_run, write_summary
from leaf_lab.compare.window import (
    LIVE_ONLY_FIELDS,
    MESSAGE_FIELDS,
    compute_window,
    context,
    electrical_end,
    window_end,
)

MODEL_ELECTRICAL = "/model/electrical"  # leaf_sim sim_node's predicted TENG output
TOPICS = (
    T.MODEL_STATE,
    T.MODEL_CONTACTS,
    T.TRACKING_LEAVES,
    T.ELECTROMETER_EVENTS,
    T.ELECTROMETER_SAMPLES,
    T.COMPARE_METRICS,
    MODEL_ELECTRICAL,
    INTAKE_TOPIC,
)
CONFIG_TOPIC = "/compare/config"
# Stated tolerance of the live/offline equality: windows whose sample counts agree are the same
# computation on the same floats; only summation order could differ, so 1e-9 relative.
REL_TOL = 1e-9


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="analyze", description=__doc__.split("\n")[0])
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--out", help="summary folder (default: <bag>_analysis beside the bag)")
    p.add_argument(
        "--electrical-quantity",
        default=None,
        help="SampleBlock quantity of the electrometer samples (default: the live "
        "node's, else voltage)",
    )
    d = CompareConfig()
    for name in field_names():
        kind = str if name in CHOICES else float
        help_ = BOUNDS[name][2] if name in BOUNDS else f"one of {', '.join(CHOICES[name])}"
        p.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=kind,
            default=None,
            help=f"{help_} (default {getattr(d, name)})",
        )
    return p


def _cls(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _reader(path: str):
    from leaf_bag.errors import BagError
    from leaf_bag.reader import BagReader

    try:
        return BagReader(path)
    except BagError as e:
        raise CompareError(f"cannot read bag {path}: {e}") from e


def recorded_config(path: str) -> dict | None:
    """The live compare_node's configuration from the bag's /compare/config (the last message),
    or None when the bag has none (recorded before it existed, or without compare_node)."""
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    reader = _reader(path)
    if CONFIG_TOPIC not in reader.topics:
        return None
    doc = None
    for bm in reader.messages([CONFIG_TOPIC]):
        try:
            doc = json.loads(deserialize_message(bm.data, String).data)
        except (ValueError, TypeError) as e:
            raise CompareError(
                f"bag {path}: {CONFIG_TOPIC} is not the comparison's JSON configuration: {e}"
            ) from e
    return doc


def config_from(recorded: dict | None, options: dict) -> tuple[CompareConfig, str, list[str]]:
    """(config, electrical quantity, description of where it came from): the recorded live
    configuration (fields this version does not know are ignored, missing ones default),
    options overriding it."""
    base, quantity, source = {}, "voltage", "defaults (the bag has no /compare/config)"
    if recorded is not None:
        known = set(field_names())
        base = {k: v for k, v in recorded.items() if k in known}
        quantity = recorded.get("electrical_quantity", quantity)
        source = f"the live comparison's, from the bag's {CONFIG_TOPIC}"
    over = {k: v for k, v in options.items() if v is not None and k != "electrical_quantity"}
    if options.get("electrical_quantity"):
        quantity = options["electrical_quantity"]
    cfg = CompareConfig().replace(**base).replace(**over)
    notes = [source] + ([f"overridden by options: {', '.join(sorted(over))}"] if over else [])
    return cfg, quantity, notes


def read_bag(path: str, cfg: CompareConfig, quantity: str = "voltage"):
    """(CompareData, recorded ComparisonMetrics list, the bag's problems, what the bag says
    about the inputs: its message counts, the recorder's losses, the live node's last
    /compare/intake) from the bag."""
    from rclpy.serialization import deserialize_message

    from leaf_bag.loss import from_custom_data

    reader = _reader(path)
    present = [t for t in TOPICS if t in reader.topics]
    if T.MODEL_STATE not in present or T.TRACKING_LEAVES not in present:
        raise CompareError(
            f"bag {path} lacks /model/state or /tracking/leaves (has: "
            f"{', '.join(sorted(reader.topics)) or 'no topics'}); nothing to "
            "compare"
        )
    classes = {t: _cls(reader.topics[t].type) for t in present if t != T.MODEL_STATE}
    data, recorded, intake = CompareData(), [], []
    add = {
        T.MODEL_CONTACTS: lambda m: ingest.add_model_contact(data, m),
        T.ELECTROMETER_EVENTS: lambda m: ingest.add_electrical_event(data, m),
        T.ELECTROMETER_SAMPLES: lambda m: ingest.add_sample_block(data, m, quantity),
        T.COMPARE_METRICS: recorded.append,
        MODEL_ELECTRICAL: lambda m: ingest.add_model_electrical(data, m),
        INTAKE_TOPIC: intake.append,
    }
    unreadable = unreadable_leaves = 0
    stamps: dict[str, list[int]] = {t: [] for t in present if t not in (INTAKE_TOPIC,)}
    for bm in reader.messages(present):
        if bm.topic in stamps:
            stamps[bm.topic].append(cdr_stamp_ns(bm.data) or 0)
        if bm.topic == T.MODEL_STATE:
            # the live node's raw intake, the same bytes -> the same floats (raw_state.py)
            try:
                ingest.add_model_raw(data, bm.data)
            except CompareError:
                unreadable += 1
            continue
        if bm.topic == T.TRACKING_LEAVES:  # raw too, as live
            try:
                ingest.add_tracked_leaves_raw(data, bm.data, cfg)
            except CompareError:
                unreadable_leaves += 1
            continue
        add[bm.topic](deserialize_message(bm.data, classes[bm.topic]))
    live = None
    if intake:
        try:
            live = json.loads(intake[-1].data)
        except ValueError:
            live = None
    inputs = {
        "bag_stamps": stamps,
        "recorder_loss": from_custom_data(reader.metadata.custom_data),
        "live": live,
        "unreadable_model_states": unreadable,
    }
    problems = list(reader.problems)
    if unreadable:
        problems.append(f"{unreadable} /model/state message(s) are not a readable HybridState")
    if unreadable_leaves:
        problems.append(
            f"{unreadable_leaves} /tracking/leaves message(s) are not a readable TrackedLeaves"
        )
    return data, recorded, problems, inputs


def _close(a, b) -> bool:
    if isinstance(b, str) or isinstance(a, str):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= REL_TOL * max(1.0, abs(a), abs(b))


def _nan(v) -> bool:
    return isinstance(v, float) and math.isnan(v)


def analyze(
    bag: str,
    cfg: CompareConfig,
    out: str | Path,
    quantity: str = "voltage",
    config_notes: list[str] | None = None,
    from_recorded_config: bool = False,
) -> dict:
    data, recorded, problems, inputs = read_bag(bag, cfg, quantity)
    windows, mismatched, compared, skipped = [], {}, 0, 0
    # of the skipped windows: the bag held more samples than the live node had (it lost or had
    # not yet received them), or fewer (the recorder lost them)
    bag_more = bag_fewer = 0
    inputs_differ: dict[str, int] = {}
    if recorded and not from_recorded_config:
        # an older bag without /compare/config: at least the live node's window and tolerance
        # travel in its messages
        cfg = cfg.replace(
            window_s=recorded[-1].window_s, event_tolerance_s=recorded[-1].event_match_tolerance_s
        )
    ctx = context(data, cfg, quantity)
    if recorded:
        for live in recorded:
            t_end = ingest.stamp_s(live.header)
            # T_e as the live node had it (what had arrived then decided it): T - lag is
            # exact, T and T_e being stamps within a factor 2 of each other; older bags
            # (no field) waited for the electrometer with the whole window: T_e = T
            t_elec = t_end - getattr(live, "electrical_lag_s", 0.0)
            # and the match source "auto" had chosen then, and where the model's episodes came
            # from (its events, or its gap before the first event had arrived; older bags:
            # decided here)
            src = getattr(live, "match_source", "") or None
            model_src = getattr(live, "model_episode_source", "") or None
            w = compute_window(
                data,
                t_end,
                cfg,
                ctx=ctx,
                t_end_electrical=t_elec,
                match_source=src,
                model_episode_source=model_src,
            )
            windows.append(w)
            if (w.samples_model, w.samples_measured) != (
                live.samples_model,
                live.samples_measured,
            ):
                skipped += 1  # the live node had not (yet) received all of that window
                more = (w.samples_model - live.samples_model) + (
                    w.samples_measured - live.samples_measured
                )
                bag_more += more > 0
                bag_fewer += more < 0
                continue
            compared += 1
            for name in MESSAGE_FIELDS:
                if name in LIVE_ONLY_FIELDS or not hasattr(live, name):
                    continue  # when the live node computed it / a field older bags lack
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
            # no live windows: T_e by the completeness rule on the whole recorded stream
            t_r = ingest.round_to_stamp(t)
            t_elec = ingest.round_to_stamp(electrical_end(data, t_r))
            windows.append(compute_window(data, t_r, cfg, ctx=ctx, t_end_electrical=t_elec))
            t += 1.0 / cfg.rate_hz
    rows, notes = compare_with_bag(
        inputs["live"],
        inputs["bag_stamps"],
        inputs["recorder_loss"],
        # the model's messages before its latest reset are dropped live and here alike
        {
            t: round(data.run_start_s * 1e9)
            for t in (T.MODEL_STATE, T.MODEL_CONTACTS, MODEL_ELECTRICAL)
        }
        if math.isfinite(data.run_start_s)
        else None,
    )
    if bag_more:
        notes.append(
            f"{bag_more} recorded window(s) skipped: the bag holds samples in them the live "
            "node did not have"
        )
    if bag_fewer:
        notes.append(
            f"{bag_fewer} recorded window(s) skipped: the live node had samples in them the "
            "bag lacks"
        )
    extra = {
        "bag": str(bag),
        "bag_problems": problems,
        "config_source": config_notes or [],
        "live_vs_offline": {
            "recorded_windows": len(recorded),
            "compared": compared,
            "skipped_sample_count_differs": skipped,
            "relative_tolerance": REL_TOL,
            "mismatched_fields": mismatched,
            "inputs_differ": inputs_differ,
            "equal": bool(recorded) and not mismatched,
            "skipped_bag_has_more": bag_more,
            "skipped_bag_has_fewer": bag_fewer,
            # what the live node took of each input beside what the bag holds, and every
            # difference in words: a whole run analyze cannot reproduce is explained here
            "inputs": rows,
            "inputs_notes": notes,
        },
    }
    paths = write_summary(
        out, data, cfg, windows, label=f"analyze {bag}", quantity=quantity, extra=extra
    )
    doc = json.loads(paths["json"].read_text())
    return {"paths": paths, "doc": doc, "run": whole_run(data, cfg, ctx)}


@cli_errors("analyze")
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        bag = Path(args.bag)
        recorded = recorded_config(str(bag))
        options = {n: getattr(args, n) for n in field_names()}
        options["electrical_quantity"] = args.electrical_quantity
        cfg, quantity, notes = config_from(recorded, options)
        out = Path(args.out) if args.out else bag.parent / f"{bag.stem or bag.name}_analysis"
        print(f"analyze: configuration: {'; '.join(notes)}", flush=True)
        res = analyze(str(bag), cfg, out, quantity, notes, recorded is not None)
    except CompareError as e:
        print(f"analyze: error: {e}", file=sys.stderr)
        return 2
    run, lv = res["run"], res["doc"]["live_vs_offline"]
    print(f"analyze: summary in {res['paths']['markdown'].parent}")
    if run:
        print(
            "  "
            + "  ".join(
                f"{k}={getattr(run, k):.4g}"
                if isinstance(getattr(run, k), float)
                else f"{k}={getattr(run, k)}"
                for k in HEADLINE
            )
        )
    if lv["recorded_windows"]:
        print(
            f"  live vs offline: {lv['compared']} windows compared "
            f"({lv['skipped_sample_count_differs']} skipped), "
            f"{'equal' if lv['equal'] else 'MISMATCH ' + str(lv['mismatched_fields'])} "
            f"within {REL_TOL:g} relative"
        )
    for note in lv["inputs_notes"]:
        print(f"  inputs: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
