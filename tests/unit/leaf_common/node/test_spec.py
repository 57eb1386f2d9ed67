"""The parameter table's one validator: what it accepts and the line it gives for a refusal."""

import math

import pytest

from leaf_common.node.spec import Param, ParamError, ParamTable

TABLE = ParamTable(
    "sim_node",
    {
        "wind_speed": Param(6.0, "mean wind speed U [m/s]", 0.0, 30.0, dynamic=True),
        "mu": Param(1.0, "mass factor [-]", 0.05, 5.0, dynamic=True),
        "seed": Param(0, "random seed", 0, 2**31 - 1),
        "wind_from": Param("tip", "side the wind arrives from", choices=("tip", "stem")),
        "resource": Param("GPIB0::27::INSTR", "VISA resource", choices=("GPIB*", "file:*")),
        "polarity": Param(-1, "sign at impact", choices=(-1, 1)),
        "direction_deg": Param(math.nan, "direction [deg]", -180.0, 180.0, nan_ok=True),
        "realtime": Param(True, "lock to the clock"),
        "markers": Param([], "NAME=X,Y", kind="str[]"),
        "gains": Param([1.0, 2.0], "gains [-]", 0.0, 10.0),
    },
)


def test_integer_for_a_float_parameter_is_accepted_as_float():
    assert TABLE.coerce("wind_speed", 6) == 6.0
    assert isinstance(TABLE.coerce("wind_speed", 6), float)
    assert TABLE.check("wind_speed", TABLE.coerce("wind_speed", 6)) is None
    assert TABLE.coerce("gains", [1, 2]) == [1.0, 2.0]
    assert TABLE.coerce("realtime", 1) == 1  # no bool from an int
    assert TABLE.coerce("seed", 3.0) == 3.0  # no int from a float


def test_out_of_range_names_parameter_value_and_bound():
    assert TABLE.check("wind_speed", 50.0) == "wind_speed=50.0 is outside 0..30"
    # an integer out of range is a range refusal, not a type error (-p mu:=100)
    assert TABLE.check("mu", TABLE.coerce("mu", 100)) == "mu=100.0 is outside 0.05..5"
    assert TABLE.check("gains", [1.0, 11.0]) == "gains=[1.0, 11.0] is outside 0..10"


def test_wrong_type_names_the_expected_type():
    assert TABLE.check("wind_speed", "fast") == (
        "wind_speed='fast' is a string; expected a number in 0..30"
    )
    assert TABLE.check("seed", 1.5) == (
        "seed=1.5 is a number; expected an integer in 0..2147483647"
    )
    assert TABLE.check("realtime", 1) == (
        "realtime=1 is an integer; expected a boolean (true/false)"
    )
    assert TABLE.check("markers", "a=1,2") == (
        "markers='a=1,2' is a string; expected a list of strings"
    )
    assert TABLE.check("polarity", True).startswith("polarity=True is a boolean")


def test_choices_prefixes_and_nan():
    assert TABLE.check("wind_from", "stem") is None
    assert TABLE.check("wind_from", "side") == "wind_from='side' is not allowed; one of tip, stem"
    assert TABLE.check("resource", "file:/x.csv") is None
    assert TABLE.check("resource", "COM3") == (
        "resource='COM3' is not allowed; one of GPIB*, file:*"
    )
    assert TABLE.check("polarity", 1) is None
    assert TABLE.check("polarity", 0) == "polarity=0 is not allowed; one of -1, 1"
    assert TABLE.check("direction_deg", math.nan) is None
    assert TABLE.check("mu", math.nan) == "mu=nan is not a number; allowed: 0.05..5"
    assert TABLE.check("direction_deg", 200.0) == "direction_deg=200.0 is outside -180..180 or NaN"


def test_read_only_while_running():
    assert TABLE.check("seed", 3, running=False) is None
    assert TABLE.check("seed", 3, running=True) == (
        "seed is read at start-up and cannot change while sim_node runs (asked 3); "
        "restart it with -p seed:=..."
    )
    assert TABLE.check("wind_speed", 3.0, running=True) is None


def test_unknown_keys_are_named_with_the_nearest_known_one():
    assert TABLE.unknown(["wind_sped", "use_sim_time", "qos_overrides./x.publisher.depth"]) == [
        "unknown parameter 'wind_sped' for sim_node; did you mean wind_speed?"
    ]
    assert TABLE.unknown(["zzz"]) == ["unknown parameter 'zzz' for sim_node"]


def test_bad_table_entries_are_refused():
    with pytest.raises(ParamError, match="cannot infer"):
        Param([], "no kind")
    with pytest.raises(ParamError, match="both lo and hi"):
        Param(1.0, "half a range", lo=0.0)


def test_bound_text_in_descriptions():
    assert TABLE["direction_deg"].bound_text() == "-180..180 or NaN"
    assert TABLE["wind_from"].bound_text() == "one of tip, stem"


def test_every_table_has_the_layers_executor_and_a_node_may_override_it():
    from leaf_common.node.spec import LAYER, executor_param

    assert TABLE["executor"] is LAYER["executor"] and TABLE["executor"].default == "events"
    assert "executor" not in TABLE.own() and "wind_speed" in TABLE.own()
    assert TABLE.check("executor", "fast") == (
        "executor='fast' is not allowed; one of events, single_threaded"
    )
    kept = ParamTable("n", {"executor": executor_param("single_threaded", why="a reason")})
    assert kept["executor"].default == "single_threaded" and "executor" in kept.own()
    assert kept["executor"].description.endswith("; here single_threaded only: a reason")
    assert kept.check("executor", "events") == (
        "executor='events' is not allowed; one of single_threaded"
    )
