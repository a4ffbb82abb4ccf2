"""Reading a run's agent file against the run's own ``config.toml``.

An agent file is valid on its own (rvq.agents.base.read_agent_file) yet may belong to
another run: a slave's file copied over a master's, a q4 agent in an rvq folder, a seed
left from an earlier run. The run's readers (``rvq plot``, ``rvq transfer``) load through
:func:`load_run_agent`, which compares what the file records (kind, role, the observation
and action sizes, the fields that shape the tables) with what the run's config trains.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents.agent_file import read_agent_file
from rvq.agents.base import CommandAgent, build_from_file
from rvq.config import to_dict
from rvq.errors import CheckpointError

SHAPING_FIELDS = ("grid", "tilings", "commands", "command_layout", "command_centres")
"""Config fields that decide an agent's tables: a file that differs in one was trained for another run."""


def load_run_agent(path: str | Path, *, kind: str, role: str, config: Any, obs_dims: int, act_dims: int,
                   seed: int | np.random.Generator | None = None, engine: str = "auto") -> CommandAgent:
    """The agent in ``path``, refused with a CheckpointError naming the file unless it is the run's ``role``."""
    meta, arrays = read_agent_file(path)
    if meta["kind"] != kind:
        raise CheckpointError(f"{path}: holds a '{meta['kind']}' agent, but config.toml trains '{kind}' agents")
    recorded = meta.get("role")  # files of format 1 do not say
    if recorded is not None and recorded != role:
        raise CheckpointError(f"{path}: holds the {recorded}'s agent, not the {role}'s")
    for what, key, want in (("observes", "obs_low", obs_dims), ("acts with", "act_low", act_dims)):
        got = len(meta[key]) if isinstance(meta[key], list) else None
        if got != want:
            raise CheckpointError(f"{path}: the agent {what} {got} numbers, the {role} of config.toml {want}")
    expected = to_dict(config)
    file_config = meta["config"] if isinstance(meta["config"], dict) else {}
    for name in SHAPING_FIELDS:
        if name in expected and name in file_config and file_config[name] != expected[name]:
            raise CheckpointError(f"{path}: {name} is {file_config[name]!r} in the agent file, "
                                  f"{expected[name]!r} in config.toml")
    return build_from_file(None, meta, arrays, path, seed, engine)
