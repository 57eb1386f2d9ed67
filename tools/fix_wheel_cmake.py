"""Rewrite the build-machine include paths baked into the ROS wheels' exported CMake files.

The ros-jazzy-* wheels are built in a manylinux container; their
``share/*/cmake/*Export.cmake`` files name that container's Python and numpy include
directories (``/opt/python/cp3XX-cp3XX/...``). ``rosidl_generate_interfaces`` then fails
to find ``Python.h``. Pointing them at this interpreter's include dirs fixes the build.
Idempotent: files already rewritten are left alone.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

PY_INC = re.compile(r"/opt/python/cp3\d+-cp3\d+t?/include/python3\.\d+t?")
NP_INC = re.compile(
    r"/opt/python/cp3\d+-cp3\d+t?/lib/python3\.\d+t?/site-packages/numpy/"
    r"(_core|core)/include"
)


def main(prefix: str) -> int:
    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    if not Path(py_inc, "Python.h").exists():
        print(
            f"fix_wheel_cmake: Python.h not found in {py_inc}; install the Python headers "
            "(apt-get install python3-dev)",
            file=sys.stderr,
        )
        return 1
    changed = 0
    for path in Path(prefix, "share").glob("*/cmake/*.cmake"):
        text = path.read_text()
        new = NP_INC.sub(np_inc, PY_INC.sub(py_inc, text))
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"fix_wheel_cmake: rewrote include paths in {changed} CMake files under {prefix}/share")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix))
