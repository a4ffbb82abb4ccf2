"""Agent defaults derived from a Gymnasium task (``rvq train gym:ENV_ID``; docs/gym.md).

The agents' own defaults were chosen on the paper's navigation task (rewards of about 1,
episodes of a few dozen steps). A gym task says enough about itself to set the values that
depend on its scale: its time limit, its ``reward_threshold``, its observation box, and what
a short random rollout sees. Each derivation is named in ``GymTaskConfig.derive``; one the
user set explicitly is not derived, and the resolved run records the derived numbers in its
``config.toml`` with ``derive = []``, so a re-run from that file repeats them.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from rvq.agents.inputs import reward_number
from rvq.errors import ConfigError

DERIVABLE = ("gamma", "reward_scale", "q_init", "obs_bounds", "tilings", "grid", "commands")
DEFAULT_DERIVE = DERIVABLE
"""What a run derives unless told: everything. ``tilings`` was opt-in while Q's step was plain LMS, whose
move of Q(x, a) shrinks as 1 / tilings; the gym agents' normalised step (``q_step``, rvq.agents.from_env.GYM_AGENT)
moves it by alpha times its error however many tilings there are (docs/gym.md)."""
FIELDS = {"gamma": ("gamma",), "reward_scale": ("reward_scale",), "q_init": ("q_init",),
          "obs_bounds": ("obs_low", "obs_high"), "tilings": ("tilings",), "grid": ("grid",),
          "commands": ("commands", "command_layout")}
"""The agent-config fields each derivation sets: a user who sets one of them keeps it (``--commands 5``
alone on a 2-D action is the ``grid`` layout's: 5 parts along dimension 0)."""

HORIZON_FRACTION = 0.1
"""gamma = 1 - 1 / (HORIZON_FRACTION * time limit): the discount's horizon is a tenth of an episode."""
GAMMA_RANGE = (0.9, 0.999)
MAX_TILINGS_DIMS = 4
"""The FCMAC: each tiling adds 2^dims active cells (their cost per step): beyond 4 dimensions one tiling is kept."""
TILINGS = 4
TILE_TILINGS = 32
"""Tile coding reads one row per tiling whatever the dimensions. The asymmetric offsets (k x (1, 3, 5, ...)
modulo the tilings, in 1 / tilings of a tile) repeat once 2 x dims passes the tilings: 8 tilings gave the 6-D
acrobot's dimensions 0 and 4, and 1 and 5, the same offsets. Sutton & Barto (2nd ed., 9.5.4) ask for a power
of 2 of at least 4 x dims. 32 was chosen across the suite on its tuning seeds (docs/gym.md), for rvq against
8, 16 and 64, for srv and q against 8; past 8 dimensions its offsets repeat again."""
TILE_GRID = (4, 8)
TILES_PER_TILING = 1296
"""Tiles per dimension: the largest n in TILE_GRID with n^dims <= TILES_PER_TILING = 6^4 (8 up to 3-D,
6 in 4-D, 4 from 5-D on). A tile is as wide as generalisation reaches, so more dimensions get wider tiles: the
same budget of visits then meets each tile about as often (docs/gym.md's choice across the suite)."""
PRODUCT_PARTS = ((3, 3), (2, 6))
"""(parts per dimension, up to this many action dimensions) of the ``product`` commands a d-D action
(d >= 2) gets: 3 x 3 or 3 x 3 x 3 for d = 2, 3 (a low, a middle and a high value of every coordinate),
2^d, at most 64, for d = 4-6. Q holds a column per command in every cell, each learnt from its own
visits, so a larger action keeps the ``grid`` layout's parts along dimension 0 alone; a 1-D action keeps
its 4 parts and the run it had before this derivation."""
BOUNDS_MARGIN = 0.1
"""Bounds seen in the warm-up rollout are widened by this fraction of their range on each side."""


class UnboundedBoxWarning(UserWarning):
    """An observation box unbounded in some dimension, aggregated over the range the warm-up rollout visited."""


@dataclass(frozen=True)
class Rollout:
    """What uniformly random actions met: per-step rewards, episode returns, observation range."""

    rewards: np.ndarray
    returns: np.ndarray
    obs_min: np.ndarray
    obs_max: np.ndarray


def random_rollout(env: Any, episodes: int, cap: int, rng: np.random.Generator) -> Rollout:
    low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
    shape = env.observation_space.shape
    rewards, returns, seen = [], [], []
    for _ in range(episodes):
        obs, _ = env.reset(seed=int(rng.integers(2**31)))
        seen.append(_rollout_observation(obs, shape, "reset"))
        total = 0.0
        for _ in range(cap):
            obs, r, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(np.float32))
            rewards.append(_rollout_reward(r))
            seen.append(_rollout_observation(obs, shape, "step"))
            total += rewards[-1]
            if terminated or truncated:
                break
        returns.append(total)
    obs_seen = np.stack(seen)
    return Rollout(np.array(rewards), np.array(returns), obs_seen.min(axis=0), obs_seen.max(axis=0))


def _rollout_observation(obs: Any, shape: tuple, where: str) -> np.ndarray:
    """An observation of the warm-up rollout as float64, refused in one line when it is not the space's shape."""
    try:
        x = np.asarray(obs, dtype=np.float64)
    except (TypeError, ValueError):
        x = None
    if x is None or x.shape != shape:
        raise ConfigError(f"a random rollout of the environment got an observation from {where}() that is not numbers "
                          f"of the observation space's shape {shape}: {obs!r:.80}")
    return x


def _rollout_reward(r: Any) -> float:
    try:
        return reward_number(r)  # the agent's update takes a reward by the same rule
    except (TypeError, ValueError):
        raise ConfigError(f"a random rollout of the environment got a reward that is not a number: {r!r:.80}") from None


def gamma_for(time_limit: int) -> float:
    """The discount whose horizon 1 / (1 - gamma) is a tenth of the time limit, within GAMMA_RANGE."""
    lo, hi = GAMMA_RANGE
    return float(min(hi, max(lo, 1.0 - 1.0 / (HORIZON_FRACTION * time_limit))))


def reward_scale_for(threshold: float | None, rollout: Rollout | None) -> tuple[float, str]:
    """|reward_threshold| where the spec has one, else the range of the random rollout's per-step rewards."""
    if threshold is not None and math.isfinite(threshold) and threshold != 0.0:
        return abs(float(threshold)), f"|reward_threshold| = {abs(threshold):g}"
    assert rollout is not None
    if not np.isfinite(rollout.rewards).all():
        bad = float(rollout.rewards[~np.isfinite(rollout.rewards)][0])
        raise ConfigError(f"a random rollout of the environment returned a reward of {bad!r}: the environment (or "
                          "its env_kwargs) gives rewards that are not finite numbers")
    scale = float(rollout.rewards.max() - rollout.rewards.min()) if rollout.rewards.size else 0.0
    if not (math.isfinite(scale) and scale > 0.0):
        raise ConfigError(f"the reward scale from a random rollout is {scale!r} (every reward was the same): "
                          "give it as --set AGENT.reward_scale=X")
    return scale, f"range of {rollout.rewards.size} random steps' rewards = {scale:.4g}"


def q_init_for(threshold: float | None, rollout: Rollout, gamma: float) -> tuple[float, str]:
    """An optimistic start: the tightest upper bound on the discounted value that the warm-up and the spec give.

    Q-values above any value that is reached make every untried command look better than a
    tried one, so the greedy choice explores until values fall to what is achievable; the
    further above, the longer that takes. Where random steps earned a positive reward r, no
    state is worth more than r / (1 - gamma) if r is the most a step earns, nor more than a
    positive reward threshold (an undiscounted return): the smaller of the two. Where no
    positive reward was seen, the task's rewards may be costs (a cost per step until a goal):
    0, or a positive threshold, is then above every value a policy can reach without it.
    """
    best = float(rollout.rewards.max())
    limit = float(threshold) if threshold is not None and math.isfinite(threshold) and threshold > 0.0 else None
    if best > 0.0:
        forever = best / (1.0 - gamma)
        if limit is not None and limit < forever:
            return limit, f"reward_threshold = {limit:g}, below the best random reward / (1 - gamma) = {forever:.4g}"
        return forever, f"best random reward / (1 - gamma) = {forever:.4g}"
    if limit is not None:
        return limit, f"reward_threshold = {limit:g} (no random step earned a positive reward)"
    return 0.0, "0 (no random step earned a positive reward, and no positive reward_threshold)"


def derive_agent_config(cfg: Any, env: Any, agent_cfg: Any) -> tuple[Any, list[str]]:
    """``agent_cfg`` with the derivations of ``cfg.derive`` applied, and one note per derived value."""
    derive = set(cfg.derive)
    unknown = derive - set(DERIVABLE)
    if unknown:
        raise ConfigError(f"derive: unknown default '{sorted(unknown)[0]}' (known: {', '.join(DERIVABLE)})")
    spec = env.spec
    threshold = spec.reward_threshold if spec is not None else None
    cap = cfg.steps_cap(env)
    low, high = env.observation_space.low.astype(np.float64), env.observation_space.high.astype(np.float64)
    unbounded = ~(np.isfinite(low) & np.isfinite(high))
    needs_bounds = bool(unbounded.any()) and agent_cfg.obs_low is None
    if needs_bounds and ("obs_bounds" not in derive or cfg.warmup_episodes == 0):
        dims = ", ".join(str(i) for i in np.flatnonzero(unbounded))
        raise ConfigError(f"{cfg.env_id}: observation dimensions {dims} are unbounded and the warm-up rollout is off: "
                          "give AGENT.obs_low and AGENT.obs_high")
    rollout = None
    wants_rollout = ("q_init" in derive or needs_bounds
                     or ("reward_scale" in derive and hasattr(agent_cfg, "reward_scale") and threshold is None))
    if wants_rollout and cfg.warmup_episodes > 0:
        rng = np.random.default_rng(np.random.SeedSequence(cfg.base_seed, spawn_key=(2**31 - 1,)))
        rollout = random_rollout(env, cfg.warmup_episodes, cap, rng)
    changes: dict[str, Any] = {}
    notes: list[str] = []
    if "gamma" in derive:
        changes["gamma"] = gamma_for(cap)
        notes.append(f"gamma = {changes['gamma']:.6g} (time limit {cap})")
    gamma = changes.get("gamma", agent_cfg.gamma)
    if "reward_scale" in derive and hasattr(agent_cfg, "reward_scale"):
        if threshold is None and rollout is None:
            raise ConfigError("reward_scale: the task has no reward_threshold and the warm-up rollout is off: "
                              "give AGENT.reward_scale")
        changes["reward_scale"], why = reward_scale_for(threshold, rollout)
        notes.append(f"reward_scale = {changes['reward_scale']:.6g} ({why})")
    if "q_init" in derive and rollout is not None:
        changes["q_init"], why = q_init_for(threshold, rollout, gamma)
        notes.append(f"q_init = {changes['q_init']:.6g} ({why})")
    if needs_bounds:
        assert rollout is not None
        margin = BOUNDS_MARGIN * np.maximum(rollout.obs_max - rollout.obs_min, 1e-6)
        lo = np.where(unbounded, rollout.obs_min - margin, low)
        hi = np.where(unbounded, rollout.obs_max + margin, high)
        changes["obs_low"], changes["obs_high"] = tuple(map(float, lo)), tuple(map(float, hi))
        where = ", ".join(str(i) for i in np.flatnonzero(unbounded))
        warnings.warn(f"{cfg.env_id}: the observation box is unbounded in dimensions {where}; rvq aggregates the "
                      f"range {cfg.warmup_episodes} random episodes visited (plus {BOUNDS_MARGIN:.0%} each side), "
                      "and clamps what lies outside: give AGENT.obs_low / obs_high to choose", UnboundedBoxWarning,
                      stacklevel=2)
        notes.append(f"obs_low / obs_high from the warm-up rollout in the unbounded dimensions {where} (clamped "
                     "outside it: give AGENT.obs_low / obs_high to choose)")
    dims = low.shape[0]
    if "tilings" in derive and agent_cfg.features == "tiles":
        changes["tilings"] = TILE_TILINGS
        notes.append(f"tilings = {TILE_TILINGS} (tile coding)")
    elif "tilings" in derive and dims <= MAX_TILINGS_DIMS:
        changes["tilings"] = TILINGS
        notes.append(f"tilings = {TILINGS} ({dims} observation dimensions)")
    if "grid" in derive and agent_cfg.features == "tiles":
        changes["grid"] = (tile_grid(dims),) * dims
        notes.append(f"grid = {tile_grid(dims)} tiles per dimension ({dims} observation dimensions)")
    act_dims = env.action_space.shape[0]
    parts = product_parts(act_dims)
    if "commands" in derive and parts:
        changes["command_layout"], changes["commands"] = "product", parts
        notes.append(f"commands = {parts} per dimension (command_layout product: {parts ** act_dims} commands "
                     f"over the {act_dims}-D action)")
    return dataclasses.replace(agent_cfg, **changes), notes


def tile_grid(dims: int) -> int:
    """Tiles per dimension of a ``dims``-D observation (TILES_PER_TILING)."""
    low, high = TILE_GRID
    return next((n for n in range(high, low, -1) if n ** dims <= TILES_PER_TILING), low)


def product_parts(act_dims: int) -> int | None:
    """Parts per dimension of a ``act_dims``-D action's product commands (PRODUCT_PARTS), None: keep the agent's."""
    if act_dims < 2:
        return None
    return next((parts for parts, most in PRODUCT_PARTS if act_dims <= most), None)


def without_given(derive: tuple[str, ...], given: set[str]) -> tuple[str, ...]:
    """The derivations left when the user set the fields in ``given`` (agent-config field names)."""
    return tuple(d for d in derive if not set(FIELDS[d]) & given) if set(derive) <= set(FIELDS) else derive
