"""Habits fixed by files: the licence every package.xml names is in the tree, CI lints."""

import hashlib
from pathlib import Path

from catkin_pkg.package import parse_package

ROOT = Path(__file__).resolve().parents[3]
# md5 of the Apache License 2.0 text as the ASF distributes it (LICENSE-2.0.txt, 202 lines)
APACHE_2_MD5 = "3b83ef96387f14655fc854ddc3c6bd57"


def test_license_file_is_the_apache_2_text_the_packages_name():
    assert hashlib.md5((ROOT / "LICENSE").read_bytes()).hexdigest() == APACHE_2_MD5
    for xml in sorted(ROOT.glob("*/package.xml")) + sorted(ROOT.glob("ros_ws/src/*/package.xml")):
        assert [str(lic) for lic in parse_package(xml).licenses] == ["Apache-2.0"], xml


def test_ci_runs_ruff_and_the_readme_test_command():
    lines = [
        ln.strip()
        for ln in (ROOT / ".ci" / "run").read_text().splitlines()
        if ln.strip() and not ln.startswith("#")
    ]
    ruff = [i for i, ln in enumerate(lines) if ln.endswith('/bin/ruff" check .')]
    test = [i for i, ln in enumerate(lines) if ln == "./leafwind test"]
    assert ruff and test and ruff[0] < test[0], lines
