"""Output files that are either complete or absent (no rclpy).

Every command-line tool that writes results writes each file under a temporary name in the
same folder and renames it when it is complete, so an interrupted or failed run never leaves a
file that looks complete (a rename within one file system is atomic). An output that cannot be
written raises ``OutputError`` naming the path and the reason; the tools print it as one line
and exit with code 2 (``cli_errors``).

    with atomic_open(out / "sweep.csv", "w", newline="") as fh:   # a file object
        fh.write(...)
    with atomic_path(out / "fig.png") as tmp:                    # for writers that take a name
        fig.savefig(tmp)
    write_text(out / "summary.json", text)
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from leaf_common.errors import CommonError

EXIT_OUTPUT = 2  # the tools' exit code for bad input, an unwritable output included


class OutputError(CommonError):
    """An output file or folder that cannot be written: the message names it and says why."""


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def output_dir(path: str | os.PathLike) -> Path:
    """Create the folder ``path`` (and its parents) if needed; OutputError if impossible."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output folder {path}: {_why(exc)}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into output folder {path}: permission denied")
    return path


def check_output_dir(path: str | os.PathLike) -> Path:
    """Whether ``output_dir(path)`` will work, tried now and undone (folders it had to create
    are removed again): for tools that compute a long time before they write."""
    path = Path(path)
    missing = []
    p = path
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    output_dir(path)
    for created in missing:  # deepest first
        try:
            created.rmdir()
        except OSError:
            break
    return path


def temporary_name(path: Path) -> Path:
    """Hidden, unique per process, same folder and suffix (writers infer formats from it)."""
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


def partial_name(path: Path) -> Path:
    """Where an interrupted write is kept when asked to (a name that does not look complete)."""
    return path.with_name(path.name + ".partial")


@contextmanager
def atomic_path(
    path: str | os.PathLike, fsync: bool = True, keep_partial: bool = False
) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` by name; renamed to ``path`` when the block
    ends without an exception. Otherwise the temporary file is removed, or with
    ``keep_partial`` kept as ``<path>.partial`` (what was written up to the failure)."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    if not path.parent.is_dir():
        raise OutputError(f"cannot write {path}: folder {path.parent} does not exist")
    tmp = temporary_name(path)
    done = False
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"cannot write {path}: the writer produced no file")
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
        done = True
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {_why(exc)}") from None
    finally:
        if not done and tmp.exists():
            if keep_partial:
                os.replace(tmp, partial_name(path))
            else:
                tmp.unlink(missing_ok=True)


@contextmanager
def atomic_open(
    path: str | os.PathLike,
    mode: str = "w",
    fsync: bool = True,
    keep_partial: bool = False,
    **kwargs: Any,
) -> Iterator[IO]:
    """``open(path, mode)`` on a temporary name, renamed to ``path`` once closed without an
    exception (``keep_partial``: see ``atomic_path``). ``mode`` is "w", "wb", "x" or "xb"
    ("x": OutputError if ``path`` exists)."""
    path = Path(path)
    if mode.strip("tb") not in ("w", "x"):
        raise ValueError(f"atomic_open: mode {mode!r} is not a write mode (w, wb, x, xb)")
    if "x" in mode and path.exists():
        raise OutputError(f"cannot write {path}: it exists already (nothing is overwritten)")
    with atomic_path(path, fsync=False, keep_partial=keep_partial) as tmp:
        try:
            fh = open(tmp, mode.replace("x", "w"), **kwargs)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {_why(exc)}") from None
        with fh:
            yield fh
            fh.flush()
            if fsync:
                os.fsync(fh.fileno())


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    with atomic_open(path, "w", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def cli_errors(prog: str) -> Callable[[Callable[..., int]], Callable[..., int]]:
    """Decorate a tool's ``main``: an OutputError becomes one line on stderr and exit code 2
    (``prog: error: cannot write ...``), never a traceback."""

    def wrap(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def run(*args: Any, **kwargs: Any) -> int:
            try:
                return main(*args, **kwargs)
            except OutputError as exc:
                print(f"{prog}: error: {exc}", file=sys.stderr)
                return EXIT_OUTPUT

        return run

    return wrap
