"""The one exception type of the ros2 command."""

from __future__ import annotations


class CliError(Exception):
    """A user-facing failure: the message says what was wrong, the value and what is allowed.

    ``main()`` prints it to stderr (without a traceback) and exits with ``exit_code``:
    ``ros2 <command>: message``, or the message alone with ``prefix=False`` where the real
    ros2cli prints a message of its own for the same failure (scripts may look for it).
    """

    def __init__(self, message: str, exit_code: int = 1, prefix: bool = True) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.prefix = prefix
