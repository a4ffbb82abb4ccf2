"""The rules the compiled engine shares with the readable path, compiled from the same code.

Every learning rule, encoding and transition is written once, as a plain Python function
in rvq.units, rvq.features or rvq.envs, in the subset of Python that numba compiles:
numbers, tuples and NamedTuples of numbers and numpy arrays, loops, no objects and no
allocation inside a step. The readable path calls those functions as they are, and the
package that holds a rule never imports numba.

Here each rule's code object is compiled: a copy of the function is made over a copy of
its module's globals in which every other rule is replaced by its compiled version, and
numba compiles that copy. :func:`bind` does the same to the kernel modules of rvq.compiled,
so a kernel calls a rule by its own name (``from rvq.units.learner import learn``, then
``learn(...)``; a rule reached as a module attribute would not be replaced).

The rules are the functions marked ``@rule`` where they are written (rvq.rule.RULES), each
compiled once, apart. An ``"inlined"`` rule is marked ``alwaysinline`` for LLVM wherever it is
called: inlined by numba, each cost the front end's copying, typing and lowering again at every
site, which was most of the compile (the navigation compile took 65-67 s of CPU then, 46-47 s after).
Where numba's arithmetic differs from CPython's or numpy's, the readable rules call one of the
functions in :data:`EMULATED`, and compiled code runs its twin in rvq.compiled.numerics instead.
"""

from __future__ import annotations

import types

from numba import njit

# rvq.compiled.numerics imports rvq.compiled.cache, whose imports record every rule (tests/test_rule.py checks them)
from rvq.compiled import numerics
from rvq.features import hashing
from rvq.rule import RULES
from rvq.units import numerics as emulated

EMULATED: dict = {
    emulated.hypot: numerics.hypot,
    emulated.draw_index: numerics.draw_index,
    hashing.hashed_index: numerics.hashed_index,
    emulated.generator_at: numerics.generator_at,
}
"""Each readable function whose arithmetic compiled code must emulate, and its compiled twin."""

_COMPILED: dict = dict(EMULATED)


def _compile_rules() -> None:
    namespaces: dict[str, dict] = {}
    for rule, reach in RULES.items():
        ns = namespaces.setdefault(rule.__module__, dict(rule.__globals__))
        copy = types.FunctionType(rule.__code__, ns, rule.__name__, rule.__defaults__, rule.__closure__)
        copy.__qualname__, copy.__doc__ = rule.__qualname__, rule.__doc__
        # not cached on their own: each kernel's cache holds the rules it compiled (rvq.compiled.cache); the apart
        # ones take rvq.compiled.jit's leaf options: with reference counting, each array row taken costs two atomics
        options = {"inline": "always"} if reach == "step" else {"_nrt": False}
        _COMPILED[rule] = njit(error_model="numpy", **options)(copy)
        if reach == "inlined":
            _inline_in_llvm(_COMPILED[rule])
    for ns in namespaces.values():
        _replace_rules(ns)


def _inline_in_llvm(dispatcher) -> None:
    """Have each compiled version's function marked ``alwaysinline`` in the module numba links into its callers.

    Not numba's public ``forceinline``: a function compiled while a ``forceinline`` one compiles (numba's
    own implementations of numpy's and Generator's methods among them) inherits the option, and the
    compiled code changes with it (the srv runs were slower).
    """
    own = dispatcher.compile

    def compile(sig):
        entry = own(sig)
        for result in dispatcher.overloads.values():  # numba 0.67's and 0.68's CodeLibrary; another leaves a call
            linked = getattr(result.library, "_get_module_for_linking", None)
            try:
                function = linked().get_function(result.fndesc.mangled_name)
            except (TypeError, AttributeError, NameError):
                continue
            function.add_function_attribute("alwaysinline")  # adding it again changes nothing
        return entry

    dispatcher.compile = compile


def _replace_rules(namespace: dict) -> None:
    for name, value in list(namespace.items()):
        if isinstance(value, types.FunctionType) and value in _COMPILED:
            namespace[name] = _COMPILED[value]


def bind(module: types.ModuleType) -> None:
    """Make a kernel module's own names for the rules (its imports) name the compiled rules."""
    _replace_rules(vars(module))


def compiled(rule):
    """The compiled version of a rule, to call it from Python (tests compare it with the rule itself)."""
    return _COMPILED[rule]


_compile_rules()
