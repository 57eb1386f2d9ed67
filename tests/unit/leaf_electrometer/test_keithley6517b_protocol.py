"""Protocol tests: the driver's exact SCPI traffic, replayed pair by pair (unused pairs fail)."""

import pytest

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.keithley6517b import Keithley6517B
from leaf_electrometer.protocol import DeadTransport, ProtocolAdapter

CONFIGURE_CHARGE = [
    ("*CLS", None),
    (":SYST:ZCH ON", None),
    (":SENS:FUNC 'CHAR'", None),
    (":SENS:CHAR:RANG 2e-09", None),
    (":SENS:CHAR:NPLC 0.01", None),
    (":SENS:CHAR:ADIS OFF", None),
    (":FORM:DATA ASC", None),
    (":FORM:ELEM READ,STAT,UNIT,TST,RNUM", None),
    (":SYST:TST:REL:RES", None),
    (":SYST:ZCH OFF", None),
    (":SYST:ERR?", '0,"No error"'),
]


def test_configure_charge_fixed_range():
    with ProtocolAdapter(CONFIGURE_CHARGE) as ad:
        Keithley6517B(ad).configure("charge", range_value=2e-9, nplc=0.01)


def test_configure_voltage_autorange_with_zero_correct():
    pairs = [
        ("*CLS", None),
        (":SYST:ZCH ON", None),
        (":SENS:FUNC 'VOLT'", None),
        (":SENS:VOLT:RANG:AUTO ON", None),
        (":SENS:VOLT:NPLC 1", None),
        (":SYST:ZCOR:ACQ", None),
        (":SYST:ZCOR ON", None),
        (":FORM:DATA ASC", None),
        (":FORM:ELEM READ", None),
        (":SYST:TST:REL:RES", None),
        (":SYST:ZCH OFF", None),
        (":SYST:ERR?", '0,"No error"'),
    ]
    with ProtocolAdapter(pairs) as ad:
        Keithley6517B(ad).configure("voltage", nplc=1, elements=["READ"], zero_correct=True)


def test_a_refusal_names_the_command():
    # the queue holds only numbers: on an error the commands are replayed one by one, each
    # followed by the queue, so that the message names the refused one
    ok = '0,"No error"'
    replay = []
    for cmd, _ in CONFIGURE_CHARGE[1:-1]:
        replay.append((cmd, None))
        if cmd.startswith(":SENS:CHAR:RANG"):
            replay.append((":SYST:ERR?", '-222,"Parameter data out of range"'))
        replay.append((":SYST:ERR?", ok))
    pairs = (
        CONFIGURE_CHARGE[:-1]
        + [(":SYST:ERR?", '-222,"Parameter data out of range"'), (":SYST:ERR?", ok)]
        + replay
    )
    with ProtocolAdapter(pairs) as ad:
        with pytest.raises(
            InstrumentError, match="':SENS:CHAR:RANG 2e-09' -> -222 Parameter data out of range"
        ):
            Keithley6517B(ad).configure("charge", range_value=2e-9, nplc=0.01)


def test_identity_other_than_6517b_is_refused_unless_allowed():
    with ProtocolAdapter([("*IDN?", "KEITHLEY INSTRUMENTS INC.,MODEL 2000,1234,A01")]) as ad:
        with pytest.raises(InstrumentError, match="MODEL 2000.*not a Keithley 6517B") as info:
            Keithley6517B(ad).check_identity()
        assert info.value.fatal
    with ProtocolAdapter([("*IDN?", "KEITHLEY INSTRUMENTS INC.,MODEL 2000,1234,A01")]) as ad:
        assert "2000" in Keithley6517B(ad).check_identity(allow_other_model=True)
    with ProtocolAdapter([("*IDN?", "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,1,A13")]) as ad:
        Keithley6517B(ad).check_identity()


def test_queries_and_charge_reading():
    pairs = [
        ("*IDN?", "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,1,A13"),
        (":SENS:FUNC?", '"CHAR"'),
        (":SENS:FUNC?", '"VOLT:DC"'),
        (":SYST:ZCH?", "1"),
        (":SENS:CHAR:NPLC?", "0.01"),
        (":READ?", "+8.876000E-10NCOUL,+0000001.250secs,+00007RDNG#"),
    ]
    with ProtocolAdapter(pairs) as ad:
        k = Keithley6517B(ad)
        assert k.id.startswith("KEITHLEY")
        assert k.function == "charge"
        assert k.function == "voltage"
        assert k.zero_check is True
        assert k.charge_nplc == pytest.approx(0.01)
        r = k.read()
        assert (r.value, r.timestamp_s, r.number) == (pytest.approx(8.876e-10), 1.25, 7)


def test_buffer_run():
    pairs = [
        (":ABOR", None),
        (":TRAC:CLE", None),
        (":TRAC:POIN 3", None),
        (":TRAC:FEED SENS", None),
        (":TRAC:FEED:CONT NEXT", None),
        (":TRIG:SOUR TIM", None),
        (":TRIG:TIM 0.002", None),
        (":TRIG:COUN 3", None),
        (":INIT", None),
        (":TRAC:POIN:ACT?", "3"),
        (
            ":TRAC:DATA?",
            "+1.0E-10NCOUL,+0.000secs,+00000RDNG#,+9.9E37OCOUL,+0.002secs,"
            "+00001RDNG#,+2.0E-10NCOUL,+0.004secs,+00002RDNG#",
        ),
    ]
    with ProtocolAdapter(pairs) as ad:
        k = Keithley6517B(ad)
        k.start_buffer(3, 0.002)
        assert k.buffer_count == 3
        readings, bad = k.buffer_data()
        assert bad == 0
        assert [r.flag for r in readings] == [0, 1, 0]


@pytest.mark.parametrize(
    "attr, value, words",
    [
        ("charge_range", 5e-6, "charge_range=5e-06 is outside the allowed range 0..2.1e-06"),
        ("voltage_nplc", 0.001, "voltage_nplc=0.001 is outside the allowed range 0.01..10"),
        ("buffer_points", 60000, "buffer_points=60000 is outside the allowed range 1..50000"),
        ("function", "temperature", "function='temperature' is not allowed"),
        ("zero_check", "yes", "zero_check='yes' must be True or False"),
        ("elements", ["TST"], "must contain READ"),
    ],
)
def test_validators_reject_with_reason_and_send_nothing(attr, value, words):
    with ProtocolAdapter([]) as ad:
        k = Keithley6517B(ad)
        with pytest.raises(InstrumentError) as info:
            setattr(k, attr, value)
        assert words in str(info.value)


def test_unused_pair_fails():
    ad = ProtocolAdapter([("*IDN?", "x"), ("*RST", None)])
    Keithley6517B(ad).id  # noqa: B018 - the query is the point
    with pytest.raises(AssertionError, match="1 pair\\(s\\) unused"):
        ad.assert_all_used()


def test_wrong_command_fails():
    ad = ProtocolAdapter([(":SYST:ZCH ON", None)])
    with pytest.raises(AssertionError, match="expected ':SYST:ZCH ON'"):
        Keithley6517B(ad).zero_check = False


def test_lost_link_is_flagged():
    with pytest.raises(InstrumentError) as info:
        Keithley6517B(DeadTransport()).read()
    assert info.value.link_lost
