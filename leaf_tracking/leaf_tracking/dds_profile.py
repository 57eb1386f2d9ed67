"""The Fast DDS profile of the image nodes (config/fastdds_large_frames.xml): a 16 MB
shared-memory segment instead of Fast DDS's 512 kB, which holds a single 640x480 frame in
flight, so that at 900 fps a reader a frame late loses it. It must be in the environment before
rclpy.init() creates the participant; a profile the user set (FASTRTPS_DEFAULT_PROFILES_FILE or
FASTDDS_DEFAULT_PROFILES_FILE) or another RMW is left alone."""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

PROFILE = "fastdds_large_frames.xml"  # UDP on loopback only
PROFILE_SUBNET = "fastdds_large_frames_subnet.xml"  # UDP on every interface
_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def profile_name(env: MutableMapping[str, str] = os.environ) -> str:
    """Loopback unless the user widened discovery: the project keeps traffic on loopback by
    default (ros_ws/setup.bash sets LOCALHOST), and a transport list in a profile replaces the
    one rmw_fastrtps would restrict to 127.0.0.1."""
    wide = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").upper() in ("SUBNET", "SYSTEM_DEFAULT")
    return PROFILE_SUBNET if wide else PROFILE


def profile_path(name: str = PROFILE) -> Path | None:
    """The installed profile (share/leaf_tracking/config), else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory

        p = Path(get_package_share_directory("leaf_tracking")) / "config" / name
        if p.is_file():
            return p
    except (ImportError, LookupError):
        pass
    p = Path(__file__).resolve().parents[1] / "config" / name
    return p if p.is_file() else None


def use_large_frame_profile(env: MutableMapping[str, str] = os.environ) -> Path | None:
    """Point Fast DDS at the profile unless the user chose one; returns the path set."""
    if env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") not in (
        "rmw_fastrtps_cpp",
        "rmw_fastrtps_dynamic_cpp",
    ):
        return None
    if any(env.get(v) for v in _VARS):
        return None
    p = profile_path(profile_name(env))
    if p is not None:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(p)
    return p
