"""Writing result files so that a crash never leaves half a file, and JSON stays strict.

Readers see either the old file or the whole new one: the text goes to a temporary file in
the same folder, is flushed to disk, and replaces the target with one rename.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

TEMP_PREFIX = ".tmp-"


def _read_umask() -> int:
    # os.umask can only be read by setting it; done once, at import, before any thread starts
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


UMASK = _read_umask()
FILE_MODE = 0o666 & ~UMASK
"""The mode ``open()`` gives a new file: result files are as readable as the CSVs beside them."""


@contextlib.contextmanager
def staged_file(path: Path):
    """``with staged_file(path) as temp:`` write ``temp`` (beside ``path``, of its suffix); it replaces ``path`` at the end.

    A failure in the block leaves ``path`` as it was and no temporary file.
    """
    path = Path(path)
    fd, temp_name = tempfile.mkstemp(dir=path.parent, prefix=TEMP_PREFIX, suffix=path.suffix)
    os.close(fd)
    try:
        yield Path(temp_name)
        os.chmod(temp_name, FILE_MODE)
        os.replace(temp_name, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp_name)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    path = Path(path)
    temp_name = None
    try:
        fd, temp_name = tempfile.mkstemp(dir=path.parent, prefix=TEMP_PREFIX, suffix=path.suffix)
        # mkstemp makes the file 0600, private to its owner; the results are meant to be shared
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(temp_name, path)
    except BaseException as exc:
        if temp_name is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(temp_name)
        if isinstance(exc, OSError):
            raise named(exc, path) from None
        raise
    _fsync_dir(path.parent)


def named(exc: OSError, path: Path) -> OSError:
    """``exc`` naming ``path`` where it names no file or one of the files written aside (a full disk names none)."""
    if exc.errno is None or (exc.filename is not None and TEMP_PREFIX not in Path(exc.filename).name):
        return exc
    return OSError(exc.errno, exc.strerror, str(path))


def _fsync_dir(folder: Path) -> None:
    # The rename itself is only durable once the directory entry is on disk.
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def finite_json(value: Any) -> Any:
    """``value`` with NaN and infinities as None (JSON null), numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json_atomic(path: Path, data: Any) -> None:
    """``data`` as strict JSON (NaN becomes null) at ``path``, atomically."""
    write_text_atomic(path, json.dumps(finite_json(data), indent=2, allow_nan=False) + "\n")
