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

Importing this module also takes two squares out of numba's front end, which the
kernels, a whole episode or trial of inlined helpers each, made most of their compile
time: numba's inlining copies a helper's code in time linear in its size
(:func:`_copy_blocks_with_one_memo`), and its SSA pass rewrites, for each variable it
renames, only the blocks that mention it (:func:`_rewrite_only_blocks_that_mention`).
Both leave the IR, so the compiled code, as it was; a numba whose internals differ
keeps its own ways (tests/fast checks they are installed on the pinned numba). They apply
only inside rvq's own compiles (:func:`shortcuts`, entered by every function compiled
through :func:`compiler`): a user's numba functions in the same process compile as numba has it.
"""

import contextlib
import copy
import functools

from numba import njit
from numba.core import inline_closurecall, ir, ssa


class _SharedMemoCopy:
    """Stands in for the copy module inside numba's inliner, which copies a helper's IR block
    by block, each with a memo of its own: every variable of a block copies the function's
    whole scope (all its variables) again, so a copy costs blocks x variables, the square of
    the helper's size (and a helper holds every helper inlined into it first). In a pass over
    one IR's blocks (:func:`_copy_blocks_with_one_memo`) the blocks share one memo, as a
    single deepcopy of all of them would: the scope is copied once, and the copy is the same."""

    memos: dict | None = None

    def __getattr__(self, name):
        return getattr(copy, name)

    def deepcopy(self, x, memo=None):
        if memo is None and self.memos is not None and isinstance(x, ir.Block):
            memo = self.memos.setdefault(id(x.scope), {})  # the scopes live as long as self.memos
        return copy.deepcopy(x, memo)


def _copy_blocks_with_one_memo() -> bool:
    """Install :class:`_SharedMemoCopy` around numba's ``InlineWorker.inline_ir``; False if numba's
    inliner is not the one this was written for (numba 0.68): then inlining stays as numba has it."""
    worker = getattr(inline_closurecall, "InlineWorker", None)
    inline_ir = getattr(worker, "inline_ir", None)
    installed = getattr(inline_closurecall, "copy", None)
    if inline_ir is None or installed is not copy:
        return hasattr(installed, "memos")  # installed already (a reload), or not numba's layout
    shared = _SharedMemoCopy()

    @functools.wraps(inline_ir)
    def one_memo_per_ir(*args, **kwargs):
        if not _SCOPE[0]:
            return inline_ir(*args, **kwargs)
        outer, shared.memos = shared.memos, {}
        try:
            return inline_ir(*args, **kwargs)
        finally:
            shared.memos = outer

    worker.inline_ir = one_memo_per_ir
    inline_closurecall.copy = shared
    return True


LINEAR_INLINE_COPY = _copy_blocks_with_one_memo()
"""Whether numba's inliner copies with one memo per IR here (tests/fast checks it on the pinned numba)."""

_SCOPE = [0]
"""How many of rvq's compiles are under way: the shortcuts apply only while one is."""


@contextlib.contextmanager
def shortcuts():
    """Numba's front end takes the two shortcuts inside this block (and only there)."""
    _SCOPE[0] += 1
    try:
        yield
    finally:
        _SCOPE[0] -= 1


def compiler(**options):
    """``numba.njit(**options)``, whose functions compile (whenever they do) with the shortcuts."""
    decorate = njit(**options)

    def compile_with_shortcuts(fn):
        dispatcher = decorate(fn)
        own = dispatcher.compile  # what numba calls on a first call, a call's typing and .compile(sig)

        @functools.wraps(own)
        def compile(sig):
            with shortcuts():
                return own(sig)

        dispatcher.compile = compile
        return dispatcher

    return compile_with_shortcuts


helper = compiler(cache=True, inline="always")
leaf = compiler(cache=True, error_model="numpy", _nrt=False)
kernel = compiler(cache=True, nogil=True, error_model="numpy", _nrt=False)


def _rewrite_only_blocks_that_mention() -> bool:
    """Make numba's SSA pass skip, for each variable it renames, the blocks without it.

    ``ssa._run_ssa`` renames each variable assigned more than once, one at a time, and each
    time both of its rewrites (fresh names for the assignments, then each use to its
    reaching assignment) visit every statement of the function: variables x statements.
    A block in which the variable does not appear comes out of both as it went in, so
    here they see only the blocks that mention it, in their order (the first assignment
    keeps the name either way), and the others are copied as the rewrite copies them.
    Which blocks mention a name is read once, before the renaming, which renames only the
    variable at hand. False if numba's SSA module is not the one this was written for
    (numba 0.68).
    """
    run_ssa, rewrite = getattr(ssa, "_run_ssa", None), getattr(ssa, "_run_block_rewrite", None)
    if run_ssa is None or rewrite is None:
        return False
    if getattr(run_ssa, "_rvq", False):
        return True  # installed already (a reload)
    mentions: list = [None]

    @functools.wraps(run_ssa)
    def indexed_run_ssa(blocks):
        if not _SCOPE[0]:
            return run_ssa(blocks)
        outer = mentions[0]
        mentions[0] = {label: {v.name for stmt in block.body for v in stmt.list_vars()}
                       for label, block in blocks.items()}
        try:
            return run_ssa(blocks)
        finally:
            mentions[0] = outer

    @functools.wraps(rewrite)
    def rewrite_mentions(blocks, states, handler):
        index, name = mentions[0], states.get("varname")
        if index is None or name is None or not all(label in index for label in blocks):
            return rewrite(blocks, states, handler)
        done = rewrite({label: b for label, b in blocks.items() if name in index[label]}, states, handler)
        # the others as the rewrite returns an untouched block: a new block, the same statements
        return {label: done[label] if label in done else b.copy() for label, b in blocks.items()}

    indexed_run_ssa._rvq = True
    ssa._run_ssa, ssa._run_block_rewrite = indexed_run_ssa, rewrite_mentions
    return True


LINEAR_SSA = _rewrite_only_blocks_that_mention()
"""Whether numba's SSA pass rewrites only the blocks that mention a variable (tests/fast checks it)."""
