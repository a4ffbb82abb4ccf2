"""One trial of the bar team (rvq.runs.bar.run_trial) as numba kernels, called once a trial.

Each robot is an rvq.units.learner.Learner (CommandAgent.learner()): the agent's
parameters and own arrays, which it trains in place, with buffers of its own. ``act``, ``greedy`` and
``update`` are the reference agent's; a learning robot's observation is encoded once,
when observed, and reused by the next act (the reference encodes it twice, to the same
result).

A team's run is rvq.runs.bar's own loop over trials, in Python (rvq.runs.fast_runs hands it
these trials): a kernel that called the trial kernels had numba optimise their code a second
time, linked into its own (about 20 s of the bar's compile). The team's parts travel in one
:class:`Team`, a numba structure built once a run (:func:`team`), and the trials read it at
its payload's address, as rvq.compiled.agent's steps do: unboxing both robots' hundreds of arrays
at every call would cost about a tenth of a trial.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import TypingError, types
from numba.core import cgutils
from numba.experimental import structref
from numba.extending import intrinsic

from rvq.compiled.agent import bound, build, payload_of
from rvq.compiled.jit import helper, kernel
from rvq.envs.bar_rules import (MASTER_ANSWERS, MASTER_UNDONE_BITS, SLAVE_ANSWERS, bar_step,
                                observe_master, observe_slave, team_start, undone_by_bar)
from rvq.features.fcmac import encode_into
from rvq.units.learner import act, greedy, learn, same_values
from rvq.units.numerics import copy_into
from rvq.units.qlearning import reset_greedy_memory


@structref.register
class TeamType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class Team(structref.StructRefProxy):
    """A team's run as the trials read it: both worlds, both robots' Learners, the Generators, the plan."""


TEAM = ("world", "eval_world", "master", "slave", "master_rng", "slave_rng", "env_rng", "eval_env_rng",
        "policy_rng", "plan")
structref.define_proxy(Team, TeamType, list(TEAM))


@build
def team_state(world, eval_world, master, slave, master_rng, slave_rng, env_rng, eval_env_rng, policy_rng, plan):
    return Team(world, eval_world, master, slave, master_rng, slave_rng, env_rng, eval_env_rng, policy_rng, plan)


def team(*parts) -> SimpleNamespace:
    """The trials of the team made of ``parts`` (:data:`TEAM`'s, ``plan`` a fast_runs.BarPlan), bound to it.

    ``learn()`` runs a learning trial, ``(steps, master_return, slave_return, success, violations)``;
    ``evaluate(epsilon, unstick)`` an evaluation trial, ``(steps, success)``. Both release the GIL.
    """
    s, entry = bound(team_state(*parts))  # each bound trial holds the structure
    return SimpleNamespace(learn=entry(learn_trial.compile(s)),
                           evaluate=entry(eval_trial.compile((*s, types.float64, types.int64))))


@intrinsic
def _parts(typingctx, team_type, address):
    """The team's fields but the robots, in :data:`TEAM`'s order, read at ``address`` (no reference taken)."""
    s = team_type.instance_type
    names = [name for name in TEAM if name not in ("master", "slave")]
    signature = types.Tuple([s.field_dict[name] for name in names])(team_type, address)

    def codegen(context, builder, sig, args):
        payload = payload_of(context, builder, s, args[1])
        return context.make_tuple(builder, sig.return_type, [getattr(payload, name) for name in names])

    return signature, codegen


def _robot_part(name):
    """An intrinsic ``(t, address, i)``: the field ``name`` of the master's (``i`` = 0) or the slave's Learner.

    The field's address is chosen, then the field loaded: a whole Learner (hundreds of numbers) in a
    variable, or a choice between two of them, had LLVM's SROA split it at every use, which was
    a third of the learning trial's function passes, and numba lower it at every use."""

    @intrinsic
    def part(typingctx, team_type, address, i):
        learner = team_type.instance_type.field_dict["master"]
        if team_type.instance_type.field_dict["slave"] != learner:  # one layout read at either address
            raise TypingError("the master's and the slave's Learners must be of one numba type")
        k = learner.fields.index(name)

        def codegen(context, builder, sig, args):
            payload = payload_of(context, builder, team_type.instance_type, args[1])
            first = builder.icmp_signed("==", args[2], context.get_constant(types.intp, 0))
            robot = builder.select(first, payload._get_ptr_by_name("master"), payload._get_ptr_by_name("slave"))
            return builder.load(cgutils.gep_inbounds(builder, robot, 0, k))

        return learner.types[k](team_type, address, types.intp), codegen

    return part


_fc, _p, _tables, _ws, _o, _units, _low, _high = (
    _robot_part(name) for name in ("fc", "p", "tables", "ws", "o", "learn_units", "action_low", "action_high"))


@helper
def _encode_current(t, address, i):
    o = _o(t, address, i)
    return encode_into(_fc(t, address, i), o.obs, o.fcmac, o.indices, o.weights)


@helper
def _greedy(t, address, i, unstick):
    """CommandAgent.greedy on the current observation; ``unstick`` < 0 takes the config's remedy."""
    o, p = _o(t, address, i), _p(t, address, i)
    greedy(p, _tables(t, address, i), _ws(t, address, i), _encode_current(t, address, i), o.indices, o.weights,
           o.obs, p.greedy_unstick if unstick < 0 else unstick == 1)


@helper
def _advance(o, learning):
    """The next observation (and, when learning, its encoding) becomes the current one."""
    copy_into(o.obs, o.next_obs, o.obs.shape[0])
    if learning:
        copy_into(o.indices, o.next_indices, o.indices.shape[0])
        copy_into(o.weights, o.next_weights, o.weights.shape[0])


@helper
def _random_action(t, address, i, policy_rng):
    """The epsilon policy's random action, into the robot's ws.action."""
    action, low, high = _ws(t, address, i).action, _low(t, address, i), _high(t, address, i)
    for j in range(action.shape[0]):
        action[j] = np.float32(policy_rng.uniform(low[j], high[j]))


@helper
def _start(t, address, world, env_rng):
    """run_trial's reset: the team's start, both robots' first observations, fresh greedy memories."""
    mx, my, sx, sy = team_start(world, env_rng, world.master_start_x, world.master_start_y, world.slave_start_x,
                                world.slave_start_y)
    observe_master(world, mx, my, _o(t, address, 0).obs)
    observe_slave(world, mx, my, sx, sy, _o(t, address, 1).obs)
    reset_greedy_memory(_ws(t, address, 0))
    reset_greedy_memory(_ws(t, address, 1))
    return mx, my, sx, sy


@helper
def _step(t, address, world, env_rng, mx, my, sx, sy, step):
    """The team's step on both robots' actions; both next observations, and who answers for a fault."""
    mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated = bar_step(
        world, env_rng, mx, my, sx, sy, step, _ws(t, address, 0).action[0], _ws(t, address, 1).action[0])
    observe_master(world, mx, my, _o(t, address, 0).next_obs)
    observe_slave(world, mx, my, sx, sy, _o(t, address, 1).next_obs)
    master_fault = (flags & MASTER_ANSWERS) != 0
    slave_fault = (flags & SLAVE_ANSWERS) != 0
    return mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault


@helper
def _put(pair, i, value):
    """``pair`` (the master's, the slave's) with robot ``i``'s entry replaced by ``value``."""
    return (value, pair[1]) if i == 0 else (pair[0], value)


@kernel
def learn_trial(t, address):
    """run_trial with learning on: ``(steps, master_return, slave_return, success, violations)``.

    A fixed master acts greedily and does not learn. Master and slave (robots 0 and 1, of
    one numba type) take turns through one loop body, so that each agent helper is
    inlined once: numba copies a helper's code into every call site.
    """
    world, _, master_rng, slave_rng, env_rng, _, _, plan = _parts(t, address)
    mx, my, sx, sy = _start(t, address, world, env_rng)
    # each robot's home cell, command, and learn's answer (its ws.q_row is its next state's row but one
    # column). Not literals: typed as the constants 0 and -1 first, they had numba compile every called
    # rule that takes a home or a command (the SRV and the sojourn updates) a second time
    homes, commands, kept = (np.int64(0), np.int64(0)), (np.int64(-1), np.int64(-1)), (False, False)
    for i in range(2):
        if i == 1 or not plan.master_fixed:
            homes = _put(homes, i, _encode_current(t, address, i))
    m_ret, s_ret = 0.0, 0.0
    violations, success = 0, False
    steps = 0
    for steps in range(1, plan.max_cycles + 1):
        for i in range(2):  # one call site per helper: each is inlined once
            if i == 0 and plan.master_fixed:
                _greedy(t, address, i, -1)
                continue
            # CommandAgent.act on the current observation (encoded as home)
            o = _o(t, address, i)
            commands = _put(commands, i, act(_p(t, address, i), _tables(t, address, i), _ws(t, address, i),
                                             master_rng if i == 0 else slave_rng, homes[i], o.indices, o.weights,
                                             _units(t, address, i), kept[i], commands[i]))
        mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault = _step(
            t, address, world, env_rng, mx, my, sx, sy, steps - 1)
        if plan.shares_violations and slave_fault and not master_fault:
            m_reward += plan.shares_reward
        master_undone = undone_by_bar(flags, MASTER_UNDONE_BITS[0], MASTER_UNDONE_BITS[1])
        for i in range(2):
            o = _o(t, address, i)
            if i == 0 and plan.master_fixed:
                _advance(o, False)
                continue
            # CommandAgent.update for the transition to the next observation, which becomes the current one
            ws = _ws(t, address, i)
            next_home = encode_into(_fc(t, address, i), o.next_obs, o.fcmac, o.next_indices, o.next_weights)
            row_kept = False
            if i == 1 or not (plan.skip_team_undo and master_undone):
                row_kept = learn(_p(t, address, i), _tables(t, address, i), ws, homes[i], o.indices, o.weights,
                                commands[i], ws.offset, m_reward if i == 0 else s_reward, next_home, o.next_indices,
                                o.next_weights, terminated, not same_values(o.obs, o.next_obs), True,
                                _units(t, address, i))
            _advance(o, True)
            homes, kept = _put(homes, i, next_home), _put(kept, i, row_kept)
        m_ret += m_reward
        s_ret += s_reward
        violations += slave_fault or master_fault
        if terminated:
            success = True
            break
        if truncated:
            break
    return steps, m_ret, s_ret, success, violations


@kernel
def eval_trial(t, address, epsilon, unstick):
    """run_trial without learning, on the evaluation world and Generators: ``(steps, success)``.

    Each robot acts greedily (``unstick`` < 0 takes its config's remedy), or, with
    ``epsilon`` >= 0 (the epsilon policy), at random with that probability.
    """
    _, world, _, _, _, env_rng, policy_rng, plan = _parts(t, address)
    mx, my, sx, sy = _start(t, address, world, env_rng)
    success = False
    steps = 0
    for steps in range(1, plan.max_cycles + 1):
        for i in range(2):
            if epsilon >= 0.0 and policy_rng.random() < epsilon:
                _random_action(t, address, i, policy_rng)
            else:
                _greedy(t, address, i, unstick)
        mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault = _step(
            t, address, world, env_rng, mx, my, sx, sy, steps - 1)
        _advance(_o(t, address, 0), False)
        _advance(_o(t, address, 1), False)
        if terminated:
            success = True
            break
        if truncated:
            break
    return steps, success
