"""The ament resource index: packages, their prefixes, executables and share files.

Same lookup as ament_index_python / ros2pkg: every entry of AMENT_PREFIX_PATH in order, the
first prefix with ``share/ament_index/resource_index/packages/<pkg>`` wins.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .errors import CliError

_INDEX = Path("share") / "ament_index" / "resource_index"


def prefixes() -> list[Path]:
    """AMENT_PREFIX_PATH entries; the venv prefix when unset (the wheels install there)."""
    raw = os.environ.get("AMENT_PREFIX_PATH", "")
    entries = [Path(p) for p in raw.split(os.pathsep) if p]
    return entries or [Path(sys.prefix)]


def resources(resource_type: str) -> dict[str, Path]:
    """Names registered under ``resource_type`` mapped to the first prefix that has them."""
    found: dict[str, Path] = {}
    for prefix in prefixes():
        folder = prefix / _INDEX / resource_type
        if not folder.is_dir():
            continue
        for entry in folder.iterdir():
            if not entry.name.startswith(".") and entry.is_file():
                found.setdefault(entry.name, prefix)
    return found


def package_names() -> list[str]:
    return sorted(resources("packages"))


def package_prefix(pkg: str) -> Path:
    prefix = resources("packages").get(pkg)
    if prefix is None:
        raise CliError(
            f"Package '{pkg}' not found (AMENT_PREFIX_PATH has "
            f"{len(prefixes())} entries; did you source ros_ws/setup.bash?)"
        )
    return prefix


def package_share(pkg: str) -> Path:
    return package_prefix(pkg) / "share" / pkg


def executables(pkg: str) -> list[str]:
    """Executable files under ``<prefix>/lib/<pkg>`` (recursive, dot-dirs skipped), sorted."""
    lib = package_prefix(pkg) / "lib" / pkg
    names: list[str] = []
    if lib.is_dir():
        for root, dirs, files in os.walk(lib):
            dirs[:] = [d for d in dirs if not d.startswith(".")]
            for name in files:
                path = Path(root) / name
                if os.access(path, os.X_OK):
                    names.append(name)
    return sorted(names)


def find_executable(pkg: str, exe: str) -> Path:
    lib = package_prefix(pkg) / "lib" / pkg
    matches: list[Path] = []
    if lib.is_dir():
        for root, dirs, files in os.walk(lib):
            dirs[:] = [d for d in dirs if not d.startswith(".")]
            if exe in files and os.access(Path(root) / exe, os.X_OK):
                matches.append(Path(root) / exe)
    if not matches:
        valid = executables(pkg)
        listing = ", ".join(valid) if valid else "(none)"
        raise CliError(
            f"No executable '{exe}' found in package '{pkg}'; its executables are: {listing}"
        )
    if len(matches) > 1:
        raise CliError(
            f"Multiple executables '{exe}' found in package '{pkg}': "
            + ", ".join(str(m) for m in matches)
        )
    return matches[0]


def interface_file(type_name: str) -> tuple[str, str, str, Path]:
    """``pkg/msg/Name`` or ``pkg/Name`` -> (pkg, kind, Name, path of the .msg/.srv/.action)."""
    parts = type_name.strip("/").split("/")
    if len(parts) == 3:
        pkg, kind, name = parts
        kinds = [kind]
    elif len(parts) == 2:
        pkg, name = parts
        kinds = ["msg", "srv", "action"]
    else:
        raise CliError(
            f"Invalid interface type '{type_name}': expected 'pkg/msg/Name', "
            "'pkg/srv/Name', 'pkg/action/Name' (or 'pkg/Name')"
        )
    share = package_share(pkg)
    for kind in kinds:
        if kind not in ("msg", "srv", "action"):
            raise CliError(
                f"Invalid interface kind '{kind}' in '{type_name}': allowed are msg, srv, action"
            )
        path = share / kind / f"{name}.{kind}"
        if path.is_file():
            return pkg, kind, name, path
    raise CliError(f"Unknown interface '{type_name}' (no {name}.{'|'.join(kinds)} in {share})")


def interfaces_by_package() -> dict[str, dict[str, list[str]]]:
    """{pkg: {'msg': ['pkg/msg/Name', ...], 'srv': [...], 'action': [...]}} of every package
    with a ``rosidl_interfaces`` index entry (entries with '_' are hidden, as rosidl_runtime_py
    hides them; ``.idl`` and ``.msg``/``.srv``/``.action`` lines name the same interface)."""
    out: dict[str, dict[str, list[str]]] = {}
    for pkg, prefix in sorted(resources("rosidl_interfaces").items()):
        text = (prefix / _INDEX / "rosidl_interfaces" / pkg).read_text()
        kinds: dict[str, set[str]] = {"msg": set(), "srv": set(), "action": set()}
        for line in text.splitlines():
            entry = line.strip()
            kind, _, fname = entry.partition("/")
            stem, _, ext = fname.rpartition(".")
            if kind in kinds and "_" not in entry and ext in ("idl", kind):
                kinds[kind].add(f"{pkg}/{kind}/{stem}")
        out[pkg] = {k: sorted(v) for k, v in kinds.items()}
    return out


def interfaces() -> dict[str, list[str]]:
    """All interfaces of the index as {'msg': ['pkg/msg/Name', ...], 'srv': [...], ...}."""
    out: dict[str, list[str]] = {"msg": [], "srv": [], "action": []}
    for kinds in interfaces_by_package().values():
        for kind, names in kinds.items():
            out[kind] += names
    return {k: sorted(v) for k, v in out.items()}
