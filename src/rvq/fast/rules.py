"""The rules the compiled engine shares with the readable path, compiled from the same code.

Every learning rule, encoding and transition is written once, as a plain Python function
in rvq.units, rvq.features or rvq.envs, in the subset of Python that numba compiles:
numbers, tuples and NamedTuples of numbers and numpy arrays, loops, no objects and no
allocation inside a step. The readable path calls those functions as they are, and the
package that holds a rule never imports numba.

Here each rule's code object is compiled: a copy of the function is made over a copy of
its module's globals in which every other rule is replaced by its compiled version, and
numba compiles that copy. :func:`bind` does the same to the kernel modules of rvq.fast,
so a kernel calls a rule by its own name (``from rvq.units.learner import learn``, then
``learn(...)``; a rule reached as a module attribute would not be replaced).

``INLINED`` rules are compiled once each, apart, and LLVM is told to inline them
(``alwaysinline``) wherever they are called: no call remains, and numba's front end does not
copy them into every caller (its copies, their typing and lowering were most of the compile).
``NUMBA_INLINED`` rules, the agent's steps, are inlined by numba into rvq.fast.agent's entries.
``CALLED`` rules are compiled apart and called (left to LLVM's own judgement): the big ones
that only one agent kind or option runs. Where numba's arithmetic differs from CPython's or
numpy's, the readable rules call one of the functions in :data:`EMULATED`, and compiled code
runs its twin in rvq.fast.numerics or rvq.fast.fcmac instead.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

from numba import njit

from rvq.envs import bar_joint, bar_layouts, bar_rules, geometry, navigation
from rvq.fast import fcmac, numerics
from rvq.features import fcmac as features
from rvq.units import batch, commands, learner, ml_evaluation, qlearning, reinforcement, sojourn, srrv, srv
from rvq.units import numerics as emulated

# Inlined by numba, each cost the front end's work again at every site (the navigation compile 65-67 s
# of CPU then, 46-47 s so); a row's maximum and eq. (21)'s terms, called, made a step 10 % slower.
INLINED: tuple = (
    emulated.copy_into, emulated.pairwise_sum, emulated.pairwise_block, emulated.weighted_sum_n,
    emulated.weighted_sum_gathered, emulated.largest, emulated.weighted_rows_gathered,
    emulated.weighted_column_gathered, features.encode_into, features.encode_any_into, features.encode_plane_into,
    commands.to_action, qlearning.row_value, qlearning.q_row,
    qlearning.q_row_after_learn_q, qlearning.interpolated_value, qlearning.interpolated_values,
    qlearning.interpolated_cells, qlearning.weighted_terms, qlearning.behaviour_command,
    qlearning.epsilon_greedy_command, qlearning.reset_greedy_memory, qlearning.greedy_command, qlearning.learn_q,
    qlearning.learn_q_toward, qlearning.move_q, qlearning.stuck_value, srv.srv_inputs, srv.srv_unit_mean,
    srv.srv_unit_r_hat, srv.srv_sigma, reinforcement.unit_reinforcement, srrv.srrv_learn, learner.explore_offset,
    learner.mean_offset, learner.learn_units, learner.act, learner.greedy, learner.learn, learner.learnt_entries_finite,
    navigation.in_goal, navigation.observe, navigation.step_robot, navigation.step_robots, bar_rules.bar_step,
    bar_rules.observe_master, bar_rules.observe_slave, bar_joint.step_teams,
)
NUMBA_INLINED: tuple = (learner.agent_act, learner.agent_update, learner.agent_reset, batch.batch_inputs,
                        batch.stream_state, batch.agent_act_batch, batch.agent_update_batch, batch.agent_reset_batch)
# team_start runs once a trial: inlined into the trial, it made every step slower (a run by about
# 7%, as measured). The SRV unit's learning, the sojourn update, Boltzmann exploration and the stuck
# step's update serve one agent kind, one option or rare steps: inlined, every kernel carried their
# code at every site (and LLVM compiled it), whatever the agent.
CALLED: tuple = (
    geometry.segment_touches_any, navigation.move, bar_rules.bar_transition, bar_rules.bar_fault,
    bar_rules.unit_box, bar_rules.team_start, bar_layouts.robot_may_stand, bar_layouts.team_may_start,
    geometry.segment_touches_box, emulated.all_finite, emulated.pairwise_halves, commands.locate,
    commands.scaled_offset,
    qlearning.q_update, qlearning.boltzmann_value, srrv.srrv_sigma, srv.srv_delta_w, srv.map_reward,
    ml_evaluation.ml_steps, learner.same_values, qlearning.boltzmann_command, qlearning.learn_q_stuck,
    srv.srv_learn, sojourn.sojourn_learn,
)
EMULATED: dict = {
    emulated.hypot: numerics.hypot,
    emulated.draw_index: numerics.draw_index,
    features.hashed_index: fcmac.hashed_index,
    emulated.generator_at: numerics.generator_at,
}
"""Each readable function whose arithmetic compiled code must emulate, and its compiled twin."""

_COMPILED: dict = dict(EMULATED)


def _compile_rules() -> None:
    namespaces: dict[str, dict] = {}
    kinds = [(r, "llvm") for r in INLINED] + [(r, "numba") for r in NUMBA_INLINED] + [(r, "no") for r in CALLED]
    for rule, inline in kinds:
        ns = namespaces.setdefault(rule.__module__, dict(rule.__globals__))
        copy = types.FunctionType(rule.__code__, ns, rule.__name__, rule.__defaults__, rule.__closure__)
        copy.__qualname__, copy.__doc__ = rule.__qualname__, rule.__doc__
        # not cached on their own: each kernel's cache holds the rules it compiled (rvq.fast.cache); the apart
        # ones take rvq.fast.jit's leaf options: with reference counting, each array row taken costs two atomics
        options = {"inline": "always"} if inline == "numba" else {"_nrt": False}
        _COMPILED[rule] = njit(error_model="numpy", **options)(copy)
        if inline == "llvm":
            _inline_in_llvm(_COMPILED[rule])
    for ns in namespaces.values():
        _replace_rules(ns)


def _inline_in_llvm(dispatcher) -> None:
    """Have each compiled version's function marked ``alwaysinline`` in the module numba links into its callers."""
    own = dispatcher.compile

    def compile(sig):
        entry = own(sig)
        for result in dispatcher.overloads.values():  # numba 0.68's CodeLibrary; another numba leaves a call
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


def source_files() -> list[Path]:
    """The files whose functions the kernels compile besides rvq.fast's own (for rvq.fast.cache)."""
    modules = {rule.__module__ for rule in (*INLINED, *NUMBA_INLINED, *CALLED, *EMULATED)}
    return sorted(Path(sys.modules[name].__file__) for name in modules)


_compile_rules()
