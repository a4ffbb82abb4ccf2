"""The agent protocol and the machinery shared by every command-based agent.

Every rvq agent is built from a Gymnasium observation box, an action box and a frozen
config dataclass, and offers ``act`` (exploring), ``greedy``, ``update``, ``reset``,
``save`` and ``load``. Command agents aggregate the observation with an FCMAC, let
Q-learning (eq. 20) choose a command (a sub-box of the action box) and leave the choice
of the action inside the command to a subclass: its centre (Q), an SRV unit (SRV-Q) or
an SRRV unit (RVQ).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

from rvq.agents.commands import CommandSet
from rvq.agents.config import CommandAgentConfig
from rvq.config import from_mapping, to_dict
from rvq.errors import CheckpointError, ConfigError
from rvq.features.fcmac import FCMAC, grid_cells
from rvq.units.numerics import exp, weighted_sum

FORMAT_VERSION = 1


@runtime_checkable
class Agent(Protocol):
    """What every rvq agent offers; environments see only actions in the action box."""

    def act(self, obs: np.ndarray) -> np.ndarray: ...
    def greedy(self, obs: np.ndarray) -> np.ndarray: ...
    def update(self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
               terminated: bool, truncated: bool) -> None: ...
    def reset(self) -> None: ...
    def save(self, path: str | Path) -> None: ...


def _box(space: Any, what: str) -> spaces.Box:
    if not isinstance(space, spaces.Box):
        kind = type(space).__name__
        raise ConfigError(f"{what} space must be a Box, got {kind}: rvq's agents aggregate boxes only")
    if len(space.shape) != 1:
        raise ConfigError(f"{what} space must be 1-D, got shape {space.shape}")
    return space


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


class CommandAgent:
    """Q-learning over aggregated states with commands; subclasses refine the action."""

    kind: ClassVar[str] = "q"
    config_class: ClassVar[type] = CommandAgentConfig

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box,
                 config: Any = None, *, seed: int | np.random.Generator | None = None) -> None:
        config = self.config_class() if config is None else config
        if isinstance(config, dict):
            config = from_mapping(self.config_class, config)
        if not isinstance(config, self.config_class):
            raise ConfigError(f"{type(self).__name__} needs a {self.config_class.__name__}, got {type(config).__name__}")
        self.config = config
        self.observation_space = _box(observation_space, "observation")
        self.action_space = _box(action_space, "action")
        low = np.asarray(config.obs_low if config.obs_low is not None else observation_space.low, dtype=np.float64)
        high = np.asarray(config.obs_high if config.obs_high is not None else observation_space.high, dtype=np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ConfigError("the observation space is unbounded: give obs_low and obs_high in the agent config")
        act_low, act_high = action_space.low.astype(np.float64), action_space.high.astype(np.float64)
        if not (np.all(np.isfinite(act_low)) and np.all(np.isfinite(act_high))):
            raise ConfigError("the action space is unbounded: rvq splits a bounded action box into commands")
        self.fcmac = FCMAC(low, high, grid_cells(config.grid, low.shape[0]), config.tilings)
        if config.command_layout == "headings":
            if act_low.shape[0] != 1:
                raise ConfigError("command_layout 'headings' needs a 1-D action; use 'grid' for larger boxes")
            self.commands = CommandSet.headings(config.commands, float(act_low[0]), float(act_high[0]))
        else:
            splits = [config.commands] + [1] * (act_low.shape[0] - 1)
            self.commands = CommandSet.grid(act_low, act_high, splits)
        self.rng = as_generator(seed)
        self.q = np.full((self.fcmac.n_features, self.commands.n), config.q_init, dtype=np.float64)
        self.learn_q = True
        self.learn_units = True
        self._init_units()
        self.reset()

    # --- hooks for subclasses -------------------------------------------------------------

    def _init_units(self) -> None:
        """Allocate the refinement units' tables."""

    def _unit_arrays(self) -> dict[str, np.ndarray]:
        """The refinement tables, by name, for saving."""
        return {}

    def _explore_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        return np.zeros(self.commands.dims)

    def _mean_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        return np.zeros(self.commands.dims)

    def _learn_units(self, t: Transition) -> None:
        """Update the refinement unit of the transition's (state, command)."""

    # --- values ---------------------------------------------------------------------------

    def _row_values(self, rows: np.ndarray) -> np.ndarray:
        """V(X) = sum_a pi(X, a) Q(X, a) for each row of Q, under the target policy."""
        best = rows.max(axis=-1)
        if self.config.target == "greedy":
            return best
        if self.config.exploration == "epsilon":
            return (1.0 - self.config.epsilon) * best + self.config.epsilon * rows.mean(axis=-1)
        z = exp((rows - best[..., None]) / self.config.temperature)
        return (z * rows).sum(axis=-1) / z.sum(axis=-1)

    def _q_row(self, home: int, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        if self.config.q_features == "cell":
            return self.q[home]
        return weighted_sum(w, self.q[idx])

    def _value_features(self, idx: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The memberships eq. (21) weighs values with: tiling 0 alone when Q lives on home cells."""
        if self.config.q_features == "cell" and self.fcmac.tilings > 1:
            per = idx.shape[0] // self.fcmac.tilings
            return idx[:per], w[:per] / w[:per].sum()
        return idx, w

    def interpolated_value(self, idx: np.ndarray, w: np.ndarray) -> float:
        """V_hat(x) = sum_i b_i(x) V(X_i), the FCMAC-weighted value of eq. (21)."""
        vi, vw = self._value_features(idx, w)
        return float(weighted_sum(vw, self._row_values(self.q[vi])))

    def value(self, obs: np.ndarray) -> float:
        """V_hat at an observation (for plots and diagnostics)."""
        idx, w = self.fcmac.features(obs)
        return self.interpolated_value(idx, w)

    # --- acting ---------------------------------------------------------------------------

    def _encode(self, obs: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        x = np.asarray(obs, dtype=np.float64)
        key = x.tobytes()
        # update() encodes next_obs, and the next act() encodes that same observation: keep one
        if self._last_encoding is not None and self._last_encoding[0] == key:
            return self._last_encoding[1]
        try:
            if x.shape != self.fcmac.low.shape:
                raise ConfigError("wrong shape")
            encoding = self.fcmac.encode(x)
        except ConfigError:
            raise ConfigError(f"observation must be {self.fcmac.low.shape[0]} finite numbers, got {obs!r}") from None
        self._last_encoding = (key, encoding)
        return encoding

    def _behaviour_command(self, q_row: np.ndarray) -> int:
        cfg = self.config
        if cfg.exploration == "epsilon":
            if self.rng.random() < cfg.epsilon:
                return int(self.rng.integers(q_row.shape[0]))
            best = np.flatnonzero(q_row == q_row.max())
            return int(best[0] if best.shape[0] == 1 else best[self.rng.integers(best.shape[0])])
        # inverse-CDF draw from one uniform, so a compiled engine can draw the same command
        z = exp((q_row - q_row.max()) / cfg.temperature)
        u = self.rng.random() * z.sum()
        return int(min(np.searchsorted(np.cumsum(z), u, side="right"), q_row.shape[0] - 1))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """An exploring action: a behaviour-policy command, refined by the subclass's unit."""
        home, idx, w = self._encode(obs)
        command = self._behaviour_command(self._q_row(home, idx, w))
        offset = self._explore_offset(home, idx, w, command) if self.learn_units else np.zeros(self.commands.dims)
        action = self.commands.to_action(command, offset)
        self._pending = (np.array(obs, dtype=np.float64), action, command, offset, home, idx, w)
        return action

    def greedy(self, obs: np.ndarray) -> np.ndarray:
        """The greedy action: the best command at the unit's recorded/mean action.

        With ``greedy_unstick``, a greedy step that left the observation unchanged (a bump:
        with aggregated states the same command would repeat forever) marks that command
        as tried here and the next-best untried one is taken instead.
        """
        home, idx, w = self._encode(obs)
        q_row = np.array(self._q_row(home, idx, w), dtype=np.float64)
        x = np.asarray(obs, dtype=np.float64)
        if self.config.greedy_unstick and self._greedy_last is not None and np.array_equal(self._greedy_last[0], x):
            self._greedy_tried.add(self._greedy_last[1])
            if len(self._greedy_tried) >= q_row.shape[0]:
                self._greedy_tried = {self._greedy_last[1]} if q_row.shape[0] > 1 else set()
            q_row[list(self._greedy_tried)] = -np.inf
        else:
            self._greedy_tried = set()
        command = int(np.argmax(q_row))
        self._greedy_last = (x, command)
        offset = self._mean_offset(home, idx, w, command)
        action = self.commands.to_action(command, offset)
        self._pending = (x, action, command, offset, home, idx, w)
        return action

    def reset(self) -> None:
        """Forget the per-episode memory (the last action, the greedy deadlock record)."""
        self._pending = None
        self._last_encoding: tuple[bytes, tuple[int, np.ndarray, np.ndarray]] | None = None
        self._greedy_last: tuple[np.ndarray, int] | None = None
        self._greedy_tried: set[int] = set()

    def set_learning(self, *, q: bool = True, units: bool = True) -> None:
        """Switch Q-learning and the refinement units on or off (the paper's Q-first schedule)."""
        self.learn_q, self.learn_units = bool(q), bool(units)

    # --- learning -------------------------------------------------------------------------

    def _recall(self, obs: np.ndarray, action: np.ndarray) -> tuple[int, np.ndarray, int, np.ndarray, np.ndarray]:
        """The command and offset behind ``action``: the cached choice, else located in the box."""
        x = np.asarray(obs, dtype=np.float64)
        a = np.asarray(action, dtype=np.float32).reshape(self.commands.dims)
        p = self._pending
        if p is not None and np.array_equal(p[0], x) and np.array_equal(p[1], a):
            return p[2], p[3], p[4], p[5], p[6]
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"action must be finite, got {action!r}")
        command, offset = self.commands.locate(a)
        home, idx, w = self._encode(x)
        return command, offset, home, idx, w

    def update(self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
               terminated: bool, truncated: bool) -> None:
        """Learn from one transition: Q by eq. (20), then the refinement unit."""
        command, offset, home, idx, w = self._recall(obs, action)
        next_home, next_idx, next_w = self._encode(next_obs)
        reward = float(reward)
        if not np.isfinite(reward):
            raise ConfigError(f"reward must be finite, got {reward!r}")
        cfg = self.config
        moved = not np.array_equal(np.asarray(obs, dtype=np.float64), np.asarray(next_obs, dtype=np.float64))
        if self.learn_q and (cfg.q_update == "always" or moved):
            if terminated:
                v_next = 0.0
            elif cfg.q_features == "cell":
                v_next = float(self._row_values(self.q[next_home]))
            else:
                v_next = float(self._row_values(weighted_sum(next_w, self.q[next_idx])))
            target = reward + cfg.gamma * v_next
            if cfg.q_features == "cell":
                self.q[home, command] += cfg.alpha * (target - self.q[home, command])
            else:
                error = target - float(weighted_sum(w, self.q[idx, command]))
                np.add.at(self.q[:, command], idx, cfg.alpha * error * w)
        if self.learn_units:
            self._learn_units(Transition(home, idx, w, command, offset, reward, next_idx, next_w, bool(terminated)))
        self._pending = None

    # --- persistence ----------------------------------------------------------------------

    def save(self, path: str | Path) -> None:
        """Write the agent to ``path`` (``.npz``, no pickles), atomically."""
        path = Path(path)
        meta = {
            "format_version": FORMAT_VERSION,
            "kind": self.kind,
            "config": to_dict(self.config),
            "obs_low": self.observation_space.low.tolist(),
            "obs_high": self.observation_space.high.tolist(),
            "act_low": self.action_space.low.tolist(),
            "act_high": self.action_space.high.tolist(),
        }
        arrays = {"q": self.q, **self._unit_arrays()}
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta)), **{f"array_{k}": v for k, v in arrays.items()})
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path, *, seed: int | np.random.Generator | None = None) -> CommandAgent:
        """Read an agent written by :meth:`save`; anything corrupt or mismatched is a CheckpointError."""
        meta, arrays = read_agent_file(path)
        if meta["kind"] != cls.kind and cls is not CommandAgent:
            raise CheckpointError(f"{path}: holds a '{meta['kind']}' agent, not a '{cls.kind}' agent")
        return build_from_file(cls if cls.kind == meta["kind"] else None, meta, arrays, path, seed)


class Transition:
    """One step as the refinement units see it."""

    __slots__ = ("home", "idx", "w", "command", "offset", "reward", "next_idx", "next_w", "terminated")

    def __init__(self, home: int, idx: np.ndarray, w: np.ndarray, command: int, offset: np.ndarray,
                 reward: float, next_idx: np.ndarray, next_w: np.ndarray, terminated: bool) -> None:
        self.home, self.idx, self.w, self.command, self.offset = home, idx, w, command, offset
        self.reward, self.next_idx, self.next_w, self.terminated = reward, next_idx, next_w, terminated


AGENT_KINDS: dict[str, type[CommandAgent]] = {}


def register_kind(cls: type[CommandAgent]) -> type[CommandAgent]:
    AGENT_KINDS[cls.kind] = cls
    return cls


register_kind(CommandAgent)


def read_agent_file(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"agent file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k[len("array_"):]: data[k] for k in data.files if k.startswith("array_")}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: not a valid rvq agent file ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.get("format_version") != FORMAT_VERSION:
        version = meta.get("format_version") if isinstance(meta, dict) else None
        raise CheckpointError(f"{path}: agent file format {version!r} is not {FORMAT_VERSION}")
    for key in ("kind", "config", "obs_low", "obs_high", "act_low", "act_high"):
        if key not in meta:
            raise CheckpointError(f"{path}: agent file lacks '{key}'")
    if not isinstance(meta["kind"], str):
        raise CheckpointError(f"{path}: agent kind must be a string, got {meta['kind']!r}")
    return meta, arrays


def build_from_file(cls: type[CommandAgent] | None, meta: dict[str, Any], arrays: dict[str, np.ndarray],
                    path: str | Path, seed: int | np.random.Generator | None) -> CommandAgent:
    cls = cls or AGENT_KINDS.get(meta["kind"])
    if cls is None:
        raise CheckpointError(f"{path}: unknown agent kind {meta['kind']!r}")
    try:
        config = from_mapping(cls.config_class, meta["config"])
        obs_space = spaces.Box(np.array(meta["obs_low"], dtype=np.float32), np.array(meta["obs_high"], dtype=np.float32))
        act_space = spaces.Box(np.array(meta["act_low"], dtype=np.float32), np.array(meta["act_high"], dtype=np.float32))
        agent = cls(obs_space, act_space, config, seed=seed)
    except (ConfigError, ValueError, TypeError) as exc:
        raise CheckpointError(f"{path}: agent file does not describe a valid agent ({exc})") from None
    expected = {"q": agent.q, **agent._unit_arrays()}
    if set(arrays) != set(expected):
        raise CheckpointError(f"{path}: agent file has arrays {sorted(arrays)}, expected {sorted(expected)}")
    for name, target in expected.items():
        got = arrays[name]
        if got.shape != target.shape or got.dtype != target.dtype:
            raise CheckpointError(f"{path}: array '{name}' is {got.dtype}{list(got.shape)}, expected {target.dtype}{list(target.shape)}")
        if np.isnan(got).any() or np.isposinf(got).any():
            raise CheckpointError(f"{path}: array '{name}' holds NaN or +inf")
        target[...] = got
    return agent
