"""The agent file: an ``.npz`` of an agent's tables and a JSON description, no pickles.

:func:`write_agent_file` writes one atomically (CommandAgent.save), :func:`read_agent_file`
reads and checks one on its own (its version, its keys, its tables' recorded shapes), and
:func:`fill_tables` copies its tables into a freshly built agent's, checking that they are the
ones that agent has (rvq.agents.base.build_from_file). Anything corrupt or mismatched is a
CheckpointError; a table that is not finite is refused on the way out and on the way in.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents.config import MAX_TABLE_ENTRIES
from rvq.errors import CheckpointError, NumericError, PathError, reporting
from rvq.files import staged_file

FORMAT_VERSION = 2
"""2 records the agent's role (``master``, ``slave``, ``robot``) and its tables' shapes; 1 did not."""
READABLE_VERSIONS = (1, 2)
MAX_META_BYTES = 1 << 20
"""The largest description an agent file may hold (rvq writes a few KiB)."""
REQUIRED_KEYS = ("kind", "config", "obs_low", "obs_high", "act_low", "act_high")


MAY_HOLD_NEG_INF = ("srrv_r_max", "srrv_gate")
"""The tables where -inf is a legal entry (an SRRV record, or its gate's mean, before its first reward); in any other it is an overflow."""


def table_not_finite(table: np.ndarray, name: str) -> bool:
    """Whether the table ``name`` holds a number a learnt table may not: NaN, or an infinity (-inf where MAY_HOLD_NEG_INF allows it)."""
    if name in MAY_HOLD_NEG_INF:
        return bool(np.isnan(table).any() or np.isposinf(table).any())
    return not bool(np.isfinite(table).all())


def overflowed_table(arrays: dict[str, np.ndarray]) -> str | None:
    """The name of the first of an agent's tables (``agent.arrays()``) that is not finite (table_not_finite), or None."""
    return next((name for name, table in arrays.items() if table_not_finite(table, name)), None)


def write_agent_file(path: str | Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Write ``meta`` (the description, which gains the format's version and the shapes) and ``arrays``."""
    path = Path(path)
    name = overflowed_table(arrays)
    if name is not None:
        raise NumericError(f"cannot save {path}: the agent's '{name}' table holds NaN or an infinity "
                           "(a reward or value overflowed)")
    meta = {"format_version": FORMAT_VERSION, **meta,
            "shapes": {name: list(table.shape) for name, table in arrays.items()}}
    if not path.name or path.is_dir():
        raise PathError(f"cannot save the agent to {str(path)!r}: it is a folder; give a file name, such as agent.npz")
    with reporting("save", path), staged_file(path) as temp, temp.open("wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta)), **{f"array_{k}": v for k, v in arrays.items()})


def _check_sizes(path: Path) -> None:
    """Refuse, from the headers alone, an array larger than an agent's table may be (MAX_TABLE_ENTRIES) or a
    description above MAX_META_BYTES, before numpy allocates what a corrupt or hostile header claims."""
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            with archive.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                shape, _, dtype = read_header(fh)
            entries = math.prod(shape)
            if info.filename == "meta.npy":
                if entries * dtype.itemsize > MAX_META_BYTES:
                    raise CheckpointError(f"{path}: the agent's description claims {entries * dtype.itemsize} bytes, "
                                          f"more than {MAX_META_BYTES} (MAX_META_BYTES): not an rvq agent file")
            elif entries > MAX_TABLE_ENTRIES:
                raise CheckpointError(f"{path}: {info.filename} claims {entries} entries, more than an agent's table "
                                      f"holds ({MAX_TABLE_ENTRIES}, MAX_TABLE_ENTRIES): not an rvq agent file")


def read_agent_file(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The description and the tables of an agent file, checked as far as the file alone allows."""
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(f"{path} is a folder, not an agent file: give the path of a .npz that save wrote")
    if not path.is_file():
        raise CheckpointError(f"agent file not found: {path}")
    try:
        _check_sizes(path)
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k[len("array_"):]: data[k] for k in data.files if k.startswith("array_")}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: not a valid rvq agent file ({type(exc).__name__})") from None
    except RecursionError:
        raise CheckpointError(f"{path}: not a valid rvq agent file (its description is nested too deeply)") from None
    if not isinstance(meta, dict) or meta.get("format_version") not in READABLE_VERSIONS:
        version = meta.get("format_version") if isinstance(meta, dict) else None
        raise CheckpointError(f"{path}: agent file format {version!r} is not one rvq reads "
                              f"({', '.join(map(str, READABLE_VERSIONS))})")
    for key in REQUIRED_KEYS:
        if key not in meta:
            raise CheckpointError(f"{path}: agent file lacks '{key}'")
    if not isinstance(meta["kind"], str):
        raise CheckpointError(f"{path}: agent kind must be a string, got {meta['kind']!r}")
    if meta.get("role") is not None and not isinstance(meta["role"], str):
        raise CheckpointError(f"{path}: agent role must be a string, got {meta['role']!r}")
    shapes = meta.get("shapes")
    if shapes is not None:
        try:
            recorded = {k: list(v) for k, v in shapes.items()} if isinstance(shapes, dict) else None
        except TypeError:
            recorded = None
        if recorded != {k: list(v.shape) for k, v in arrays.items()}:
            raise CheckpointError(f"{path}: the tables' shapes are not the ones the file records ({shapes!r})")
    return meta, arrays


def fill_tables(expected: dict[str, np.ndarray], arrays: dict[str, np.ndarray], path: str | Path) -> None:
    """Copy a file's ``arrays`` into an agent's own tables ``expected``: the same names, shapes and dtypes."""
    if set(arrays) != set(expected):
        raise CheckpointError(f"{path}: agent file has arrays {sorted(arrays)}, expected {sorted(expected)}")
    for name, target in expected.items():
        got = arrays[name]
        if got.shape != target.shape or got.dtype != target.dtype:
            raise CheckpointError(f"{path}: array '{name}' is {got.dtype}{list(got.shape)}, "
                                  f"expected {target.dtype}{list(target.shape)}")
        if table_not_finite(got, name):
            allowed = "+inf" if name in MAY_HOLD_NEG_INF else "an infinity"
            raise CheckpointError(f"{path}: array '{name}' holds NaN or {allowed}: not a table rvq saves")
        target[...] = got
