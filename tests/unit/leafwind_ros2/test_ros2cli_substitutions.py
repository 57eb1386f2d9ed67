"""$(...) substitutions of YAML launch files."""

import pytest

from leafwind_ros2.errors import CliError
from leafwind_ros2.substitutions import Context, evaluate


@pytest.fixture
def ctx(tmp_path):
    return Context({"rate": "2.5", "ns": "rig", "inner": "rate"}, tmp_path / "x.launch.yaml")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("plain text", "plain text"),
        ("$(var rate)", "2.5"),
        ("/$(var ns)/camera_$(var rate)", "/rig/camera_2.5"),
        ("$(var $(var inner))", "2.5"),
        ("$(eval '$(var rate) * 2')", "5.0"),
        ("$(eval 'round(pi, 2)' )", "3.14"),  # value converters as the real eval has them
        ("$(eval 'float($(var rate))')", "2.5"),
        ("$(eval '__import__(\"os\")' )", None),  # no imports: error below
        ("$(env LW_TEST_UNSET_VAR fallback)", "fallback"),
        ("$(env LW_TEST_UNSET_VAR 'two words')", "two words"),
        ("$(optenv LW_TEST_UNSET_VAR)", ""),
        ("$(env LW_TEST_SET_VAR)", "hello"),
    ],
)
def test_evaluate(ctx, monkeypatch, text, expected):
    monkeypatch.delenv("LW_TEST_UNSET_VAR", raising=False)
    monkeypatch.setenv("LW_TEST_SET_VAR", "hello")
    if expected is None:
        with pytest.raises(CliError, match="failed"):
            evaluate(text, ctx)
    else:
        assert evaluate(text, ctx) == expected


def test_dirname_and_find_pkg_share(ctx, fake_prefix):
    assert evaluate("$(dirname)/cfg.yaml", ctx) == f"{ctx.path.parent}/cfg.yaml"
    assert evaluate("$(find-pkg-share beta)/launch", ctx) == f"{fake_prefix}/share/beta/launch"
    with pytest.raises(CliError, match="Package 'nope' not found"):
        evaluate("$(find-pkg-share nope)", ctx)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("$(var missing)", "Launch argument 'missing' used in '$(var missing)' has no value"),
        ("$(var rate", "Unterminated substitution"),
        ("$(eval '1 + )", "Unterminated quote"),
        ("$(bogus x)", "Unknown substitution '$(bogus ...)'"),
        ("$(var a b)", "takes 1 argument(s), got 2"),
        ("$(env LW_TEST_UNSET_VAR)", "Environment variable 'LW_TEST_UNSET_VAR'"),
    ],
)
def test_errors_say_what_and_where(ctx, monkeypatch, text, fragment):
    monkeypatch.delenv("LW_TEST_UNSET_VAR", raising=False)
    with pytest.raises(CliError) as info:
        evaluate(text, ctx)
    assert fragment in str(info.value)
