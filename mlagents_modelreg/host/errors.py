"""The one exception type the host raises for problems it can explain."""


class HostError(Exception):
    """A problem with the served environment or the protocol, worded for the user.

    The host logs the message as is (no traceback) and exits with a non-zero code.
    """
