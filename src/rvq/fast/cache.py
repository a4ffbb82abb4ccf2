"""Keeping numba's on-disk cache honest across the engine's files.

Numba keys a cached function on the contents of its own file only, yet a kernel's
compiled code holds every helper it inlined from the other files, and every rule of
rvq.units, rvq.features and rvq.envs it compiled (rvq.fast.rules): after an edit to one
of them, the cached ``train_run`` would still be the old one. So those sources are
fingerprinted as a whole, and when the fingerprint changes, the cache of every
kernel in the package is dropped before any of them loads.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType

import numba
from numba.core.dispatcher import Dispatcher

from rvq.fast.rules import source_files

FINGERPRINT_FILE = "rvq_fast_sources.sha256"


def sources_fingerprint() -> str:
    """A digest of numba's version, rvq.fast's sources and those of the rules it compiles."""
    digest = hashlib.sha256(numba.__version__.encode())
    for path in sorted(Path(__file__).parent.glob("*.py")) + source_files():
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def drop_stale_caches(modules: Iterable[ModuleType]) -> None:
    """Empty the cache of every kernel defined in ``modules`` if any source file changed."""
    caches = [obj._cache for module in modules for obj in vars(module).values()
              if isinstance(obj, Dispatcher) and obj.py_func.__module__ == module.__name__
              and getattr(obj._cache, "cache_path", None)]
    if not caches:
        return  # caching is off (e.g. NUMBA_DISABLE_JIT)
    stamp = Path(caches[0].cache_path) / FINGERPRINT_FILE
    fingerprint = sources_fingerprint()
    try:
        if stamp.read_text() == fingerprint:
            return
    except OSError:
        pass
    for cache in caches:
        cache.flush()
    try:
        stamp.write_text(fingerprint)
    except OSError:
        pass  # a read-only cache directory: numba does not cache there either


def is_compiled(kernel) -> bool:
    """Whether ``kernel`` has machine code loaded or in the on-disk cache, ready to run without compiling.

    Reads numba's cache index (a private part of numba, as ``_cache`` above is); with the
    JIT off there is nothing to compile, so the answer is yes.
    """
    if not isinstance(kernel, Dispatcher) or kernel.signatures:
        return True
    cache = getattr(kernel, "_cache", None)
    if not getattr(cache, "cache_path", None):
        return False
    try:
        return bool(cache._cache_file._load_index())
    except Exception:  # an unreadable index is numba's to rebuild; compiling is the safe answer
        return False
