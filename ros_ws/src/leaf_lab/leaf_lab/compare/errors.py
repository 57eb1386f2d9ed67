"""The one exception type of the comparison subsystem."""


class CompareError(ValueError):
    """A bad comparison input or parameter; the message names what, the value, what is allowed."""
