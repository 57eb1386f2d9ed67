"""The one exception type of leaf_tracking."""


class TrackingError(ValueError):
    """Bad tracking input (configuration, frame, source): the message says what, which value,
    and what is allowed."""
