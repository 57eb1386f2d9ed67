"""The packages are what a real ROS 2 Jazzy colcon build expects (ros2 pkg create templates)."""

import ast
import configparser
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

ROOT = Path(__file__).resolve().parents[3]
PYTHON_PKGS = {
    "leaf_sim": ROOT / "leaf_sim",
    "leaf_tracking": ROOT / "leaf_tracking",
    "leaf_electrometer": ROOT / "leaf_electrometer",
    "leaf_lab": ROOT / "ros_ws" / "src" / "leaf_lab",
    "leaf_bag": ROOT / "ros_ws" / "src" / "leaf_bag",
    "leaf_common": ROOT / "ros_ws" / "src" / "leaf_common",
}


@pytest.mark.parametrize("name", sorted(PYTHON_PKGS))
def test_ament_python_layout(name):
    d = PYTHON_PKGS[name]
    pkg = parse_package(d / "package.xml")  # raises on invalid XML / schema violations
    pkg.validate()
    assert pkg.package_format == 3
    assert pkg.name == name
    assert [e.tagname for e in pkg.exports if e.tagname == "build_type"]
    assert next(e.content for e in pkg.exports if e.tagname == "build_type") == "ament_python"
    assert (d / "resource" / name).is_file(), "resource/<pkg> marker for the ament index"
    assert (d / name / "__init__.py").is_file()
    cfg = configparser.ConfigParser()
    cfg.read(d / "setup.cfg")
    # This is what puts executables where `ros2 run` looks (lib/<pkg>), as in the template.
    assert cfg["develop"]["script_dir"] == f"$base/lib/{name}"
    assert cfg["install"]["install_scripts"] == f"$base/lib/{name}"
    tree = ast.parse((d / "setup.py").read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert "package_name" in names


@pytest.mark.parametrize("name", ["leaf_sim", "leaf_tracking", "leaf_electrometer"])
def test_workspace_links_to_top_level_packages(name):
    link = ROOT / "ros_ws" / "src" / name
    assert link.is_symlink()
    assert link.resolve() == PYTHON_PKGS[name].resolve()


def test_interfaces_package_is_rosidl():
    d = ROOT / "ros_ws" / "src" / "leaf_interfaces"
    pkg = parse_package(d / "package.xml")
    pkg.validate()
    assert "rosidl_interface_packages" in [g.name for g in pkg.member_of_groups]
    cmake = (d / "CMakeLists.txt").read_text()
    listed = {
        line.strip().strip('"') for line in cmake.splitlines() if line.strip().startswith('"')
    }
    on_disk = {
        f"{p.parent.name}/{p.name}"
        for p in list((d / "msg").glob("*.msg")) + list((d / "srv").glob("*.srv"))
    }
    assert listed == on_disk, "every .msg/.srv file is generated, and only those"


def test_every_measurement_message_has_a_header():
    d = ROOT / "ros_ws" / "src" / "leaf_interfaces" / "msg"
    # Embedded parts of other messages (no own stamp) are the only exceptions.
    embedded = {"LeafState", "Marker", "LeafPose"}
    for f in d.glob("*.msg"):
        if f.stem in embedded:
            continue
        fields = [
            ln.split()[:2]
            for ln in f.read_text().splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")
        ]
        assert ["std_msgs/Header", "header"] in fields, f"{f.name} lacks std_msgs/Header header"
