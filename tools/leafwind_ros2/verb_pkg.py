"""``ros2 pkg list | executables [PKG] | prefix PKG [--share] | xml PKG [-t TAG]``."""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET

from . import ament
from .errors import CliError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pkg", help="Various package related sub-commands")
    verbs = p.add_subparsers(dest="pkg_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available packages")
    lst.set_defaults(func=_list)
    exe = verbs.add_parser("executables", help="Output a list of package specific executables")
    exe.add_argument("package_name", nargs="?", help="Name of the ROS package")
    exe.add_argument(
        "--full-path", action="store_true", help="Output the full path of executables"
    )
    exe.set_defaults(func=_executables)
    pre = verbs.add_parser("prefix", help="Output the prefix path of a package")
    pre.add_argument("package_name", help="Name of the ROS package")
    pre.add_argument("--share", action="store_true", help="Show share directory for the package")
    pre.set_defaults(func=_prefix)
    xml = verbs.add_parser("xml", help="Output the XML of the package manifest or a specific tag")
    xml.add_argument("package_name", help="The package name")
    xml.add_argument("-t", "--tag", help="The XML tag to output (e.g. 'version')")
    xml.set_defaults(func=_xml)


def _list(args: argparse.Namespace) -> int:
    for name in ament.package_names():
        print(name)
    return 0


def _executables(args: argparse.Namespace) -> int:
    pkgs = [args.package_name] if args.package_name else ament.package_names()
    for pkg in pkgs:
        for exe in ament.executables(pkg):
            if args.full_path:
                print(ament.find_executable(pkg, exe))
            else:
                print(f"{pkg} {exe}")
    return 0


def _prefix(args: argparse.Namespace) -> int:
    print(
        ament.package_share(args.package_name)
        if args.share
        else ament.package_prefix(args.package_name)
    )
    return 0


def manifest_text(path: str, tag: str | None) -> str:
    """The manifest as ElementTree re-serialises it (no declaration, comments dropped), or the
    text of every ``tag`` element, one a line; as ros2pkg prints them."""
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise CliError(f"Package XML manifest '{path}' is not valid XML: {exc}") from None
    if tag is None:
        text = ET.tostring(tree.getroot(), encoding="unicode")
        return text if text.endswith("\n") else text + "\n"
    elements = tree.getroot().findall(tag)
    if not elements:
        raise CliError("XML tag not found", prefix=False)
    return "".join(f"{e.text}\n" for e in elements)


def _xml(args: argparse.Namespace) -> int:
    try:
        share = ament.package_share(args.package_name)
    except CliError:
        raise CliError("Package not found", prefix=False) from None
    path = share / "package.xml"
    if not path.is_file():
        raise CliError("Package XML manifest not found", prefix=False)
    print(manifest_text(str(path), args.tag), end="")
    return 0
