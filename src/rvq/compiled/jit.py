"""How the engine's functions are compiled (cached in the directory of their sources' fingerprint, rvq.compiled.cache).

``helper``: a piece of a kernel that takes the engine's tuples or structures (the navigation run's
episodes, the bar's trial pieces of rvq.compiled.bar_trial, rvq.compiled.numerics.generator_at), inlined
by numba itself: each is called from one site, or builds a value that must not cross a call.

``leaf``: a small function of numbers and arrays, which LLVM inlines well by itself.

``kernel``: a loop over steps (a run, a trial, a vector env's batch), called once per run, trial or batch.
``_nrt=False`` turns off numba's reference counting: nothing in the engine allocates
(its buffers come from Python), and with it every array of every tuple handed to a
rule gets an atomic increment and decrement per call, which was most of a step's cost.
(``_nrt`` is one of numba's private options, as is the bounded-integer draw that
rvq.compiled.numerics.draw_index calls; tests/compiled would fail on a numba without them.)
``error_model="numpy"`` makes a division by zero give inf or nan, as the reference's
numpy arithmetic does, instead of raising. ``nogil``: seeds run on threads.

The shared rules are compiled by rvq.compiled.rules, each apart, most of them inlined by LLVM.
"""

from numba import njit

from rvq.compiled.cache import cache_directory, caching_in


def cached(**options):
    """``njit(cache=True, **options)``, caching in the directory of the sources' fingerprint (rvq.compiled.cache)."""

    def decorate(function):
        with caching_in(cache_directory()):
            return njit(cache=True, **options)(function)

    return decorate


helper = cached(inline="always")
leaf = cached(error_model="numpy", _nrt=False)
kernel = cached(nogil=True, error_model="numpy", _nrt=False)
