"""The agent a user calls, compiled: CommandAgent's act, greedy and update over its own arrays.

rvq.units.learner's agent_act / agent_update / agent_reset are the steps; here they are
compiled (they and every rule they call are registered in rvq.fast.rules). The agent's
parts travel in one :class:`AgentState`, a numba structure built once from the agent's
tuples and Generator (rvq.agents.base.AgentState): handing numba the tuples and the
Generator at every call would cost about 20 us, the structure about 1 us. It holds the
agent's arrays, not copies, and draws from the agent's own Generator, so the readable
and the compiled steps of one agent can even be interleaved.
"""

from __future__ import annotations

from numba import njit, types
from numba.experimental import structref

from rvq.units.batch import agent_act_batch as act_batch_step
from rvq.units.batch import agent_reset_batch as reset_batch_step
from rvq.units.batch import agent_update_batch as update_batch_step
from rvq.units.learner import AgentState as Parts
from rvq.units.learner import agent_act as act_step
from rvq.units.learner import agent_reset as reset_step
from rvq.units.learner import agent_update as update_step


@structref.register
class AgentStateType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class AgentState(structref.StructRefProxy):
    """The compiled twin of rvq.agents.base.AgentState (same fields, same objects)."""


FIELDS = ("p", "tables", "ws", "fc", "scratch", "pend", "rng")
structref.define_proxy(AgentState, AgentStateType, list(FIELDS))


# A structure lives on numba's reference counting, which the engine's kernels run without
# (rvq.fast.jit): these kernels keep it on.
step = njit(cache=True, error_model="numpy")
inner = njit(cache=True, error_model="numpy", _nrt=False)


@step
def agent_state(p, tables, ws, fc, scratch, pend, rng):
    return AgentState(p, tables, ws, fc, scratch, pend, rng)


# Each call unpacks the structure once and runs the step without reference counting
# (rvq.fast.jit's kernel): with it on, every table and buffer the step passes around
# took an atomic increment and decrement, which tripled the cost of a step.

@step
def agent_act(s, obs, explore):
    return _act(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, obs, explore)


@step
def agent_update(s, obs, action, reward, next_obs, terminated):
    return _update(s.p, s.tables, s.ws, s.fc, s.scratch, s.pend, s.rng, obs, action, reward, next_obs, terminated)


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
