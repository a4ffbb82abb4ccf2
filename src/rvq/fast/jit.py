"""How the engine's functions are compiled (cached next to the sources, see rvq.fast.cache).

``helper``: a piece of a step that takes the engine's tuples (parameters, tables,
buffers), inlined into the kernels by numba itself: LLVM leaves such calls in place, and
handing over the tuples costs more than most helpers do. Numba's inlining is what most
of the compile time goes to, so only these are inlined.

``leaf``: a small function of numbers and arrays, which LLVM inlines well by itself.

``kernel``: a loop over steps (an episode, a run), called once per episode or per run.
``_nrt=False`` turns off numba's reference counting: nothing in the engine allocates
(its buffers come from Python), and with it every array of every tuple handed to a
helper gets an atomic increment and decrement per call, which was most of a step's cost.
(``_nrt`` is one of numba's private options, as is the bounded-integer draw that
rvq.fast.numerics.draw_index calls; tests/fast would fail on a numba without them.)
``error_model="numpy"`` makes a division by zero give inf or nan, as the reference's
numpy arithmetic does, instead of raising. ``nogil``: seeds run on threads.
"""

from numba import njit

helper = njit(cache=True, inline="always")
leaf = njit(cache=True, error_model="numpy", _nrt=False)
kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
