"""The agent a user calls, compiled: CommandAgent's act, greedy and update over its own arrays.

rvq.units.single's agent_act / agent_update / agent_reset are the steps, rvq.units.batch's
the batch steps; here they are compiled (they and every rule they call are registered in
rvq.compiled.rules). The agent's parts travel in one :class:`AgentState`, a numba structure
built from the agent's tuples and Generator (rvq.units.single.AgentState) and a batch's
streams (rvq.units.batch.Streams): it holds the agent's arrays, not copies, and draws from
the agent's own Generator, so the readable and the compiled steps of one agent can even be
interleaved.

:func:`entries` hands the agent the compiled steps for its structure's type, bound to it,
which it calls without numba's dispatch (working out the structure's type at every call would
cost several times a greedy act). They run without reference counting and read the structure
through :func:`_payload`: numba's own field access takes a reference on each of its arrays
(the parts' 58, and a batch's 19 streams), which again costs more than the act, and a batch's
streams handed over as an argument would have to be unboxed at every call
(benchmarks/public_entries.py measures the public routes against these entries). They take the observations as the
environment gives them (float32 or float64, any strides) and copy them into the structure's
float64 buffers, which is what converting them in Python did, for a tenth of the time.
"""

from __future__ import annotations

from functools import partial
from types import SimpleNamespace

import numpy as np
from numba import typeof, types
from numba.core import cgutils
from numba.experimental import structref
from numba.extending import intrinsic

from rvq.compiled.jit import cached, leaf
from rvq.units.batch import agent_act_batch as act_batch_step
from rvq.units.batch import agent_reset_batch as reset_batch_step
from rvq.units.batch import agent_update_batch as update_batch_step
from rvq.units.batch import batch_inputs
from rvq.units.numerics import copy_into
from rvq.units.single import AgentState as Parts
from rvq.units.single import agent_act as act_step
from rvq.units.single import agent_reset as reset_step
from rvq.units.single import agent_update as update_step


@structref.register
class AgentStateType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class AgentState(structref.StructRefProxy):
    """rvq.units.single.AgentState compiled (same fields, same objects), with x / nx buffers and streams."""


# "streams", not "st": numba's generated constructor calls the structure it builds st
FIELDS = ("p", "tables", "ws", "fc", "scratch", "pend", "rng", "x", "nx", "streams")
structref.define_proxy(AgentState, AgentStateType, list(FIELDS))

# Building the structure needs numba's reference counting; the steps run without it (rvq.compiled.jit).
build = cached(error_model="numpy")
inner = cached(error_model="numpy", _nrt=False)


@build
def agent_state(p, tables, ws, fc, scratch, pend, rng, x, nx, streams):
    return AgentState(p, tables, ws, fc, scratch, pend, rng, x, nx, streams)


def new_state(parts, streams):
    """The compiled structure over an agent's parts (rvq.units.single.AgentState) and ``streams``
    (an rvq.units.batch.Streams, of no stream for the single steps), with its observation buffers."""
    d = parts.pend.obs.shape[0]
    return agent_state(*parts, np.empty(d), np.empty(d), streams)


@intrinsic
def _payload(typingctx, state_type, address):
    """``(parts, x, nx, st)`` of the structure of type ``state_type`` whose payload is at ``address``,
    parts an rvq.units.single.AgentState. No reference is taken: every bound step holds the structure (bound)."""
    s = state_type.instance_type
    fields = [s.field_dict[name] for name in FIELDS]
    parts_type = types.NamedTuple(fields[:7], Parts)
    signature = types.Tuple([parts_type, *fields[7:]])(state_type, address)

    def codegen(context, builder, sig, args):
        payload = payload_of(context, builder, s, args[1])
        values = [getattr(payload, name) for name in FIELDS]
        parts = context.make_tuple(builder, parts_type, values[:7])
        return context.make_tuple(builder, sig.return_type, [parts, *values[7:]])

    return signature, codegen


def payload_of(context, builder, struct_type, address):
    """In an intrinsic's code: the fields of the payload of type ``struct_type`` at ``address``, by name."""
    payload_type = struct_type.get_data_type()
    value_type = context.data_model_manager[payload_type].get_value_type()
    pointer = builder.inttoptr(address, value_type.as_pointer())
    return cgutils.create_struct_proxy(payload_type)(context, builder, ref=pointer)


NO64_1, NO32_1 = np.empty(0), np.empty(0, dtype=np.float32)
NO64_2, NO32_2 = np.empty((0, 0)), np.empty((0, 0), dtype=np.float32)
"""The empty array a step takes in the slot of the dtype its observations are not (:func:`entries`)."""


def entries(state) -> SimpleNamespace:
    """The compiled single steps for ``state``, bound to it, callable without numba's dispatch.

    ``act[dtype](obs, explore)``, ``update[dtype](obs, action, reward, next_obs, terminated)``
    and ``reset()`` take one observation (1-D, float32 or float64), a float32 action, a
    float and a bool. The caller checks the types and shapes (a wrong one would be read as
    the declared one); each step holds ``state``. Each is compiled, or loaded from the cache, here.

    Each step is compiled once, for both dtypes: it takes a float64 and a float32 observation and
    reads the one that is not empty. A step per dtype had numba optimise the whole step's code once
    more for each (a third of the agent's compile).
    """
    s, bound_to = bound(state)
    o64, o32 = types.Array(types.float64, 1, "A"), types.Array(types.float32, 1, "A")
    act = agent_act.compile((*s, o64, o32, types.boolean))
    update = agent_update.compile((*s, o64, o64, o32, types.Array(types.float32, 1, "A"), types.float64, o32,
                                   types.boolean))
    act64, update64 = bound_to(act), bound_to(update)
    return SimpleNamespace(
        act={F32: bound_to(act, NO64_1), F64: lambda obs, explore: act64(obs, NO32_1, explore)},
        update={F32: bound_to(update, NO64_1, NO64_1),
                F64: lambda obs, action, reward, next_obs, terminated: update64(obs, next_obs, NO32_1, action, reward,
                                                                                NO32_1, terminated)},
        reset=bound_to(agent_reset.compile(s)))


def batch_entries(state) -> SimpleNamespace:
    """:func:`entries` for batches over the structure's streams (N of them, see :func:`new_state`).

    ``act[dtype](obs, explore, actions)``, ``update[dtype](obs, actions, rewards, next_obs,
    terminated, truncated, learn)`` and ``reset(which)``: obs (N, d) float32 or float64,
    actions float32 (N, k) (act's C-contiguous), rewards float64 (N,), flags bool (N,), N the
    structure's own number of streams. The caller checks all of it: a wrong type would be
    read as the declared one, and a longer batch past the streams' ends. Compiled apart from
    the single steps, at the first batch; one compiled step serves every N and both dtypes.
    """
    s, bound_to = bound(state)
    flags = types.Array(types.boolean, 1, "A")
    o64, o32 = types.Array(types.float64, 2, "A"), types.Array(types.float32, 2, "A")
    act = agent_act_batch.compile((*s, o64, o32, types.boolean, types.Array(types.float32, 2, "C")))
    update = agent_update_batch.compile((*s, o64, o64, o32, types.Array(types.float32, 2, "A"),
                                         types.Array(types.float64, 1, "A"), o32, flags, flags, flags))
    act64, update64 = bound_to(act), bound_to(update)
    return SimpleNamespace(
        act={F32: bound_to(act, NO64_2),
             F64: lambda obs, explore, actions: act64(obs, NO32_2, explore, actions)},
        update={F32: bound_to(update, NO64_2, NO64_2),
                F64: lambda obs, actions, rewards, next_obs, terminated, truncated, learn: update64(
                    obs, next_obs, NO32_2, actions, rewards, NO32_2, terminated, truncated, learn)},
        reset=bound_to(agent_reset_batch.compile((*s, flags))))


F32, F64 = np.dtype(np.float32), np.dtype(np.float64)


def bound(state):
    """A step's first two argument types (the structure's type, a compile-time constant, and its
    payload's address), and a function binding a step compiled for them, and any leading arguments
    after them, to ``state``.

    A bound step holds ``state`` (``.state``): it reads the structure's memory at that address,
    so the structure must live as long as any step bound to it."""
    t = typeof(state)

    def bind(entry, *leading):
        step = partial(entry, t, state._meminfo.data, *leading)
        step.state = state
        return step

    return (types.TypeRef(t), types.uintp), bind


# A step takes the structure's address, not its parts: handed over as arguments, the parts' 58
# arrays are some 400 numbers to pass at every call. It copies the observations into the
# structure's float64 buffers, from whichever of its two observation arguments is not empty.

@leaf
def take(buffer, obs64, obs32):
    """``obs32`` (float32 widened exactly) or, when it is empty, ``obs64`` into ``buffer``."""
    if obs32.shape[0] > 0:
        copy_into(buffer, obs32, buffer.shape[0])
    else:
        copy_into(buffer, obs64, buffer.shape[0])


@leaf
def take_rows(buffer, obs64, obs32):
    """:func:`take` row by row, for a batch's first ``obs.shape[0]`` rows."""
    if obs32.shape[0] > 0:
        for i in range(obs32.shape[0]):
            copy_into(buffer[i], obs32[i], obs32.shape[1])
    else:
        for i in range(obs64.shape[0]):
            copy_into(buffer[i], obs64[i], obs64.shape[1])


@inner
def agent_act(t, address, obs64, obs32, explore):
    parts, x, nx, st = _payload(t, address)
    take(x, obs64, obs32)
    return act_step(parts, x, explore)


@inner
def agent_update(t, address, obs64, next64, obs32, action, reward, next32, terminated):
    parts, x, nx, st = _payload(t, address)
    take(x, obs64, obs32)
    take(nx, next64, next32)
    return update_step(parts, x, action, reward, nx, terminated)


@inner
def agent_reset(t, address):
    reset_step(_payload(t, address)[0])


# --- a batch of streams (rvq.units.batch) --------------------------------------------------

@inner
def agent_act_batch(t, address, obs64, obs32, explore, actions):
    parts, x, nx, st = _payload(t, address)
    take_rows(st.batch_obs, obs64, obs32)
    return act_batch_step(parts, st, st.batch_obs, explore, actions)


@inner
def agent_update_batch(t, address, obs64, next64, obs32, actions, rewards, next32, terminated, truncated, learn):
    """-1 when a learning stream's reward is not finite (nothing learnt), else rvq.units.batch.agent_update_batch's
    answer. Readable twin: rvq.agents.steps' _update_batch, which takes float64 observations as they are."""
    parts, x, nx, st = _payload(t, address)
    if batch_inputs(rewards, terminated, truncated, learn, st.done) < 0:
        return -1
    take_rows(st.batch_obs, obs64, obs32)
    take_rows(st.batch_next_obs, next64, next32)
    return update_batch_step(parts, st, st.batch_obs, actions, rewards, st.batch_next_obs, terminated, st.done,
                             learn)


@inner
def agent_reset_batch(t, address, which):
    parts, x, nx, st = _payload(t, address)
    reset_batch_step(parts, st, which)
