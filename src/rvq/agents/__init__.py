"""Agents for box observation and action spaces: Q, SRV-Q and RVQ over FCMAC-aggregated states."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents.agent_file import read_agent_file
from rvq.agents.base import AGENT_KINDS, Agent, CommandAgent, build_from_file
from rvq.agents.commands import CommandSet
from rvq.agents.config import CommandAgentConfig
from rvq.agents.rvq_agent import RVQAgent, RVQConfig
from rvq.agents.srv_q import SRVQAgent, SRVQConfig
from rvq.config import from_mapping
from rvq.errors import ConfigError

QAgent = CommandAgent
QConfig = CommandAgentConfig

__all__ = ["AGENT_KINDS", "Agent", "CommandSet", "QAgent", "QConfig", "RVQAgent", "RVQConfig",
           "SRVQAgent", "SRVQConfig", "config_class", "load_agent", "make_agent"]


def config_class(kind: str) -> type:
    if kind not in AGENT_KINDS:
        raise ConfigError(f"unknown agent '{kind}' (known: {', '.join(sorted(AGENT_KINDS))})")
    return AGENT_KINDS[kind].config_class


def make_agent(kind: str, observation_space: Any, action_space: Any, config: Any = None,
               *, seed: int | np.random.Generator | None = None, engine: str = "auto") -> CommandAgent:
    """An agent of ``kind`` (``q``, ``srv`` or ``rvq``); ``config`` a dataclass, a mapping or None.

    ``engine``: ``auto`` (compiled steps when numba is importable), ``fast`` or ``reference``.
    """
    cls = AGENT_KINDS.get(kind)
    if cls is None:
        raise ConfigError(f"unknown agent '{kind}' (known: {', '.join(sorted(AGENT_KINDS))})")
    if isinstance(config, dict):
        config = from_mapping(cls.config_class, config)
    return cls(observation_space, action_space, config, seed=seed, engine=engine)


def load_agent(path: str | Path, *, seed: int | np.random.Generator | None = None,
               engine: str = "auto") -> CommandAgent:
    """Read any agent written by ``save``; a corrupt or mismatched file is a CheckpointError."""
    meta, arrays = read_agent_file(path)
    return build_from_file(None, meta, arrays, path, seed, engine)
