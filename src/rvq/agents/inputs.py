"""What a command agent accepts from its caller: the checks and conversions of act / update / reset inputs,
and of the folders its callbacks and logger write to.

The steps read their arrays as declared (rvq.compiled.agent.entries): a wrong shape or type would be
read as the right one, so everything a user hands over is checked here first, and refused with
a ConfigError of one line that names the argument, its expected shape and what came instead.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from rvq.errors import ConfigError, PathError, reporting

F32, F64, BOOL = np.dtype(np.float32), np.dtype(np.float64), np.dtype(np.bool_)

# The fast paths compare dtypes by identity first: an array made here has numpy's one object for a
# native dtype, and ``is`` costs less than ==; an unpickled array has an equal one of its own.


def is_dtype(dtype: np.dtype, native: np.dtype) -> bool:
    return dtype is native or dtype == native


def bool_flags(flags: Any, shape: tuple[int]) -> bool:
    """Whether ``flags`` is already what a batched step takes: a bool array of ``shape``."""
    return type(flags) is np.ndarray and is_dtype(flags.dtype, BOOL) and flags.shape == shape


def describe(value: Any) -> str:
    """``value`` for an error message: small ones as they are, an array by its shape and type, not its numbers."""
    if isinstance(value, np.ndarray) and value.size > 8:
        return f"an array of shape {value.shape} ({value.dtype})"
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= 120 else f"{text[:100]}... ({type(value).__name__})"


def _flag_values(v: np.ndarray) -> bool:
    # booleans, or integers that are all 0 or 1: a string "False" or a float is not a flag
    return v.dtype.kind == "b" or (v.dtype.kind in "iu" and bool(np.all((v == 0) | (v == 1))))


def batch_input(value: Any, shape: tuple[int, ...], dtype: np.dtype, name: str,
                also: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a C-contiguous array of ``dtype`` and exactly ``shape`` (one row or entry per stream).

    Numbers for float arrays (no strings, no complex numbers), flags for bool ones. Nothing is
    reshaped but from the one other shape ``also`` that means the same (``(N,)`` for ``(N, 1)``), so a
    transposed action or a (2, 2) batch of rewards for four streams is refused.
    """
    try:
        v = np.asarray(value)
    except (TypeError, ValueError):
        v = None
    if v is not None and also is not None and v.shape == also:
        v = v.reshape(shape)
    if v is not None and v.shape == shape and (
            _flag_values(v) if dtype == BOOL else v.dtype.kind in "biuf" and not np.ma.isMaskedArray(value)):
        return np.ascontiguousarray(v, dtype=dtype)
    what = "booleans" if dtype == BOOL else "numbers"
    raise ConfigError(f"a batched update of {shape[0]} streams needs {name} as {what} of shape {shape}, "
                      f"got {describe(value)}")


def scalar_flag(value: Any, name: str) -> bool:
    """A single transition's ``terminated`` or ``truncated``: a bool (numpy's too, or 0 / 1, or an array of one)."""
    if isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "biu":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer)) and value in (0, 1)):
        return bool(value)
    raise ConfigError(f"{name} must be a bool for a single transition, got {describe(value)}")


def reset_mask(which: Any, sizes: set[int]) -> np.ndarray:
    """``reset(which)``'s mask: one boolean per stream of a batch, of one of the ``sizes`` under way (if any)."""
    try:
        w = np.asarray(which)
    except (TypeError, ValueError):
        w = None
    if (w is not None and w.ndim == 1 and w.shape[0] > 0 and _flag_values(w)
            and (not sizes or w.shape[0] in sizes)):
        return np.ascontiguousarray(w, dtype=BOOL)
    streams = f"for batches of {' or '.join(map(str, sorted(sizes)))}" if sizes else "N"
    raise ConfigError(f"reset(which) takes one boolean per stream ({streams}), got {describe(which)}")


def same_setting(a: Any, b: Any) -> bool:
    """Whether two values of a config field mean the same: ``[3, 3]`` and ``(3, 3)``, or an array and its tuple."""
    if a is None or b is None:
        return a is b
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except (TypeError, ValueError):
        return False


def is_env(value: Any) -> bool:
    """A Gymnasium environment (or anything shaped like one): its spaces, reset and step."""
    return all(hasattr(value, name) for name in ("observation_space", "action_space", "reset", "step"))


def is_space(value: Any) -> bool:
    return hasattr(value, "shape") and hasattr(value, "sample") and hasattr(value, "contains")


def box_space(space: Any, what: str) -> spaces.Box:
    """``space`` if it is a 1-D Gymnasium Box; refused in one line otherwise."""
    if not isinstance(space, spaces.Box):
        kind = type(space).__name__
        raise ConfigError(f"{what} space must be a Box, got {kind}: rvq's agents aggregate boxes only")
    if len(space.shape) != 1:
        fix = ("wrap the environment in gymnasium.wrappers.FlattenObservation" if what == "observation"
               else "rvq cuts a 1-D action box into commands")
        raise ConfigError(f"{what} space must be 1-D, got shape {space.shape}: {fix}")
    return space


def reward_number(reward: Any) -> float:
    """A reward as a float; TypeError or ValueError where it is not a number (float("1.5") would read a string,
    and a bool is a flag passed in the reward's place)."""
    if isinstance(reward, (str, bytes, bool, np.bool_)):
        raise TypeError(f"a reward must be a number, got {type(reward).__name__}")
    return float(reward)


def folder_to_make(path: str | Path, what: str) -> Path:
    """``path``, a folder made at the first write: refused in one line now where a file stands there."""
    path = Path(path)
    standing = next((p for p in (path, *path.parents) if p.exists()), None)  # what the first write would meet
    if standing is not None and not standing.is_dir():
        if standing != path:
            raise PathError(f"{what} {path} cannot be made: {standing} is a file, not a folder")
        raise PathError(f"{what} {path} is a file, not a folder: give the path of a folder (made if missing)")
    return path


def make_folder(path: Path) -> None:
    """``path`` and its parents made, an OSError as a one-line PathError."""
    with reporting("make the folder", path):
        path.mkdir(parents=True, exist_ok=True)
