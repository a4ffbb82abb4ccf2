"""How a command agent runs its steps: the config as the rules' parameters, and the two engines.

rvq.units.learner's steps read an AgentParams; :func:`step_params` fills it from an agent's
config by field name. :data:`READABLE_STEPS` are the steps as plain Python (``engine=
"reference"``), under the names of their compiled kernels in rvq.fast, and
:func:`update_error` turns a step's answer into the error the agent raises.
"""

from __future__ import annotations

import functools
import sys
import types
import typing
from typing import Any, Literal

import numpy as np

from rvq.errors import ConfigError, NumericError, RvqError
from rvq.units import batch, learner
from rvq.units.learner import AgentParams


def note_first_compile(k: Any) -> None:
    """Say so, once, before the first step on a machine waits for numba to compile the agent's steps."""
    from rvq.fast.cache import is_compiled  # numba's cache index: rvq.fast.kernels() imported numba already

    if not all(is_compiled(kernel) for kernel in (k.agent_state, k.agent_act, k.agent_update)):
        print("rvq: compiling the agent's steps for this machine (a minute or two, once; 'rvq compile' does it "
              "ahead)", file=sys.stderr, flush=True)


READABLE_STEPS = types.SimpleNamespace(
    agent_act=learner.agent_act, agent_update=learner.agent_update, agent_reset=learner.agent_reset,
    agent_act_batch=batch.agent_act_batch, agent_update_batch=batch.agent_update_batch,
    agent_reset_batch=batch.agent_reset_batch)
"""The steps as the readable rules (engine="reference"), by the names of their compiled kernels."""


def update_error(status: int, obs: Any, action: Any, next_obs: Any, kind: str, stream: int | None = None) -> RvqError:
    error = _update_error_of(status, obs, action, next_obs, kind)
    return error if stream is None else type(error)(f"stream {stream} of the batch: {error}")


def _update_error_of(status: int, obs: Any, action: Any, next_obs: Any, kind: str) -> RvqError:
    if status == learner.BAD_OBS:
        return ConfigError(f"observation must be finite numbers, got {obs!r}")
    if status == learner.BAD_NEXT_OBS:
        return ConfigError(f"next observation must be finite numbers, got {next_obs!r}")
    if status == learner.BAD_ACTION:
        return ConfigError(f"action must be finite, got {action!r}")
    table = "Q" if status == learner.Q_NOT_FINITE else {"rvq": "SRRV", "srv": "SRV"}.get(kind, "unit")
    return NumericError(f"the {table} table is no longer finite after this update (a reward or value overflowed)")


# --- the config's step parameters, by field name ---------------------------------------------

CONSTRUCTION_FIELDS = frozenset({"grid", "tilings", "obs_low", "obs_high", "commands", "command_layout",
                                 "q_init", "v_init"})
"""Config fields that shape the agent when it is built, rather than parameters of its steps."""

_KIND_CODES = {"q": learner.Q, "srv": learner.SRV, "rvq": learner.RVQ}


def step_params(agent: Any) -> AgentParams:
    """AgentParams from the agent's structure and its config's fields of the same names.

    A Literal field becomes the position of its value among the Literal's values; every
    other config field that is not a construction field must be an AgentParams field
    (tests/agents check both, so a new option cannot be forgotten on the way to its rule).
    """
    cfg, commands = agent.config, agent.commands
    values: dict[str, Any] = {
        "kind": _KIND_CODES[agent.kind], "tilings": int(agent.fcmac.tilings),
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
            value = typing.get_args(hints[name]).index(value)
        values[name] = type(defaults[name])(value)
    return AgentParams(**values)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)

