"""The one exception type of the ros2 command."""

from __future__ import annotations


class CliError(Exception):
    """A user-facing failure: the message says what was wrong, the value and what is allowed.

    ``main()`` prints it (without a traceback) and exits with ``exit_code``.
    """

    def __init__(self, message: str, exit_code: int = 1) -> None:
        super().__init__(message)
        self.exit_code = exit_code
