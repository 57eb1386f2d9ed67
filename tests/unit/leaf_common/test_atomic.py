"""leaf_common.atomic: outputs complete or absent; unwritable paths one clear error."""

from __future__ import annotations

import pytest

from leaf_common.atomic import (
    OutputError,
    atomic_open,
    atomic_path,
    cli_errors,
    output_dir,
    write_text,
)


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if ".tmp" in p.name)


def test_complete_or_absent(tmp_path):
    target = tmp_path / "out.csv"
    with atomic_open(target, "w", newline="") as fh:
        fh.write("a,b\n")
        assert not target.exists()  # only the temporary name while writing
    assert target.read_text() == "a,b\n"
    with pytest.raises(RuntimeError):
        with atomic_open(target, "w") as fh:
            fh.write("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "a,b\n" and not _leftovers(tmp_path)  # the old file stays
    with pytest.raises(OutputError, match="exists already"):
        with atomic_open(target, "x"):
            pass
    write_text(tmp_path / "s.json", "{}")
    assert (tmp_path / "s.json").read_text() == "{}"


def test_check_output_dir_leaves_no_trace(tmp_path):
    from leaf_common.atomic import check_output_dir

    check_output_dir(tmp_path / "a" / "b")
    assert not (tmp_path / "a").exists()
    with pytest.raises(OutputError, match="cannot create output folder /proc/forbidden"):
        check_output_dir("/proc/forbidden")


def test_keep_partial(tmp_path):
    target = tmp_path / "tracks.csv"
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(target, "w", keep_partial=True) as fh:
            fh.write("frame 1\n")
            raise KeyboardInterrupt
    assert not target.exists() and (tmp_path / "tracks.csv.partial").read_text() == "frame 1\n"


def test_writers_that_take_a_name(tmp_path):
    fig = tmp_path / "fig.png"
    with atomic_path(fig) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"png")
    assert fig.read_bytes() == b"png"
    with pytest.raises(OutputError, match="produced no file"):
        with atomic_path(tmp_path / "none.png"):
            pass
    assert not (tmp_path / "none.png").exists() and not _leftovers(tmp_path)


@pytest.mark.parametrize(
    "make",
    [
        lambda: output_dir("/proc/forbidden"),
        lambda: atomic_open("/nonexistent/x.csv").__enter__(),
        lambda: write_text("/proc/forbidden.txt", "x"),
    ],
)
def test_unwritable_outputs_are_one_clear_error(make):
    with pytest.raises(OutputError, match=r"^cannot (create output folder|write) /"):
        make()


def test_cli_errors_is_one_line_and_exit_2(capsys):
    @cli_errors("track")
    def main(argv=None):
        with atomic_open("/nonexistent/x.csv"):
            pass
        return 0

    assert main() == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("track: error: cannot write /nonexistent/x.csv")
