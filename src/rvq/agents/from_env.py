"""An agent built from a Gymnasium environment, with the defaults and the schedule of ``rvq train gym:``.

``EnvSetup`` holds what an agent takes from its task: the gym agents' own defaults (``GYM_AGENT``, and
``GYM_RVQ`` for RVQ's units), which values are derived from the task (rvq.agents.gym_defaults), the warm-up rollout that measures
it, and the annealing of ``learn``. ``rvq train gym:``'s config (rvq.experiments.gym_task.GymTaskConfig)
is an ``EnvSetup`` with a run's fields added, so ``make_agent(kind, env)`` and the CLI derive the same
config from the same code.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from rvq.agents.config import CommandAgentConfig
from rvq.agents.gym_defaults import DEFAULT_DERIVE, derive_agent_config, without_given
from rvq.agents.inputs import box_space
from rvq.agents.rvq_agent import RVQConfig
from rvq.agents.schedule import LearnSchedule
from rvq.agents.srv_q import SRVQConfig
from rvq.config import from_mapping, to_dict
from rvq.errors import ConfigError

GYM_AGENT = {"command_layout": "grid", "command_centres": "bounds", "q_features": "fcmac", "grid": (9,),
             "q_step": "normalised", "features": "tiles", "memory": 1 << 16, "trace_lambda": 0.9}
"""The gym agents' own defaults, chosen across the suite on its tuning seeds (docs/gym.md). ``q_step =
normalised``: alpha is the fraction of its error that Q(x, a) corrects whatever the observation's dimensions
and tilings (the navigation and bar agents keep the paper's plain LMS step and FCMAC, on which their results
were measured). Tile coding (``features = tiles``, its grid and tilings derived from the dimensions) hashed
into 2^16 rows, and Watkins's Q(lambda) at 0.9. Commands from bound to bound: a saturated push is then a
command's centre, where the units would otherwise have to learn their way to the box's edge (docs/gym.md).
``grid = [9]`` is the FCMAC's, where a user sets ``features = fcmac``."""

GYM_RVQ = {"mean_offset_rate": 0.5, "record_step": 0.5, "centre_rate": 0.25}
"""The gym RVQ agent's own defaults beside ``GYM_AGENT``, chosen across the suite on its tuning seeds
(docs/gym.md): half its exploring steps act at the unit's recorded action, so Q learns what a command does
at the action the greedy policy takes, and the record is re-measured there; a better trial moves the record
half way to it, so the record averages the trials that beat it rather than keeping the luckiest of a noisy
one-step advantage (the navigation agent's record moves 0.2 of the way, for the same reason); a quarter of
them act at the command's centre, and the greedy policy leaves the centre only once the record beats it, since
with commands from bound to bound the centre is often the best action already."""


MAX_WARMUP_EPISODES = 1000
"""The most random episodes the warm-up plays: its measures settle within a few, and it runs before training."""


@dataclass(frozen=True)
class EnvSetup:
    """What an agent takes from the task it is built for, and how ``learn`` trains it (docs/gym.md)."""

    derive: tuple[str, ...] = DEFAULT_DERIVE
    """Agent defaults derived from the task (docs/gym.md): gamma, reward_scale, q_init, obs_bounds, tilings, grid,
    commands (a product over every dimension of a d-D action).
    The CLI drops the ones the user sets; a run's config.toml holds the derived values and ``derive = []``."""
    alpha_end: float = 0.1
    """Q's learning rate at the end of training, as a fraction of the agent's ``alpha``: it falls linearly with
    the share of the budget (episodes, or ``steps``; ``total_timesteps`` in ``learn``) done, set before each
    training episode. 1: constant. A constant step keeps Q, and with it the greedy policy, moving by alpha
    times each error to the end; a falling one lets the last episodes settle it (docs/gym.md)."""
    epsilon_end: float = 0.1
    """The exploration rate at the end of training, as a fraction of the agent's ``epsilon``, falling as
    ``alpha_end`` does. 1: constant."""
    warmup_episodes: int = 5
    """Random-action episodes that measure the task before training (reward scale, optimistic Q, unbounded
    observation bounds); 0 (``--no-warmup``): none, and an unbounded box needs obs_low / obs_high. At most
    MAX_WARMUP_EPISODES."""
    max_episode_steps: int = 0
    """0: the environment's own time limit."""
    rvq: RVQConfig = field(default_factory=lambda: RVQConfig(**GYM_AGENT, **GYM_RVQ))
    srv: SRVQConfig = field(default_factory=lambda: SRVQConfig(**GYM_AGENT))
    q: CommandAgentConfig = field(default_factory=lambda: CommandAgentConfig(**GYM_AGENT))
    """Grids of one entry are repeated over every observation dimension."""

    def __post_init__(self) -> None:
        if not 0 <= self.warmup_episodes <= MAX_WARMUP_EPISODES:
            raise ConfigError(f"warmup_episodes must lie in [0, {MAX_WARMUP_EPISODES}] (MAX_WARMUP_EPISODES), got "
                              f"{self.warmup_episodes}: set warmup_episodes = 0 to skip the warm-up (5 by default)")
        if self.max_episode_steps < 0:
            raise ConfigError(f"max_episode_steps must be non-negative, got {self.max_episode_steps}: "
                              "set max_episode_steps = 0 for the environment's own time limit")
        LearnSchedule(self.alpha_end, self.epsilon_end)  # its refusals name the field and what to set

    def kind_config(self, kind: str, n_obs: int) -> Any:
        """The table of agent ``kind``, its one-entry grid repeated over ``n_obs`` observation dimensions."""
        cfg = {"rvq": self.rvq, "srv": self.srv, "q": self.q}[kind]
        if len(cfg.grid) == 1 and n_obs > 1:
            cfg = dataclasses.replace(cfg, grid=cfg.grid * n_obs)
        return cfg

    def steps_cap(self, env: Any) -> int:
        if self.max_episode_steps:
            return self.max_episode_steps
        spec_limit = env.spec.max_episode_steps if env.spec is not None else None
        return int(spec_limit or 1000)

    def schedule(self, env: Any) -> LearnSchedule:
        """The schedule ``learn`` runs on ``env``: this setup's annealing, episodes cut at its time limit."""
        return LearnSchedule(self.alpha_end, self.epsilon_end, self.steps_cap(env))


def env_name(env: Any) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(getattr(env, "unwrapped", env)).__name__


def config_for_env(kind: str, env: Any, config: Any = None, *, setup: EnvSetup | None = None,
                   seed: int = 0) -> tuple[Any, list[str]]:
    """The agent config ``rvq train gym:`` derives for ``env`` (base seed ``seed``), and a note per derived value.

    ``config``: None derives every value ``setup.derive`` names; a mapping overlays the gym agent's
    defaults and is never derived over (as ``--set`` on the CLI); a config dataclass is taken as it is.
    The warm-up rollout plays ``setup.warmup_episodes`` random episodes on ``env`` itself.
    """
    setup = setup if setup is not None else EnvSetup()
    if kind not in ("rvq", "srv", "q"):
        raise ConfigError(f"unknown agent '{kind}' (known: q, rvq, srv)")
    # before the warm-up rollout, which reads both boxes' bounds
    dims = box_space(getattr(env, "observation_space", None), "observation").shape[0]
    box_space(getattr(env, "action_space", None), "action")
    if config is not None and not isinstance(config, Mapping):
        return config, []
    given = dict(config or {})
    if given:
        table = getattr(setup, kind)
        setup = dataclasses.replace(setup, derive=without_given(setup.derive, set(given)),
                                    **{kind: from_mapping(type(table), {**to_dict(table), **given})})
    agent_cfg = setup.kind_config(kind, dims)
    if not setup.derive:
        return agent_cfg, []
    # derive_agent_config reads a run's config duck-typed; an agent's base seed is its own seed
    run = types.SimpleNamespace(derive=setup.derive, warmup_episodes=setup.warmup_episodes, base_seed=seed,
                                env_id=env_name(env), steps_cap=setup.steps_cap)
    return derive_agent_config(run, env, agent_cfg)
