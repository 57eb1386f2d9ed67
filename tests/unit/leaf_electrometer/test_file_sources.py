"""CSV/TSV sources: parsing, errors naming file/line/value, replay, acquisition from a file."""

import time

import numpy as np
import pytest

from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.file_sources import FileSource, read_table
from leaf_electrometer.gap_sources import CsvGap, parse_gap_spec


def test_csv_with_header_and_tsv(tmp_path):
    a = tmp_path / "a.csv"
    a.write_text("time_s,value_V\n# scope export\n0.0,1.5\n0.001,2.5\n")
    b = tmp_path / "b.tsv"
    b.write_text("0\t-1e-9\n0.5\t3e-9\n1.0\t4e-9\n")
    t, v = read_table(a)
    assert t.tolist() == [0.0, 0.001] and v.tolist() == [1.5, 2.5]
    t, v = read_table(b)
    assert v.tolist() == [-1e-9, 3e-9, 4e-9]


@pytest.mark.parametrize(
    "text, words",
    [
        ("0,1\n0.1,x\n", ":2: expected 'time, value' numbers, got '0.1,x'"),
        ("0,1\n0.1,2\n0.1,3\n", "time must increase; row 3 has t=0.1 after t=0.1"),
        ("time,value\n", "holds no (time, value) rows"),
    ],
)
def test_bad_files(tmp_path, text, words):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InstrumentError) as info:
        read_table(p)
    assert words in str(info.value)


def test_missing_file():
    with pytest.raises(InstrumentError, match="does not exist"):
        read_table("/nonexistent/x.csv")


def test_replay_blocks_cover_the_file(tmp_path):
    p = tmp_path / "q.csv"
    t = np.arange(1000) * 1e-3
    np.savetxt(p, np.column_stack([t, np.sin(t)]), delimiter=",")
    src = FileSource(p, block_size=300, realtime=False)
    blocks = list(src.blocks())
    assert [b.first_index for b in blocks] == [0, 300, 600, 900]
    assert np.concatenate([b.values for b in blocks]) == pytest.approx(np.sin(t))
    assert src.period_s == pytest.approx(1e-3)


def test_acquisition_from_a_file_detects_the_recorded_events(tmp_path):
    # a recorded charge trace with 4 steps (+0.9 nC, -0.9 nC, ...) at known times
    fs = 500.0
    t = np.arange(0, 2.0, 1 / fs)
    q = np.zeros_like(t)
    for k, tk in enumerate([0.3, 0.7, 1.1, 1.5]):
        q += (0.9e-9 if k % 2 == 0 else -0.9e-9) * (t >= tk)
    q += np.random.default_rng(5).normal(0, 3e-12, t.size)
    p = tmp_path / "charge.csv"
    np.savetxt(p, np.column_stack([t, q]), delimiter=",", header="t,Q", comments="")
    acq = Acquisition(
        AcquisitionConfig(resource=f"file:{p}", function="charge", points=100, realtime=False)
    ).start()
    deadline = time.monotonic() + 20
    while acq.running and time.monotonic() < deadline:
        time.sleep(0.02)
    events = []
    while not acq.blocks.empty():
        events += acq.blocks.get()[1]
    assert [e.kind for e in events] == ["separation", "impact", "separation", "impact"]
    assert [e.time_s for e in events] == pytest.approx([0.3, 0.7, 1.1, 1.5], abs=0.005)
    assert [abs(e.charge_c) for e in events] == pytest.approx([0.9e-9] * 4, rel=0.02)


def test_gap_file_and_specs(tmp_path):
    p = tmp_path / "gap.csv"
    p.write_text("t,gap_m\n0,0\n1,1e-3\n2,0\n")
    g = CsvGap(p)
    assert g(np.array([0.5, 2.5, 3.0])) == pytest.approx([0.5e-3, 0.5e-3, 1e-3])  # looped
    assert parse_gap_spec("flap:freq_hz=5,amp_m=2e-3")(np.array([0.05])) > 0
    with pytest.raises(InstrumentError, match="unknown key 'speed'"):
        parse_gap_spec("flap:speed=3")
    with pytest.raises(InstrumentError, match="expected 'flap:...' or 'file:<path>'"):
        parse_gap_spec("sine:1")
