"""The verbs' numeric options refuse bad values with argparse's one line and exit code 2."""

from __future__ import annotations

import argparse

import pytest

from leafwind_ros2.arg_types import int_at_least, positive_float


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ros2 topic hz")
    p.add_argument("--window", type=int_at_least(1))
    p.add_argument("--rate", type=positive_float)
    return p


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--window", "0"], "argument --window: 0 must be >= 1"),
        (["--window", "2.5"], "argument --window: '2.5' is not an integer"),
        (["--rate", "0"], "argument --rate: 0 must be > 0"),
        (["--rate", "nan"], "argument --rate: nan must be > 0"),
        (["--rate", "fast"], "argument --rate: 'fast' is not a number"),
    ],
)
def test_a_bad_value_is_one_line_and_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        _parser().parse_args(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"ros2 topic hz: error: {message}"


def test_good_values_pass_through():
    ns = _parser().parse_args(["--window", "1", "--rate", "0.5"])
    assert (ns.window, ns.rate) == (1, 0.5)
