"""Parameters of the leaf_tracking nodes as data (leaf_common.node.spec): default, description,
range or choices, whether it changes while running. No rclpy."""

from __future__ import annotations

from leaf_common.node.spec import Param, ParamTable

TRACKER = ParamTable(
    "tracker_node",
    {
        "config": Param("", "marker configuration YAML (docs/tracking.md); '' = use markers"),
        "markers": Param([], "markers as NAME=X,Y [px] when no config is given", kind="str[]"),
        "radius_px": Param(4.0, "marker radius for the markers parameter [px]", 1.0, 50.0),
        "polarity": Param(
            "dark", "marker polarity for the markers parameter", choices=("dark", "bright")
        ),
        "fps": Param(0.0, "the camera's true frame rate [Hz]; 0 = the config's fps", 0.0, 1e6),
        "source": Param(
            "", "video file or image folder to read; '' = subscribe /camera/image_raw"
        ),
        "realtime": Param(
            True, "read the source at its true rate (false: as fast as possible)", dynamic=True
        ),
        "loop": Param(
            False,
            "with source: start again at its end (false: the node exits 0 once "
            "the source is done)",
            dynamic=True,
        ),
        "min_snr": Param(
            0.0,
            "contrast / pixel noise a marker needs in the first frame and to be "
            "re-found; 0 = the config's tracking.min_snr (default 1.5)",
            0.0,
            100.0,
        ),
        "frame_id": Param("camera", "header.frame_id of frames read from a source"),
        "wait_for_subscribers_s": Param(
            0.0,
            "with source: wait up to this long for a subscriber "
            "of /tracking/markers before reading [s]",
            0.0,
            600.0,
        ),
        "wait_for_config_s": Param(
            0.0,
            "wait up to this long for the config file to appear (a "
            "virtual camera writes it at start-up) [s]",
            0.0,
            600.0,
        ),
        "image_queue_depth": Param(
            100,
            "frames of /camera/image_raw that may wait while one is "
            "tracked (sensor-data QoS, best-effort, with a deeper queue that "
            "absorbs scheduling hiccups at 900 fps) [frames]",
            1,
            10000,
        ),
        "pacing": Param(
            True,
            "live intake: when frames come faster than they are tracked, skip them "
            "evenly (never long runs) instead of falling behind (leaf_tracking/pacing.py)",
        ),
        "pacing_headroom": Param(
            0.8,
            "pacing: track at most this fraction of the rate the measured cost per frame "
            "allows (the rest drains a backlog) [-]",
            0.05,
            1.0,
        ),
        "joint_states_rate_hz": Param(
            50.0,
            "/tracking/joint_states (display only: RViz, robot_state_publisher; nothing in the "
            "suite reads it) at about this rate: every round(fps / this)-th frame; 0 = none "
            "(markers and leaves go out for every frame) [Hz]",
            0.0,
            100000.0,
            dynamic=True,
        ),
        "publish_debug_image": Param(False, "publish /tracking/debug_image", dynamic=True),
        "debug_every_n": Param(
            10, "publish the debug image every n-th frame", 1, 100000, dynamic=True
        ),
        "diagnostics_period_s": Param(1.0, "period of /diagnostics [s]", 0.1, 60.0),
    },
)

CAMERA = ParamTable(
    "camera_node",
    {
        "source": Param("", "video file or image folder to publish (required)"),
        "fps": Param(
            900.0, "the camera's true frame rate [Hz] (stamps are k/fps apart)", 0.001, 1e6
        ),
        "loop": Param(
            False,
            "start again at the end of the source (false: the node exits 0 once "
            "the source is done)",
            dynamic=True,
        ),
        "frame_id": Param("camera", "header.frame_id of the images"),
        "preload_mb": Param(
            0.0,
            "decode the whole source into memory first, up to this size [MB], "
            "and publish from there (a decoder slower than fps); 0 = decode while "
            "publishing",
            0.0,
            1e6,
        ),
        "diagnostics_period_s": Param(1.0, "period of /diagnostics [s]", 0.1, 60.0),
    },
)
