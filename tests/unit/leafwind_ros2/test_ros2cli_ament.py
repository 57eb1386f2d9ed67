"""Package index lookups and the `ros2 pkg` / `ros2 run` error paths, on a fake prefix."""

import pytest

from leafwind_ros2 import ament
from leafwind_ros2.errors import CliError
from leafwind_ros2.main import main
from leafwind_ros2.verb_run import command


def test_packages_and_executables(fake_prefix, capsys):
    assert ament.package_names() == ["alpha", "beta"]
    assert ament.executables("alpha") == ["other", "run_me"]
    assert ament.executables("beta") == []
    assert main(["pkg", "executables"]) == 0
    assert capsys.readouterr().out == "alpha other\nalpha run_me\n"
    assert main(["pkg", "prefix", "beta"]) == 0
    assert capsys.readouterr().out == f"{fake_prefix}\n"


def test_run_command_passes_arguments_unchanged(fake_prefix):
    argv = ["x", "--ros-args", "-p", "a:=1", "--", "-h"]
    cmd = command("alpha", "run_me", argv, prefix="nice -n 5")
    assert cmd == ["nice", "-n", "5", str(fake_prefix / "lib" / "alpha" / "run_me"), *argv]


def test_unknown_executable_lists_the_valid_ones(fake_prefix, capsys):
    assert main(["run", "alpha", "nope"]) == 1
    err = capsys.readouterr().err
    assert "No executable 'nope' found in package 'alpha'" in err
    assert "other, run_me" in err
    with pytest.raises(CliError, match="data.txt"):  # exists but is not executable
        ament.find_executable("alpha", "data.txt")


def test_unknown_package_is_named(fake_prefix, capsys):
    assert main(["run", "gamma", "x"]) == 1
    assert "Package 'gamma' not found" in capsys.readouterr().err


def test_bad_ros_args_fail_before_exec(fake_prefix, capsys):
    assert main(["run", "alpha", "run_me", "--ros-args", "-p", "oops"]) == 1
    assert "Invalid --ros-args param 'oops'" in capsys.readouterr().err


def test_bag_without_recorder_says_so(monkeypatch, capsys):
    from leafwind_ros2 import verb_bag

    monkeypatch.setattr(verb_bag, "BAG_CLI", "leaf_lab.no_such_bag_module.cli")
    assert main(["bag", "info", "x"]) == 1
    assert "ros2 bag is not available yet" in capsys.readouterr().err


def test_bag_dispatches_to_the_recorder_cli(tmp_path, monkeypatch, capsys):
    from leafwind_ros2 import verb_bag

    (tmp_path / "fake_bag_cli.py").write_text(
        "def main(argv):\n    print('got', argv)\n    return 3\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(verb_bag, "BAG_CLI", "fake_bag_cli")
    assert main(["bag", "play", "-r", "2", "my_bag"]) == 3
    assert capsys.readouterr().out == "got ['play', '-r', '2', 'my_bag']\n"


def test_run_parser_keeps_everything_after_the_executable():
    from leafwind_ros2.main import build_parser

    args = build_parser().parse_args(
        [
            "run",
            "--prefix",
            "gdb -ex run --args",
            "alpha",
            "run_me",
            "-h",
            "--prefix",
            "x",
            "--ros-args",
            "-p",
            "a:=1",
        ]
    )
    assert (args.prefix, args.package_name, args.executable_name) == (
        "gdb -ex run --args",
        "alpha",
        "run_me",
    )
    assert args.argv == ["-h", "--prefix", "x", "--ros-args", "-p", "a:=1"]
