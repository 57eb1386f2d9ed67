"""Parameters of the leaf_tracking nodes, declared once from a table (name, default,
description, range/choices) and validated in one on-set callback whose reason names the
parameter, the value and the bound."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)

# name: (default, description, (lo, hi) | tuple of choices | None, changeable while running)
TABLES: dict[str, dict[str, tuple[Any, str, Any, bool]]] = {
    "tracker": {
        "config": ("", "marker configuration YAML (docs/tracking.md); '' = use markers", None,
                   False),
        "markers": (["", ], "markers as NAME=X,Y [px] when no config is given", None, False),
        "radius_px": (4.0, "marker radius for the markers parameter [px]", (1.0, 50.0), False),
        "polarity": ("dark", "marker polarity for the markers parameter", ("dark", "bright"),
                     False),
        "fps": (0.0, "the camera's true frame rate [Hz]; 0 = the config's fps", (0.0, 1e6),
                False),
        "source": ("", "video file or image folder to read; '' = subscribe /camera/image_raw",
                   None, False),
        "realtime": (True, "read the source at its true rate (false: as fast as possible)",
                     None, True),
        "frame_id": ("camera", "header.frame_id of frames read from a source", None, False),
        "wait_for_subscribers_s": (0.0, "with source: wait up to this long for a subscriber "
                                   "of /tracking/markers before reading [s]", (0.0, 600.0),
                                   False),
        "wait_for_config_s": (0.0, "wait up to this long for the config file to appear (a "
                              "virtual camera writes it at start-up) [s]", (0.0, 600.0), False),
        "image_queue_depth": (100, "frames of /camera/image_raw that may wait while one is "
                              "tracked (sensor-data QoS, best-effort, with a deeper queue that "
                              "absorbs scheduling hiccups at 900 fps) [frames]", (1, 10000),
                              False),
        "executor": ("events", "rclpy executor: events (rclpy.experimental EventsExecutor, less "
                     "overhead per frame) or single_threaded", ("events", "single_threaded"),
                     False),
        "joint_states_every_n": (1, "publish /tracking/joint_states for every n-th frame "
                                 "(markers and leaves go out for every frame)", (1, 100000),
                                 True),
        "publish_debug_image": (False, "publish /tracking/debug_image", None, True),
        "debug_every_n": (10, "publish the debug image every n-th frame", (1, 100000), True),
        "diagnostics_period_s": (1.0, "period of /diagnostics [s]", (0.1, 60.0), False),
    },
    "camera": {
        "source": ("", "video file or image folder to publish (required)", None, False),
        "fps": (900.0, "the camera's true frame rate [Hz] (stamps are k/fps apart)",
                (0.001, 1e6), False),
        "loop": (False, "start again at the end of the source", None, True),
        "frame_id": ("camera", "header.frame_id of the images", None, False),
        "preload_mb": (0.0, "decode the whole source into memory first, up to this size [MB], "
                       "and publish from there (a decoder slower than fps); 0 = decode while "
                       "publishing", (0.0, 1e6), False),
        "diagnostics_period_s": (1.0, "period of /diagnostics [s]", (0.1, 60.0), False),
    },
}


def _descriptor(default: Any, text: str, bound: Any, dynamic: bool) -> ParameterDescriptor:
    d = ParameterDescriptor(description=text, read_only=False)
    if isinstance(bound, tuple) and len(bound) == 2 and not isinstance(bound[0], str):
        if isinstance(default, float):
            d.floating_point_range = [FloatingPointRange(from_value=bound[0], to_value=bound[1])]
        else:
            d.integer_range = [IntegerRange(from_value=bound[0], to_value=bound[1], step=1)]
    elif isinstance(bound, tuple):
        d.additional_constraints = f"one of {', '.join(bound)}"
    if isinstance(default, list):
        d.type = ParameterType.PARAMETER_STRING_ARRAY
    if not dynamic:
        d.additional_constraints = (d.additional_constraints + "; " if
                                    d.additional_constraints else "") + "read at start-up"
    return d


def check(table: dict[str, tuple[Any, str, Any, bool]], name: str, value: Any,
          running: bool) -> str | None:
    """Reason the value is refused, or None."""
    if name not in table:
        return None
    default, _text, bound, dynamic = table[name]
    if running and not dynamic:
        return f"{name} is read at start-up; restart the node to change it (asked {value!r})"
    if isinstance(bound, tuple) and len(bound) == 2 and not isinstance(bound[0], str):
        if not bound[0] <= value <= bound[1]:
            return f"{name}={value} is outside {bound[0]}..{bound[1]}"
    elif isinstance(bound, tuple) and value not in bound:
        return f"{name}={value!r} is not one of {', '.join(bound)}"
    return None


def declare_all(node, which: str) -> Callable[[str], Any]:
    """Declare the table's parameters on node (validated on set); returns a getter."""
    table = TABLES[which]
    state = {"running": False}

    def on_set(params) -> SetParametersResult:
        for p in params:
            reason = check(table, p.name, p.value, state["running"])
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    for name, (default, text, bound, dynamic) in table.items():
        node.declare_parameter(name, default, _descriptor(default, text, bound, dynamic))
    state["running"] = True

    def get(name: str) -> Any:
        v = node.get_parameter(name).value
        return [s for s in v if s] if isinstance(v, list | tuple) else v

    return get
