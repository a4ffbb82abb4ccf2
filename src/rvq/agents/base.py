"""The agent protocol and the machinery shared by every command-based agent.

Every rvq agent is built from a Gymnasium observation box, an action box and a frozen
config dataclass, and offers ``act`` (exploring), ``greedy``, ``update``, ``reset``,
``save`` and ``load``. Command agents aggregate the observation with an FCMAC, let
Q-learning (eq. 20) choose a command (a sub-box of the action box) and leave the choice
of the action inside the command to a subclass: its centre (Q), an SRV unit (SRV-Q) or
an SRRV unit (RVQ).
"""

from __future__ import annotations

import math
import types
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

from rvq import compiled
from rvq.agents.agent_file import fill_tables, read_agent_file, write_agent_file
from rvq.agents.background_compile import bound_steps
from rvq.agents.batched import BatchedSteps, upgraded_batch_state
from rvq.agents.commands import CommandSet
from rvq.agents.config import CommandAgentConfig, check_low_below_high, check_obs_bounds, check_table_size
from rvq.agents.inputs import F32, F64, box_space, describe, is_dtype, reward_number, same_setting, scalar_flag
from rvq.agents.sb3_style import Sb3StyleMixin
from rvq.agents.steps import CONSTRUCTION_FIELDS, readable_entries, step_params, update_error
from rvq.agents.table_slot import Table, upgraded_tables
from rvq.config import from_mapping, to_dict
from rvq.errors import CheckpointError, ConfigError, NumericError, RvqError
from rvq.features.fcmac import FCMAC, grid_cells
from rvq.units.learner import AgentParams, AgentTables, Learner, Workspace, observations, workspace
from rvq.units.qlearning import interpolated_value
from rvq.units.single import Q_LEARNS, UNITS_LEARN, AgentState, pending
from rvq.units.traces import trace_capacity

_NP_BOOL = np.bool_
TABLE_NAMES = ("q", "srrv_mu", "srrv_v", "srrv_r_max", "srrv_gate", "srv_w", "srv_v", "ml_u", "ml_v")
"""Every table an agent kind may learn (AgentTables' fields), each a Table attribute of its class."""


@runtime_checkable
class Agent(Protocol):
    """What every rvq agent offers; environments see only actions in the action box."""

    def act(self, obs: np.ndarray) -> np.ndarray: ...
    def greedy(self, obs: np.ndarray) -> np.ndarray: ...
    def update(self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
               terminated: bool, truncated: bool) -> None: ...
    def reset(self) -> None: ...
    def save(self, path: str | Path) -> None: ...


def as_generator(seed: Any) -> np.random.Generator:
    """The agent's Generator: ``seed`` itself, or numpy's from what ``default_rng`` takes (a non-negative integer,
    a list of them, a SeedSequence or BitGenerator, None); anything else is one ConfigError."""
    if isinstance(seed, np.random.Generator):
        return seed
    try:
        if isinstance(seed, (bool, np.bool_, str, bytes, float)):
            raise TypeError  # numpy would take a bool as 0 or 1, and refuses the others less plainly
        return np.random.default_rng(seed)
    except (TypeError, ValueError):
        raise ConfigError(f"seed must be a non-negative integer, a numpy Generator, SeedSequence or BitGenerator, or "
                          f"None, got {seed!r}: set seed = 0, 1, 2, ...") from None


def aggregation(config: CommandAgentConfig, observation_space: spaces.Box,
                action_space: spaces.Box) -> tuple[FCMAC, CommandSet]:
    """The FCMAC and the commands a command agent of ``config`` has on these spaces, every bound checked (the
    observation box, the cells excited, the table's size) before any table is allocated."""
    low = np.asarray(config.obs_low if config.obs_low is not None else observation_space.low, dtype=np.float64)
    high = np.asarray(config.obs_high if config.obs_high is not None else observation_space.high, dtype=np.float64)
    check_obs_bounds(config, low, high, observation_space.shape[0])
    act_low, act_high = action_space.low.astype(np.float64), action_space.high.astype(np.float64)
    if not (np.all(np.isfinite(act_low)) and np.all(np.isfinite(act_high))):
        raise ConfigError("the action space is unbounded: rvq splits a bounded action box into commands")
    check_low_below_high(act_low, act_high, "the action space's bounds", "rvq splits the action box into commands")
    fcmac = FCMAC(low, high, grid_cells(config.grid, low.shape[0]), config.tilings, kind=config.features,
                  max_table_size=config.memory, offsets=config.offsets, groups=config.tile_groups)
    commands = CommandSet.of_layout(config.command_layout, config.commands, act_low, act_high,
                                    config.command_centres)
    check_table_size(fcmac.n_features, commands.n, commands.dims)
    return fcmac, commands


class CommandAgent(Sb3StyleMixin, BatchedSteps):
    """Q-learning over aggregated states with commands; subclasses add a refinement unit.

    ``engine``: ``auto`` runs act, greedy and update as compiled code over the agent's own
    arrays when numba is importable (``rvq[fast]``), ``fast`` insists on it, and
    ``reference`` runs the same rules interpreted. Both give the same numbers to the bit.
    Where numba's cache lacks the compiled steps, ``auto`` does not wait for them: the agent
    runs the readable steps while one background process compiles them, and switches to them,
    loaded from the cache, once they are ready (``compiling`` says whether it still waits;
    rvq.agents.background_compile, whose ``RVQ_BACKGROUND_COMPILE=0`` compiles at the first
    step instead, as ``fast`` always does).
    """

    kind: ClassVar[str] = "q"
    config_class: ClassVar[type] = CommandAgentConfig
    q = Table()
    """(rows, commands) Q-values: written in place, never rebound (rvq.agents.table_slot)."""

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box,
                 config: Any = None, *, seed: int | np.random.Generator | None = None, engine: str = "auto") -> None:
        config = self.config_class() if config is None else config
        if isinstance(config, dict):
            config = from_mapping(self.config_class, config)
        if not isinstance(config, self.config_class):
            raise ConfigError(f"{type(self).__name__} needs a {self.config_class.__name__}, got {type(config).__name__}")
        self.engine = compiled.resolve_engine(engine)
        self._compile_aside = engine == "auto"  # cold cache: readable steps while a process compiles the others
        self._config = config  # the setter below needs the tables; _init_units needs the config
        self.observation_space = box_space(observation_space, "observation")
        self.action_space = box_space(action_space, "action")
        self.fcmac, self.commands = aggregation(config, self.observation_space, self.action_space)
        self.rng = as_generator(seed)
        self.q = np.full((self.fcmac.n_features, self.commands.n), config.q_init, dtype=np.float64)
        self._init_units()
        fc = self.fcmac
        self._ws = self.new_workspace(config)
        self._pend = pending(fc.n_dims, self.commands.dims, fc.n_active)
        # the steps bound to the agent's state, built at the first step: rvq.compiled.agent.entries and
        # batch_entries (compiled, each over a structure of its own) or the readable ones (rvq.agents.steps)
        self._single: types.SimpleNamespace | None = None
        self._init_batches()  # rvq.agents.batched
        self._broken: str | None = None  # why the tables stopped being finite (an overflow): every later step refused
        self._obs_shape, self._action_shape = (fc.n_dims,), (self.commands.dims,)
        self.config = config

    # --- what the rules read --------------------------------------------------------------

    @property
    def config(self) -> Any:
        return self._config

    @config.setter
    def config(self, config: Any) -> None:
        """A new config of the same class (e.g. another greedy_unstick) takes effect at the next step.

        The fields that shaped the agent when it was built (its grid, commands, initial values) stay:
        another grid needs another agent."""
        if not isinstance(config, self.config_class):
            raise ConfigError(f"{type(self).__name__} needs a {self.config_class.__name__}, got {type(config).__name__}")
        for name in sorted(CONSTRUCTION_FIELDS) if config is not self._config else ():  # __init__'s is the first
            if hasattr(config, name) and not same_setting(getattr(config, name), getattr(self._config, name)):
                raise ConfigError(f"{name} shaped the agent when it was built and cannot change "
                                  f"({getattr(self._config, name)!r} -> {getattr(config, name)!r}): make a new agent")
        if self.trace_capacity(config) > len(self._ws.traces) - 1:
            # a longer trace than the buffers hold: new buffers, and a new episode's memory with them
            self._ws = self.new_workspace(config)
            self._streams.clear()
            self._learning_sizes.clear()
        self._config = config
        self._params = step_params(self)
        self._state = AgentState(self._params, self.tables(), self._ws, self.fcmac.tables(), self.fcmac.scratch(),
                                 self._pend, self.rng)
        self._single = None
        self._unbind_batches()

    def __getstate__(self) -> dict[str, Any]:
        # the compiled structures are numba's, not picklable: a copy builds its own at its first step;
        # the env and the logger are the caller's (open files, windows), as SB3 leaves them out of a copy
        state = self.__dict__.copy()
        state.update(_single=None, _batch=None, _batches={})
        for name in ("env", "logger", "_unfinished"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state.setdefault("_broken", None)  # pickled before overflows were remembered
        state.setdefault("_compile_aside", False)  # pickled before: the engine it was built on is not known
        self.__dict__.update(upgraded_batch_state(upgraded_tables(state, TABLE_NAMES)))

    def _init_units(self) -> None:
        """Allocate the refinement units' tables."""

    def arrays(self) -> dict[str, np.ndarray]:
        """Every table the agent learns, by name (what save writes): the agent's own arrays, not copies."""
        return {"q": self.q}

    def params(self) -> AgentParams:
        """The config's step parameters as plain numbers (rvq.units.learner.AgentParams)."""
        return self._params

    def tables(self) -> AgentTables:
        """The agent's own arrays as the rules read them; a kind without a table gets an empty one."""
        arrays = self.arrays()
        none2, none3 = np.zeros((0, 0)), np.zeros((0, 0, 0))
        return AgentTables(q=self.q, srrv_mu=arrays.get("srrv_mu", none3), srrv_v=arrays.get("srrv_v", none3),
                           srrv_r_max=arrays.get("srrv_r_max", none2), srrv_gate=arrays.get("srrv_gate", none3),
                           srv_w=arrays.get("srv_w", none3),
                           srv_v=arrays.get("srv_v", none2), ml_u=arrays.get("ml_u", none2),
                           ml_v=arrays.get("ml_v", none2))

    def trace_capacity(self, config: Any = None) -> int:
        """The live-trace list's size for ``config`` (the agent's own by default): 0 without traces."""
        c = config if config is not None else self.config
        return trace_capacity(c.trace_lambda, c.gamma, c.trace_cutoff, self.fcmac.n_active)

    def new_workspace(self, config: Any = None) -> Workspace:
        """Fresh buffers for a loop that runs this agent's steps (a compiled episode, say)."""
        fc = self.fcmac
        return workspace(self.commands.n, self.commands.dims, fc.n_active, fc.n_dims, self.trace_capacity(config))

    def learner(self) -> Learner:
        """The agent as a compiled loop runs it: its parameters and own tables, with fresh buffers."""
        fc, box = self.fcmac, self.action_space
        return Learner(fc.tables(), self._params, self.tables(), self.new_workspace(),
                       observations(fc.n_dims, fc.n_active, fc.scratch()), self.learn_units,
                       box.low.astype(np.float64), box.high.astype(np.float64))

    @property
    def learn_q(self) -> bool:
        return bool(self._pend.memory[Q_LEARNS])

    @property
    def learn_units(self) -> bool:
        return bool(self._pend.memory[UNITS_LEARN])

    def set_learning(self, *, q: bool = True, units: bool = True) -> None:
        """Switch Q-learning and the refinement units on or off (the paper's Q-first schedule)."""
        self._pend.memory[Q_LEARNS], self._pend.memory[UNITS_LEARN] = bool(q), bool(units)

    # --- values ---------------------------------------------------------------------------

    def value(self, obs: np.ndarray) -> float:
        """V_hat(x) = sum_i b_i(x) V(X_i), the FCMAC-weighted value of eq. (21) (for plots and diagnostics)."""
        _, idx, w = self.fcmac.encode(self._observation(obs, "observation"))
        return float(interpolated_value(self._params, self.tables(), idx, w, self.new_workspace()))

    # --- acting and learning ----------------------------------------------------------------

    def _steps(self) -> types.SimpleNamespace:
        """The single-observation steps bound to the agent's state (rvq.compiled.agent.entries' interface)."""
        if self._single is None:
            self._single = bound_steps(self, None, self._unbind_single)
        return self._single

    def _unbind_single(self) -> None:
        self._single = None  # the next step binds them anew: compiled, once a background compile is done

    @property
    def compiling(self) -> bool:
        """Whether some of the agent's steps run readable while their compiled twins build in a background
        process (``engine="auto"`` on a cold cache: rvq.agents.background_compile); False once it runs them."""
        return any(getattr(s, "compile", None) is not None and s.compile.state == "running"
                   for s in (self._single, *self._batches.values()))

    def _observation(self, obs: Any, what: str) -> np.ndarray:
        """``obs`` as float64: one observation (d,), or a batch (N, d) of one per stream."""
        try:
            # numbers only: numpy would drop a complex number's imaginary part, or a masked array's mask
            x = None if isinstance(obs, np.ndarray) and (obs.dtype.kind not in "biuf" or np.ma.isMaskedArray(obs)) \
                else np.asarray(obs, dtype=np.float64)
        except (TypeError, ValueError):
            x = None
        d = self.fcmac.n_dims
        if x is not None and (x.shape == (d,) or (x.ndim == 2 and x.shape[1] == d and x.shape[0] > 0)):
            return x if x.flags.c_contiguous else np.ascontiguousarray(x)
        raise ConfigError(f"{what} must be {d} finite numbers (or a batch of shape (N, {d})), got {describe(obs)}")

    def act(self, obs: np.ndarray) -> np.ndarray:
        """An exploring action: a behaviour-policy command, refined by the subclass's unit.

        ``obs`` of shape (N, d) is a batch, one observation per stream (a vector
        environment's): the actions come back as (N, k), chosen stream after stream from
        the one Generator (rvq.units.batch). Each batch size has streams of its own: an
        evaluation batch of the training batch's size would take the training streams' pending
        steps, so evaluate such a batch on a copy of the agent (``copy.deepcopy``).
        """
        return self._act(obs, True)

    def greedy(self, obs: np.ndarray) -> np.ndarray:
        """The greedy action: the best command at the unit's recorded or mean action (a batch as for act).

        With ``greedy_unstick``, a greedy step that left the observation unchanged (a bump:
        with aggregated states the same command would repeat forever) marks that command
        as tried here and the next-best untried one is taken instead.
        """
        return self._act(obs, False)

    def _act(self, obs: Any, explore: bool) -> np.ndarray:
        if self._broken is not None:
            raise NumericError(self._broken)
        # the common cases straight to the steps: an observation, or a batch, as an env returns it
        if type(obs) is np.ndarray:
            if obs.shape == self._obs_shape:
                entry = (self._single or self._steps()).act.get(obs.dtype)
                if entry is not None:
                    if entry(obs, explore) < 0:
                        self._bad_observation(obs)
                    return self._ws.action.copy()
            elif obs.ndim == 2 and obs.shape[0] > 0 and obs.shape[1] == self._obs_shape[0]:
                b = self._batch
                if b is None or obs.shape != b.obs_shape:
                    b = self._batch_steps(obs.shape[0])[0]
                entry = b.act.get(obs.dtype)
                if entry is not None:
                    return self._act_batch(entry, obs, explore)
        x = self._observation(obs, "observation")
        if x.ndim == 1:
            if (self._single or self._steps()).act[F64](x, explore) < 0:
                self._bad_observation(obs)
            return self._ws.action.copy()
        steps, st = self._batch_steps(x.shape[0])
        return self._act_batch(steps.act[F64], x, explore)

    def _bad_observation(self, obs: Any) -> None:
        raise ConfigError(f"observation must be {self.fcmac.n_dims} finite numbers, got {describe(obs)}")

    def update(self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
               terminated: bool, truncated: bool, *, learn: Any = None) -> None:
        """Learn from one transition: Q by eq. (20), then the refinement unit.

        With a batch (observations of shape (N, d), the other arguments one per stream)
        the streams learn in order, 0 to N - 1, each from the tables the ones before it
        left; ``learn`` (N booleans, default all) picks the streams that learn. Under
        Gymnasium's next-step autoreset, the step after a stream's episode ended is a
        reset, not a transition: pass ``learn=~(terminated | truncated)`` of the step before.
        A stream's records are forgotten when its episode ends (``terminated | truncated``).
        """
        if self._broken is not None:
            raise NumericError(self._broken)
        # the common cases straight to the steps, as for act: arrays of the types an env returns
        if (type(obs) is np.ndarray and type(next_obs) is np.ndarray and type(action) is np.ndarray
                and is_dtype(next_obs.dtype, obs.dtype) and next_obs.shape == obs.shape
                and is_dtype(action.dtype, F32)):
            if obs.shape == self._obs_shape:
                entry = (self._single or self._steps()).update.get(obs.dtype)
                if (entry is not None and action.shape == self._action_shape and isinstance(reward, float)
                        and math.isfinite(reward) and learn is None
                        # identity, False first (the usual value): cheaper than type() in a tuple
                        and (terminated is False or terminated is True or type(terminated) is _NP_BOOL)
                        and (truncated is False or truncated is True or type(truncated) is _NP_BOOL)):
                    status = entry(obs, action, reward, next_obs, bool(terminated))
                    if status:
                        self._refuse(update_error(status, obs, action, next_obs, self.kind))
                    return
            elif (obs.ndim == 2 and obs.shape[0] > 0 and obs.shape[1] == self._obs_shape[0]
                  and self._update_batch_as_given(obs, action, reward, next_obs, terminated, truncated, learn)):
                return
        x, nx = self._observation(obs, "observation"), self._observation(next_obs, "next observation")
        if x.ndim == 2 or nx.ndim == 2:
            self._update_batch(x, action, reward, nx, terminated, truncated, learn)
            return
        if learn is not None:
            raise ConfigError("learn picks the streams of a batch that learn; a single transition is learnt when "
                              "update is called (leave learn out)")
        done = scalar_flag(terminated, "terminated")
        scalar_flag(truncated, "truncated")
        try:
            a = np.asarray(action, dtype=np.float32).reshape(self.commands.dims)
            r = reward_number(reward)
        except (TypeError, ValueError):
            raise ConfigError(f"update needs an action of {self.commands.dims} numbers and a numeric reward, "
                              f"got action {describe(action)} and reward {describe(reward)}") from None
        if not math.isfinite(r):
            raise ConfigError(f"reward must be finite, got {reward!r}")
        status = (self._single or self._steps()).update[F64](x, a, r, nx, done)
        if status:
            self._refuse(update_error(status, obs, action, next_obs, self.kind))

    def _refuse(self, error: RvqError) -> None:
        """Raise ``error``; one that says the tables overflowed leaves the agent refusing every later step."""
        if isinstance(error, NumericError):
            self._broken = (f"an earlier update overflowed ({error}): the agent's tables are no longer finite, "
                            "so it refuses to act or learn further (load a saved agent)")
        raise error

    def reset(self, which: Any = None) -> None:
        """Forget the per-episode memory (the last action, the greedy deadlock record).

        ``which`` (N booleans) forgets only those streams of the batches of N; None forgets every
        stream of every batch size.
        """
        if which is None:
            if self._single is not None:
                self._single.reset()
            else:  # no single step was taken: the readable reset, rather than compiling the steps for it
                readable_entries(self._state).reset()
        self._reset_batches(which)

    # --- persistence ----------------------------------------------------------------------

    def save(self, path: str | Path, *, role: str | None = None) -> None:
        """Write the agent to ``path`` (``.npz``, no pickles), atomically; ``role``: its place in a run.

        A table that is no longer finite is refused (NumericError): load would refuse the file.
        """
        meta = {
            "kind": self.kind,
            "role": role,
            "config": to_dict(self.config),
            "obs_low": self.observation_space.low.tolist(),
            "obs_high": self.observation_space.high.tolist(),
            "act_low": self.action_space.low.tolist(),
            "act_high": self.action_space.high.tolist(),
            **self.learn_meta(),
        }
        write_agent_file(path, meta, self.arrays())

    @classmethod
    def load(cls, path: str | Path, env: Any = None, *, seed: int | np.random.Generator | None = None,
             engine: str = "auto") -> CommandAgent:
        """Read an agent written by :meth:`save`; anything corrupt or mismatched is a CheckpointError.

        ``env``: the environment ``learn`` trains on (``set_env``), whose spaces must be the file's."""
        meta, arrays = read_agent_file(path)
        if meta["kind"] != cls.kind and cls is not CommandAgent:
            raise CheckpointError(f"{path}: holds a '{meta['kind']}' agent, not a '{cls.kind}' agent")
        return build_from_file(cls if cls.kind == meta["kind"] else None, meta, arrays, path, seed, engine, env)


AGENT_KINDS: dict[str, type[CommandAgent]] = {}
"""Each agent class by its kind (``q``, ``srv``, ``rvq``): the name ``make_agent`` takes and a saved agent records."""


def register_kind(cls: type[CommandAgent]) -> type[CommandAgent]:
    AGENT_KINDS[cls.kind] = cls
    return cls


register_kind(CommandAgent)


def build_from_file(cls: type[CommandAgent] | None, meta: dict[str, Any], arrays: dict[str, np.ndarray],
                    path: str | Path, seed: int | np.random.Generator | None, engine: str = "auto",
                    env: Any = None) -> CommandAgent:
    cls = cls or AGENT_KINDS.get(meta["kind"])
    if cls is None:
        raise CheckpointError(f"{path}: unknown agent kind {meta['kind']!r}")
    try:
        config = from_mapping(cls.config_class, meta["config"])
        obs_space = spaces.Box(np.array(meta["obs_low"], dtype=np.float32), np.array(meta["obs_high"], dtype=np.float32))
        act_space = spaces.Box(np.array(meta["act_low"], dtype=np.float32), np.array(meta["act_high"], dtype=np.float32))
        agent = cls(obs_space, act_space, config, seed=seed, engine=engine)
    except (ConfigError, ValueError, TypeError) as exc:
        raise CheckpointError(f"{path}: agent file does not describe a valid agent ({exc})") from None
    fill_tables(agent.arrays(), arrays, path)
    agent.restore_learn_meta(meta, path)
    if env is not None:
        agent.set_env(env)
    return agent
