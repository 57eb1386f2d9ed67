"""Package boundaries, read from the sources: every import is declared in the importing
package's package.xml, no import cycle between packages, and rclpy / message types only in the
node side (nodes, message conversion, the bag CLIs that deserialize) -- never in a core module.

The walk sees every ``import`` statement, also those inside functions (a lazy import is still
a dependency)."""

from __future__ import annotations

import ast
import fnmatch
import re
import sys
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

ROOT = Path(__file__).resolve().parents[3]
PACKAGES = {
    "leaf_common": ROOT / "ros_ws" / "src" / "leaf_common",
    "leaf_bag": ROOT / "ros_ws" / "src" / "leaf_bag",
    "leaf_sim": ROOT / "leaf_sim",
    "leaf_tracking": ROOT / "leaf_tracking",
    "leaf_electrometer": ROOT / "leaf_electrometer",
    "leaf_lab": ROOT / "ros_ws" / "src" / "leaf_lab",
}
# DESIGN.md: leaf_interfaces and leaf_common at the bottom, leaf_lab on top.
BOTTOM = {"leaf_interfaces": set(), "leaf_common": {"leaf_interfaces"}}
TOP = "leaf_lab"

# ROS packages imported by name (their package.xml key is the same name).
ROS = {
    "rclpy",
    "std_msgs",
    "sensor_msgs",
    "diagnostic_msgs",
    "rcl_interfaces",
    "builtin_interfaces",
    "rosgraph_msgs",
    "std_srvs",
    "leaf_interfaces",
    "ament_index_python",
}
MESSAGES = ROS - {"rclpy", "ament_index_python"}
# Third-party module -> package.xml key (rosdep's python3-* names; the PyPI wheels are pinned
# in requirements.txt).
THIRD_PARTY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "cv2": "python3-opencv",
    "av": "python3-av",
    "tifffile": "python3-tifffile",
    "pyvisa": "python3-pyvisa",
    "mcap": "python3-mcap",
    "mcap_ros2": "python3-mcap-ros2-support",
    "lz4": "python3-lz4",
    "zstandard": "python3-zstandard",
    "tqdm": "python3-tqdm",
    "distributed": "python3-distributed",
    "dask": "python3-dask",
    "foxglove": "python3-foxglove-sdk",
    "websockets": "python3-websockets",
    "psutil": "python3-psutil",
    "PIL": "python3-pil",
    "rosbags": "python3-rosbags",
}
# Declared although no module imports it, with the reason.
RUNTIME_ONLY = {
    "leaf_electrometer": {"python3-pyvisa-py"},  # pyvisa loads its '@py' backend by name
}
# The node side: modules that may import rclpy or message types.
NODE_SIDE = [
    "*_node.py",  # the nodes
    "leaf_common/node/*",  # the node layer
    "*/ros_convert.py",
    "*/node_msgs.py",
    "*/image_msgs.py",
    "*/bag_ros.py",  # msg <-> core
    "leaf_bag/intake.py",  # the recorder's own wait set over its subscriptions
    "*/live_view.py",  # the Foxglove relay node
    "*/analyze.py",
    "*/drop_cli.py",  # CLIs deserializing bag messages (rclpy.serialization)
]


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Import):
            out |= {a.name.split(".")[0] for a in n.names}
        elif isinstance(n, ast.ImportFrom) and n.level == 0 and n.module:
            out.add(n.module.split(".")[0])
    return out


def launch_packages(pkg: str) -> set[str]:
    """Packages whose executables the package's launch files start (a run-time dependency)."""
    out = set()
    for f in (PACKAGES[pkg] / "launch").glob("*.launch.yaml"):
        out |= set(re.findall(r"\bpkg:\s*\"?([A-Za-z_]\w*)", f.read_text()))
    return out - {pkg}


def sources(pkg: str) -> list[Path]:
    return sorted((PACKAGES[pkg] / pkg).rglob("*.py"))


def module_imports(pkg: str) -> dict[Path, set[str]]:
    return {f: imports_of(f) for f in sources(pkg)}


def dependency_key(module: str) -> str | None:
    """package.xml key of an imported top-level module; None for the standard library."""
    if module in sys.stdlib_module_names or module == "__future__":
        return None
    if module in ROS or module in PACKAGES:
        return module
    if module in THIRD_PARTY:
        return THIRD_PARTY[module]
    raise AssertionError(f"import of {module!r}: add it to THIRD_PARTY (and requirements.txt)")


def declared(pkg: str) -> set[str]:
    p = parse_package(PACKAGES[pkg] / "package.xml")
    return {d.name for d in p.exec_depends + p.build_export_depends}


def package_graph(imports: dict[str, dict[Path, set[str]]]) -> dict[str, set[str]]:
    known = set(PACKAGES) | {"leaf_interfaces"}
    return {
        pkg: {m for mods in files.values() for m in mods if m in known} - {pkg}
        for pkg, files in imports.items()
    }


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle as [a, b, ..., a], or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := visit(n)):
            return c
    return None


def is_node_side(path: Path) -> bool:
    rel = path.as_posix()
    return any(
        fnmatch.fnmatch(rel, "*/" + pat) or fnmatch.fnmatch(path.name, pat) for pat in NODE_SIDE
    )


IMPORTS = {pkg: module_imports(pkg) for pkg in PACKAGES}


@pytest.mark.parametrize("pkg", sorted(PACKAGES))
def test_every_import_is_declared_in_package_xml(pkg):
    have = declared(pkg)
    missing = {p: f"{pkg}/launch" for p in launch_packages(pkg) if p not in have}
    for f, mods in IMPORTS[pkg].items():
        for m in mods:
            key = dependency_key(m)
            if key and key != pkg and key not in have:
                missing.setdefault(key, f.relative_to(ROOT).as_posix())
    assert not missing, f"{pkg}/package.xml lacks " + ", ".join(
        f"<exec_depend>{k}</exec_depend> (imported by {where})"
        for k, where in sorted(missing.items())
    )


@pytest.mark.parametrize("pkg", sorted(PACKAGES))
def test_nothing_declared_that_is_not_imported(pkg):
    used = {dependency_key(m) for mods in IMPORTS[pkg].values() for m in mods} - {None}
    used |= launch_packages(pkg)
    phantom = {
        d
        for d in declared(pkg)
        if (d.startswith(("python3-", "leaf_")))
        and d not in used
        and d not in RUNTIME_ONLY.get(pkg, set())
    }
    assert not phantom, f"{pkg}/package.xml declares {sorted(phantom)} but nothing imports it"


def test_no_import_cycle_between_packages():
    graph = package_graph(IMPORTS)
    assert find_cycle(graph) is None, f"import cycle: {' -> '.join(find_cycle(graph))}"
    for pkg, allowed in BOTTOM.items():
        assert graph.get(pkg, set()) <= allowed, (
            f"{pkg} is at the bottom but imports {sorted(graph[pkg] - allowed)}"
        )
    users = [p for p, deps in graph.items() if TOP in deps]
    assert not users, f"{TOP} is on top, yet {users} import it"


def test_the_cycle_check_finds_a_cycle():
    # the check itself: a graph with leaf_common importing leaf_sim back
    graph = package_graph(IMPORTS)
    graph["leaf_common"] = graph["leaf_common"] | {"leaf_sim"}
    graph["leaf_sim"] = graph["leaf_sim"] | {"leaf_common"}
    cycle = find_cycle(graph)
    assert cycle and cycle[0] == cycle[-1] and {"leaf_common", "leaf_sim"} <= set(cycle)
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


@pytest.mark.parametrize("pkg", sorted(PACKAGES))
def test_core_modules_do_not_import_rclpy_or_messages(pkg):
    bad = {
        f.relative_to(ROOT).as_posix(): sorted(mods & ({"rclpy"} | MESSAGES))
        for f, mods in IMPORTS[pkg].items()
        if mods & ({"rclpy"} | MESSAGES) and not is_node_side(f)
    }
    assert not bad, f"core modules importing rclpy or message types: {bad}"
