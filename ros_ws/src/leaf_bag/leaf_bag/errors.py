"""The one exception type of the bag subsystem."""


class BagError(ValueError):
    """A bag or a bag option is unusable; the message names the file, what is wrong, the value.

    Raised for missing, empty, truncated or non-MCAP files, unknown message types, output paths
    that already exist and invalid options. Subclasses ``ValueError`` so that argument checks
    read naturally at call sites.
    """
