"""The error of a malformed env spec (its own module so that spec helpers can raise it)."""


class EnvSpecError(ValueError):
    """A malformed env spec; the message names the file and quotes the bad value."""
