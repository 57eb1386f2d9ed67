"""The exception type of the shared cores."""


class CommonError(ValueError):
    """A bad argument to a shared core: the message says what, which value and what is allowed."""
