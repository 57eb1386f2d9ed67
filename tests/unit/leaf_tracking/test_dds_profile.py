"""dds_profile: the image nodes point Fast DDS at the package's profile (bigger shared-memory
segment) unless the user chose a profile or another RMW."""

import xml.etree.ElementTree as ET

from leaf_tracking.dds_profile import profile_path, use_large_frame_profile

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def test_profile_is_found_and_sets_a_16_mb_segment():
    p = profile_path()
    assert p is not None and p.is_file()
    root = ET.parse(p).getroot()
    sizes = [int(e.text) for e in root.iter(NS + "segment_size")]
    assert sizes == [16 * 1024 * 1024]
    part = root.find(NS + "participant")
    assert part.get("is_default_profile") == "true"


def test_set_only_when_nobody_chose():
    env = {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    assert use_large_frame_profile(env) == profile_path()
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile_path())
    env = {}
    assert use_large_frame_profile(env) is not None  # Fast DDS is the default RMW
    for env in (
        {"FASTRTPS_DEFAULT_PROFILES_FILE": "/lab/mine.xml"},
        {"FASTDDS_DEFAULT_PROFILES_FILE": "/lab/mine.xml"},
        {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
    ):
        before = dict(env)
        assert use_large_frame_profile(env) is None and env == before


def test_udp_stays_on_loopback_unless_discovery_was_widened():
    def udp_allowlist(p):
        root = ET.parse(p).getroot()
        return [a.text for a in root.iter(NS + "address")]

    for rng in (None, "LOCALHOST", "OFF"):
        env = {} if rng is None else {"ROS_AUTOMATIC_DISCOVERY_RANGE": rng}
        assert udp_allowlist(use_large_frame_profile(env)) == ["127.0.0.1"]
    for rng in ("SUBNET", "SYSTEM_DEFAULT"):
        p = use_large_frame_profile({"ROS_AUTOMATIC_DISCOVERY_RANGE": rng})
        assert p.name == "fastdds_large_frames_subnet.xml" and udp_allowlist(p) == []
        root = ET.parse(p).getroot()
        assert [int(e.text) for e in root.iter(NS + "segment_size")] == [16 * 1024 * 1024]
