"""The agent a user calls, compiled: CommandAgent's act, greedy and update over its own arrays.

rvq.units.learner's agent_act / agent_update / agent_reset are the steps; here they are
compiled (they and every rule they call are registered in rvq.fast.rules). The agent's
parts travel in one :class:`AgentState`, a numba structure built once from the agent's
tuples and Generator (rvq.agents.base.AgentState): handing numba the tuples and the
Generator at every call would cost about 20 us, the structure about 1 us. It holds the
agent's arrays, not copies, and draws from the agent's own Generator, so the readable
and the compiled steps of one agent can even be interleaved.

Even that 1 us is numba working out the structure's type at every call; :func:`entries`
hands the agent the compiled steps for its own types, which it calls without that
(rvq.agents.base.CommandAgent.act). The steps take the observation as the environment
gives it (float32 or float64, any strides) and copy it into the structure's float64
buffers, which is what converting it in Python did, for a tenth of the time.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import njit, typeof, types
from numba.experimental import structref

from rvq.units.batch import agent_act_batch as act_batch_step
from rvq.units.batch import agent_reset_batch as reset_batch_step
from rvq.units.batch import agent_update_batch as update_batch_step
from rvq.units.learner import AgentState as Parts
from rvq.units.learner import agent_act as act_step
from rvq.units.learner import agent_reset as reset_step
from rvq.units.learner import agent_update as update_step
from rvq.units.numerics import copy_into


@structref.register
class AgentStateType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class AgentState(structref.StructRefProxy):
    """The compiled twin of rvq.agents.base.AgentState (same fields, same objects)."""


FIELDS = ("p", "tables", "ws", "fc", "scratch", "pend", "rng", "x", "nx")
structref.define_proxy(AgentState, AgentStateType, list(FIELDS))


# A structure lives on numba's reference counting, which the engine's kernels run without
# (rvq.fast.jit): these kernels keep it on.
step = njit(cache=True, error_model="numpy")
inner = njit(cache=True, error_model="numpy", _nrt=False)


@step
def agent_state(p, tables, ws, fc, scratch, pend, rng, x, nx):
    return AgentState(p, tables, ws, fc, scratch, pend, rng, x, nx)


def new_state(parts):
    """The compiled structure over an agent's parts (rvq.units.learner.AgentState), with its observation buffers."""
    d = parts.pend.obs.shape[0]
    return agent_state(*parts, np.empty(d), np.empty(d))


def entries(state) -> SimpleNamespace:
    """The compiled steps for ``state``'s type, callable without numba's dispatch.

    ``act[dtype](state, obs, explore)`` and ``update[dtype](state, obs, action, reward,
    next_obs, terminated)`` take 1-D observations of that dtype (float32 or float64),
    a float32 action, a float reward and a bool, and nothing else: the caller checks the
    types (a wrong one would be read as the declared one). Each is compiled, or loaded
    from the cache, here.
    """
    if not hasattr(agent_act, "compile"):  # NUMBA_DISABLE_JIT: the kernels are the Python functions
        return SimpleNamespace(act={np.dtype(t): agent_act for t in (np.float32, np.float64)},
                               update={np.dtype(t): agent_update for t in (np.float32, np.float64)})
    s, action = typeof(state), types.Array(types.float32, 1, "A")
    act, update = {}, {}
    for dtype in (np.float32, np.float64):
        obs = types.Array(typeof(np.dtype(dtype).type(0)), 1, "A")
        act[np.dtype(dtype)] = agent_act.compile((s, obs, types.boolean))
        update[np.dtype(dtype)] = agent_update.compile((s, obs, action, types.float64, obs, types.boolean))
    return SimpleNamespace(act=act, update=update)


# Each call unpacks the structure once and runs the step without reference counting
# (rvq.fast.jit's kernel): with it on, every table and buffer the step passes around
# took an atomic increment and decrement, which tripled the cost of a step.

@step
def agent_act(s, obs, explore):
    copy_into(s.x, obs, s.x.shape[0])
    return _act(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, s.x, explore)


@step
def agent_update(s, obs, action, reward, next_obs, terminated):
    copy_into(s.x, obs, s.x.shape[0])
    copy_into(s.nx, next_obs, s.nx.shape[0])
    return _update(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, s.x, action, reward, s.nx, terminated)


@step
def agent_reset(s):
    _reset(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng)


@inner
def _act(p, tables, ws, fc, scratch, pend, rng, obs, explore):
    return act_step(Parts(p, tables, ws, fc, scratch, pend, rng), obs, explore)


@inner
def _update(p, tables, ws, fc, scratch, pend, rng, obs, action, reward, next_obs, terminated):
    return update_step(Parts(p, tables, ws, fc, scratch, pend, rng), obs, action, reward, next_obs, terminated)


@inner
def _reset(p, tables, ws, fc, scratch, pend, rng):
    reset_step(Parts(p, tables, ws, fc, scratch, pend, rng))


# --- a batch of streams (rvq.units.batch) --------------------------------------------------

@step
def agent_act_batch(s, st, obs, explore, actions):
    return _act_batch(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, st, obs, explore, actions)


@step
def agent_update_batch(s, st, obs, actions, rewards, next_obs, terminated, done, learn):
    return _update_batch(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, st, obs, actions, rewards, next_obs,
                         terminated, done, learn)


@step
def agent_reset_batch(s, st, which):
    _reset_batch(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, st, which)


@inner
def _act_batch(p, tables, ws, fc, scratch, pend, rng, st, obs, explore, actions):
    return act_batch_step(Parts(p, tables, ws, fc, scratch, pend, rng), st, obs, explore, actions)


@inner
def _update_batch(p, tables, ws, fc, scratch, pend, rng, st, obs, actions, rewards, next_obs, terminated, done, learn):
    return update_batch_step(Parts(p, tables, ws, fc, scratch, pend, rng), st, obs, actions, rewards, next_obs,
                             terminated, done, learn)


@inner
def _reset_batch(p, tables, ws, fc, scratch, pend, rng, st, which):
    reset_batch_step(Parts(p, tables, ws, fc, scratch, pend, rng), st, which)
