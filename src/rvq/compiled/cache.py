"""Where numba caches the engine's machine code: one directory per fingerprint of the sources it compiles.

Numba keys a cached function on the contents of its own file only, yet a kernel's compiled
code holds every helper it inlined from the other files, and every rule of rvq.units,
rvq.features and rvq.envs it compiled (rvq.compiled.rules): after an edit to one of them, a cache
keyed on the kernel's file would still hand back the old ``train_run``. So rvq.compiled.jit makes
every cached function inside :func:`caching_in` the directory that :func:`cache_directory`
names after a digest of all those sources (and numba's version): after an edit, the kernels
look in a new, empty directory, and nothing compiled from other sources can load. When a
new directory is made, this checkout's directories of other digests are removed.

The directories are kept under ``NUMBA_CACHE_DIR`` when it is set, else next to the sources
(``rvq/compiled/__pycache__``), else, where that is read-only, in the user's cache directory.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import shutil
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import numba
from numba.extending import is_jitted

# importing these and what they import records every rule (tests/test_rule.py checks that none is left out)
from rvq.envs import bar_joint, navigation  # noqa: F401
from rvq.features import hashing
from rvq.rule import RULES
from rvq.units import batch  # noqa: F401

HERE = Path(__file__).parent
FOLDER = "rvq-compiled"


def source_files() -> list[Path]:
    """rvq.compiled's files and those whose functions the kernels compile (``hashing``: its index is emulated)."""
    # rvq.rule too: a rule's reach is how the kernels compile it
    modules = {rule.__module__ for rule in RULES} | {"rvq.rule", hashing.__name__}
    return sorted(HERE.glob("*.py")) + sorted(Path(sys.modules[name].__file__) for name in modules)


def sources_fingerprint(files: Sequence[Path]) -> str:
    """A digest of numba's version and of ``files``' names and contents."""
    digest = hashlib.sha256(numba.__version__.encode())
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _base() -> Path:
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR)
    in_tree = HERE / "__pycache__"
    with contextlib.suppress(OSError):
        in_tree.mkdir(exist_ok=True)
    if os.access(in_tree, os.W_OK):
        return in_tree
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rvq"


def cache_directory(files: Sequence[Path] | None = None) -> Path:
    """The directory for code compiled from ``files`` (default: :func:`source_files`) as they are now."""
    if files is None:
        return _engine_directory()
    # the checkout and numba in the name: checkouts that share NUMBA_CACHE_DIR, and environments of two
    # numba releases over one checkout, do not remove each other's directories
    place = hashlib.sha256(f"{Path(files[0]).resolve().parent}\0{numba.__version__}".encode()).hexdigest()[:12]
    return _base() / FOLDER / f"{place}-{sources_fingerprint(files)[:24]}"


@functools.cache
def _engine_directory() -> Path:
    return cache_directory(source_files())


@contextlib.contextmanager
def caching_in(directory: Path) -> Iterator[None]:
    """numba's ``CACHE_DIR`` set to ``directory`` while cached functions are made (each keeps it), then restored."""
    if not directory.exists():
        _remove_others(directory)
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(directory)
    try:
        yield
    finally:
        numba.config.CACHE_DIR = before


def _remove_others(directory: Path) -> None:
    place = directory.name.split("-", 1)[0]
    for other in directory.parent.glob(f"{place}-*"):
        shutil.rmtree(other, ignore_errors=True)
    if directory.parent.parent == HERE / "__pycache__":
        for old in [*directory.parent.parent.glob("*.nb[ic]"), directory.parent.parent / "rvq_fast_sources.sha256"]:
            old.unlink(missing_ok=True)  # cached beside the sources by earlier versions
    with contextlib.suppress(OSError):
        directory.mkdir(parents=True, exist_ok=True)


def is_compiled(kernel, directory: Path | None = None) -> bool:
    """Whether ``kernel`` has machine code loaded, or cached in ``directory`` (default: the engine's) and
    newer than its file, so that its next call runs without compiling. With the JIT off, nothing compiles.

    A cached function's entries are in an index file numba names ``<file stem>.<qualified name>-*.nbi``;
    numba compiles again when the function's file is newer than what it cached.
    """
    if not is_jitted(kernel) or kernel.signatures:
        return True
    source = Path(kernel.py_func.__code__.co_filename)
    pattern = f"{source.stem}.{kernel.py_func.__qualname__}-*.nbi".replace("<", "").replace(">", "")
    try:
        newest = source.stat().st_mtime
        return any(index.stat().st_mtime >= newest
                   for index in (directory or cache_directory()).rglob(pattern))
    except OSError:
        return False
