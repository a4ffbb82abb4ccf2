"""Errors that rvq reports to a user as one line.

Everything a user can get wrong (a config key, a file, an action) raises a subclass of
:class:`RvqError`; the command-line interface prints its message and exits with code 2.
What the operating system refuses (a full disk, a read-only folder, a name too long) is not
rvq's bug either: :func:`reporting` turns it into a :class:`PathError` that names the path and
what was being done.
"""

import contextlib
import errno
from pathlib import Path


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


class PathError(RvqError):
    """A file or folder could not be read or written; the message names the path, what was being done and why."""


def os_failure(exc: OSError, doing: str, path: "str | Path") -> PathError:
    """``exc`` as one line: ``cannot DOING PATH: REASON`` (and the file it struck, when not PATH itself)."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    where = exc.filename if exc.filename is not None and str(exc.filename) != str(path) else None
    if where is not None and ".tmp-" in str(where):
        where = None  # a file rvq writes aside and renames: the user knows only ``path``
    text = f"cannot {doing} {path}: {reason}" + (f" ({where})" if where is not None else "")
    return PathError(" ".join(text.splitlines()))


@contextlib.contextmanager
def reporting(doing: str, path: "str | Path"):
    """An OSError in the block as os_failure's PathError; rvq's own errors pass as they are."""
    try:
        yield
    except OSError as exc:
        raise os_failure(exc, doing, path) from None


WRITE_ERRNOS = frozenset(getattr(errno, name) for name in ("ENOSPC", "EFBIG", "EROFS", "EDQUOT")
                         if hasattr(errno, name))
"""What only a write is refused with: a full disk, a file too large, a read-only file system, a quota."""


def operation_of(exc: OSError) -> str:
    """What an OSError that no step named was doing, as far as its errno tells."""
    return "write" if exc.errno in WRITE_ERRNOS else "open"
