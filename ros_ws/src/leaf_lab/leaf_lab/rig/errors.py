"""The exception type of the virtual rig (renderer, start-up sequence, virtual camera)."""


class RigError(ValueError):
    """A rig setting that cannot work: the message names it, its value and what is allowed."""
