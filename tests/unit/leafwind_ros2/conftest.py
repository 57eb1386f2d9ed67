"""A fake ament prefix (index markers + executables) so the CLI can be tested without ROS."""

import os

import pytest


@pytest.fixture
def fake_prefix(tmp_path, monkeypatch):
    """Packages 'alpha' (executables run_me, other, not executable data.txt) and 'beta'."""
    prefix = tmp_path / "prefix"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    for pkg in ("alpha", "beta"):
        (index / pkg).write_text("")
        (prefix / "share" / pkg / "launch").mkdir(parents=True)
    lib = prefix / "lib" / "alpha"
    lib.mkdir(parents=True)
    for name in ("run_me", "other"):
        exe = lib / name
        exe.write_text('#!/bin/sh\necho "$0 $@"\n')
        exe.chmod(0o755)
    (lib / "data.txt").write_text("not executable")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix) + os.pathsep + str(tmp_path / "empty"))
    return prefix
