"""Tab completion through argcomplete, as bash asks for it (the protocol of
register-python-argcomplete: _ARGCOMPLETE, COMP_LINE, COMP_POINT), on a fake ament prefix."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parents[3] / "tools"
RUN = (
    f"import sys; sys.path.insert(0, {str(TOOLS)!r}); from leafwind_ros2.main import main; main()"
)

pytest.importorskip("argcomplete")


def complete(line: str, tmp_path: Path) -> list[str]:
    out = tmp_path / "completions"
    env = dict(
        os.environ,
        _ARGCOMPLETE="1",
        COMP_LINE=line,
        COMP_POINT=str(len(line)),
        _ARGCOMPLETE_STDOUT_FILENAME=str(out),
    )
    res = subprocess.run(
        [sys.executable, "-c", RUN], env=env, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    return out.read_text().split("\v") if out.read_text() else []


def test_verbs_packages_executables_and_types(fake_prefix, tmp_path):
    assert complete("ros2 pa", tmp_path) == ["param "]
    assert complete("ros2 run al", tmp_path) == ["alpha "]
    # executables of the package already typed (data.txt is not executable)
    exes = complete("ros2 run alpha ", tmp_path)
    assert {"run_me", "other"} <= set(exes) and "data.txt" not in exes
    index = fake_prefix / "share" / "ament_index" / "resource_index" / "rosidl_interfaces"
    index.mkdir(parents=True)
    index.joinpath("alpha").write_text("msg/Beat.idl\nmsg/Beat.msg\nsrv/Reset.idl\n")
    assert complete("ros2 topic pub /x alpha/msg/B", tmp_path) == ["alpha/msg/Beat "]
    assert complete("ros2 interface show alpha/", tmp_path) == [
        "alpha/msg/Beat",
        "alpha/srv/Reset",
    ]
    assert complete("ros2 topic echo --cs", tmp_path) == ["--csv "]
