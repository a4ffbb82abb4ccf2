"""How a command agent runs its steps: the config as the rules' parameters, and the two engines.

rvq.units.single's steps read an AgentParams; :func:`step_params` fills it from an agent's
config by field name. :func:`readable_entries` and :func:`readable_batch_entries` are the steps as plain Python
(``engine="reference"``), bound to an agent's state as rvq.compiled.agent's compiled ones are, and
:func:`update_error` turns a step's answer into the error the agent raises.
"""

from __future__ import annotations

import functools
import types
import typing
from typing import Any, Literal

import numpy as np

from rvq.errors import ConfigError, NumericError, RvqError
from rvq.units import batch, learner, single
from rvq.units.learner import AgentParams


def readable_entries(state: single.AgentState) -> types.SimpleNamespace:
    """rvq.compiled.agent.entries' interface over the readable steps (``engine="reference"``), on float64 observations."""
    f64 = np.dtype(np.float64)
    return types.SimpleNamespace(act={f64: functools.partial(single.agent_act, state)},
                                 update={f64: functools.partial(single.agent_update, state)},
                                 reset=functools.partial(single.agent_reset, state))


def readable_batch_entries(state: single.AgentState, st: batch.Streams) -> types.SimpleNamespace:
    """rvq.compiled.agent.batch_entries' interface over the readable batch steps on ``st``, on float64 observations."""
    f64 = np.dtype(np.float64)
    return types.SimpleNamespace(act={f64: functools.partial(batch.agent_act_batch, state, st)},
                                 update={f64: functools.partial(_update_batch, state, st)},
                                 reset=functools.partial(batch.agent_reset_batch, state, st))


def _update_batch(state, st, obs, actions, rewards, next_obs, terminated, truncated, learn) -> int:
    """The readable twin of rvq.compiled.agent.agent_update_batch (which copies the observations to float64 first)."""
    if batch.batch_inputs(rewards, terminated, truncated, learn, st.done) < 0:
        return -1
    return batch.agent_update_batch(state, st, obs, actions, rewards, next_obs, terminated, st.done, learn)


def update_error(status: int, obs: Any, action: Any, next_obs: Any, kind: str, stream: int | None = None) -> RvqError:
    error = _update_error_of(status, obs, action, next_obs, kind)
    return error if stream is None else type(error)(f"stream {stream} of the batch: {error}")


def _update_error_of(status: int, obs: Any, action: Any, next_obs: Any, kind: str) -> RvqError:
    if status == single.BAD_OBS:
        return ConfigError(f"observation must be finite numbers, got {obs!r}")
    if status == single.BAD_NEXT_OBS:
        return ConfigError(f"next observation must be finite numbers, got {next_obs!r}")
    if status == single.BAD_ACTION:
        return ConfigError(f"action must be finite, got {action!r}")
    table = "Q" if status == single.Q_NOT_FINITE else {"rvq": "SRRV", "srv": "SRV"}.get(kind, "unit")
    return NumericError(f"the {table} table is no longer finite after this update (a reward or value overflowed)")


# --- the config's step parameters, by field name ---------------------------------------------

CONSTRUCTION_FIELDS = frozenset({"grid", "tilings", "obs_low", "obs_high", "commands", "command_layout",
                                 "command_centres", "q_init", "v_init", "features", "offsets", "tile_groups", "memory"})
"""Config fields that shape the agent when it is built, rather than parameters of its steps."""


def step_params(agent: Any) -> AgentParams:
    """AgentParams from the agent's structure and its config's fields of the same names.

    A Literal field becomes its value's number in rvq.units.learner.OPTION_CODES; every
    other config field that is not a construction field must be an AgentParams field
    (tests/agents check both, so a new option cannot be forgotten on the way to its rule).
    """
    cfg, commands = agent.config, agent.commands
    values: dict[str, Any] = {
        "kind": learner.KIND_CODES[agent.kind], "tilings": int(agent.fcmac.tilings),
        "centres": np.ascontiguousarray(commands.centres, dtype=np.float64),
        "half_widths": np.ascontiguousarray(commands.half_widths, dtype=np.float64),
        "action_low": np.asarray(commands.low, dtype=np.float64),
        "action_high": np.asarray(commands.high, dtype=np.float64), "circular": bool(commands.circular),
    }
    hints = _hints(type(cfg))
    defaults = AgentParams._field_defaults
    for name in AgentParams._fields:
        if name in values or not hasattr(cfg, name):
            continue
        value = getattr(cfg, name)
        if typing.get_origin(hints[name]) is Literal:
            value = learner.OPTION_CODES[name][value]
        values[name] = type(defaults[name])(value)
    return AgentParams(**values)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)

