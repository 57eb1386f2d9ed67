"""The one exception type of the leaf_sim subsystem."""


class ModelError(ValueError):
    """A bad model input or an impossible model request; the message names what, value, allowed."""
