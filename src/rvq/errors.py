"""Errors that rvq reports to a user as one line.

Everything a user can get wrong (a config key, a file, an action) raises a subclass of
:class:`RvqError`; the command-line interface prints its message and exits with code 2.
Anything else escaping is a bug in rvq and keeps its traceback.
"""


class RvqError(Exception):
    """A problem with the user's input, reported as a one-line message."""


class ConfigError(RvqError, ValueError):
    """A configuration value or key is invalid; the message names the field."""


class UnknownKeyError(ConfigError):
    """A config key that the config does not have; the message names it and where every key is listed."""


class CheckpointError(RvqError):
    """An agent or results file is missing, corrupt or does not match."""


class ActionError(RvqError, ValueError):
    """An action given to an environment is malformed (NaN, infinite, wrong shape)."""


class NumericError(RvqError, ArithmeticError):
    """Learning produced a number that is not finite (an overflowing reward or value); the message names the table."""
