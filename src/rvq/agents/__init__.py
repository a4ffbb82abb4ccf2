"""Agents for box observation and action spaces: Q, SRV-Q and RVQ over FCMAC-aggregated states."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents.agent_file import read_agent_file
from rvq.agents.base import AGENT_KINDS, Agent, CommandAgent, as_generator, build_from_file
from rvq.agents.commands import CommandSet
from rvq.agents.config import CommandAgentConfig
from rvq.agents.from_env import GYM_AGENT, GYM_RVQ, EnvSetup, config_for_env
from rvq.agents.inputs import is_env, is_space
from rvq.agents.rvq_agent import RVQAgent, RVQConfig
from rvq.agents.schedule import LearnSchedule
from rvq.agents.srv_q import SRVQAgent, SRVQConfig
from rvq.compiled import resolve_engine
from rvq.config import from_mapping
from rvq.errors import ConfigError

QAgent = CommandAgent
"""Q-learning over the commands alone (``make_agent("q", ...)``): RVQAgent and SRVQAgent add a refinement unit to it."""
QConfig = CommandAgentConfig
"""QAgent's config: the keys every agent kind has (RVQConfig and SRVQConfig add their unit's)."""

__all__ = ["AGENT_KINDS", "GYM_AGENT", "GYM_RVQ", "Agent", "CommandSet", "EnvSetup", "LearnSchedule", "QAgent", "QConfig",
           "RVQAgent", "RVQConfig", "SRVQAgent", "SRVQConfig", "config_class", "config_for_env", "load_agent",
           "make_agent"]


def config_class(kind: str) -> type:
    """The config dataclass of agent ``kind``: RVQConfig for ``rvq``, SRVQConfig for ``srv``, QConfig for ``q``."""
    if kind not in AGENT_KINDS:
        raise ConfigError(f"unknown agent '{kind}' (known: {', '.join(sorted(AGENT_KINDS))})")
    return AGENT_KINDS[kind].config_class


def make_agent(kind: str, env_or_observation_space: Any, action_space: Any = None, config: Any = None,
               *, seed: int | np.random.Generator | None = None, engine: str = "auto",
               setup: EnvSetup | None = None) -> CommandAgent:
    """An agent of ``kind`` (``q``, ``srv`` or ``rvq``) for an environment, or for its two spaces.

    ``make_agent(kind, env)``: the config ``rvq train gym:`` derives for ``env`` (rvq.agents.from_env:
    the warm-up rollout plays on ``env``, from base seed ``seed``, 0 unless an int), ``learn`` runs that
    command's annealing and time limit, and ``env`` is the one ``learn`` trains on unless given another.
    ``setup`` (an EnvSetup) changes what is derived and the annealing.

    ``make_agent(kind, observation_space, action_space)``: the config class's own defaults (``RVQConfig()``:
    the paper's 9 x 5 grid and 4 headings; rvq.experiments.presets lists every named set beside them),
    ``learn`` the plain loop.

    ``config``: a dataclass (taken as given), a mapping (over the defaults; with an env, the keys it
    sets are not derived) or None. ``engine``: ``auto`` (compiled steps when numba is importable),
    ``fast`` or ``reference``.
    """
    cls = AGENT_KINDS.get(kind)
    if cls is None:
        raise ConfigError(f"unknown agent '{kind}' (known: {', '.join(sorted(AGENT_KINDS))})")
    as_generator(seed)  # checks it, before an env's warm-up rollout takes it as its base seed
    if not is_env(env_or_observation_space):
        if action_space is None:
            raise ConfigError("make_agent takes an environment, or an observation space and an action space: "
                              "pass env, or env.observation_space and env.action_space")
        if setup is not None:
            raise ConfigError("setup applies to an agent built from an environment: pass env instead of its spaces")
        if isinstance(config, dict):
            config = from_mapping(cls.config_class, config)
        return cls(env_or_observation_space, action_space, config, seed=seed, engine=engine)
    env = env_or_observation_space
    if action_space is not None:
        if config is not None or is_space(action_space):
            raise ConfigError("an environment brings its own action space: pass make_agent(kind, env, config), or "
                              "make_agent(kind, env.observation_space, env.action_space, config)")
        config = action_space  # make_agent(kind, env, config), positionally
    setup = setup if setup is not None else EnvSetup()
    base_seed = int(seed) if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) else 0
    config, _ = config_for_env(kind, env, config, setup=setup, seed=base_seed)
    agent = cls(env.observation_space, env.action_space, config, seed=seed, engine=engine)
    agent.schedule = setup.schedule(env)
    agent.env = env
    return agent


def load_agent(path: str | Path, env: Any = None, *, seed: int | np.random.Generator | None = None,
               engine: str = "auto") -> CommandAgent:
    """Read any agent written by ``save``; a corrupt or mismatched file is a CheckpointError.

    ``env``: the environment ``learn`` trains on, whose spaces must be the file's.
    """
    as_generator(seed)  # the arguments' own errors, not the file's
    resolve_engine(engine)
    meta, arrays = read_agent_file(path)
    return build_from_file(None, meta, arrays, path, seed, engine, env)
