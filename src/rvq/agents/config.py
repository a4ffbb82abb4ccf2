"""The configuration shared by every command-based agent (Q, SRV-Q, RVQ)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from rvq.agents.commands import check_counts
from rvq.config import check_finite, check_positive, check_unit_interval
from rvq.errors import ConfigError
from rvq.units.learner import QUpdate
from rvq.units.qlearning import Exploration, QFeatures, QStep, StuckTarget, Target


MAX_GRID_CELLS = 1 << 20
"""The most cells along one dimension of ``grid``: the tables are hashed into ``memory`` rows anyway, and a
bound keeps a grid's cell count a machine integer."""
MAX_TILINGS = 256
"""The most tilings: every step reads and writes each tiling's cells, so thousands of tilings make a step
thousands of times slower for no gain (tile coding uses about 8 to 32)."""
MAX_MEMORY = 1 << 24
"""The most table rows ``memory`` may ask for (16 Mi rows; the default is 1 Mi)."""
MAX_TABLE_ENTRIES = 1 << 27
"""The most entries of one table, rows x commands (x action dimensions for a unit's table): 1 GiB of float64,
checked when the agent is built, before the tables are allocated."""


@dataclass(frozen=True)
class CommandAgentConfig:
    """Q-learning over FCMAC-aggregated states with a box action split into commands."""

    grid: int | tuple[int, ...] = (9, 5)
    """Cells per observation dimension (each at most MAX_GRID_CELLS), one number for every dimension or a list of one per dimension
    (a list of one entry is that number for every dimension); the paper's Q-table is 9 x 5 over the
    900 x 500 field."""
    tilings: int = 1
    """FCMAC tilings (at most MAX_TILINGS), offset along the hyperdiagonal; the paper does not say, 1 reproduces its 9 x 5 table.
    With ``features = tiles``, the tilings over all dimensions (tile coding's K; the gym agents take 32, and a
    power of 2 of at least 4 x the dimensions keeps the asymmetric displacements apart)."""
    features: Literal["fcmac", "tiles"] = "fcmac"
    """How the observation is aggregated: ``fcmac`` the paper's triangular memberships, 2^n active cells per
    tiling (rvq.features.fcmac); ``tiles`` binary tile coding (Sutton & Barto 2nd ed., 9.5.4), one active
    tile per tiling, so a step reads ``tilings`` cells whatever the dimensions (rvq.features.tiles). A tile's
    membership is 1 / tilings, so Q(x, a) is the mean of the active tiles' values, eq. (21)'s V_hat a mean of
    theirs, and ``q_step = normalised`` moves each active tile by alpha * error (tiles3's alpha / tilings
    on binary features)."""
    offsets: Literal["auto", "diagonal", "asymmetric"] = "auto"
    """Tiling k's shift along dimension d, in 1 / tilings of a cell: ``diagonal`` k (the hyperdiagonal),
    ``asymmetric`` k (2d + 1) mod tilings (tile coding's displacements 1, 3, 5, ...); ``auto`` is diagonal
    for the FCMAC and asymmetric for tiles."""
    tile_groups: Literal["joint", "single", "pairs"] = "joint"
    """Tiles only: ``joint`` tilings over all dimensions; ``single`` adds ``tilings`` tilings over each
    dimension alone, ``pairs`` those and ``tilings`` over each pair of dimensions (each tiling one read)."""
    memory: int = 1 << 20
    """Table rows (at most MAX_MEMORY): when the exact cells of all tilings would exceed this, they are hashed into this many
    (collisions share a row, as tiles3's memory); the agent's tables have this many rows then."""
    obs_low: tuple[float, ...] | None = None
    """Lower bounds of the aggregated box; None takes the observation space's (which must be finite)."""
    obs_high: tuple[float, ...] | None = None
    """Upper bounds of the aggregated box; None takes the observation space's."""
    commands: int | tuple[int, ...] = 4
    """How many commands Q-learning chooses between (4 headings for the robot, 8 for the slave): one
    integer, or a list of parts per action dimension (``grid`` and ``product`` only; at most 1024 in all)."""
    command_layout: Literal["headings", "grid", "product"] = "headings"
    """``headings``: a circular 1-D action split into ``commands`` sectors; ``grid``: ``commands[i]`` commands
    along dimension i (placed by ``command_centres``), one integer n cutting dimension 0 alone (the other
    dimensions stay at their centre unless a unit refines them); ``product``: the same, one integer n
    cutting every dimension into n parts (n^d commands on a d-D action). A list means the same in both."""
    command_centres: Literal["cells", "bounds"] = "cells"
    """Where ``grid`` and ``product`` put the commands along a cut dimension: ``cells``, at the centres of
    equal parts of the box; ``bounds``, evenly from its low bound to its high bound, both included, so that
    the greedy policy can take the box's extremes (the saturated push a swing-up or a minimum-time task
    wants) without a unit having to learn its way to the edge. ``headings`` wrap around, have no bounds and
    ignore it (so a gym agent set to headings needs no other change)."""
    alpha: float = 0.5
    """Q-learning rate of eq. (20)."""
    gamma: float = 0.95
    """Discount of eq. (20)."""
    exploration: Exploration = "epsilon"
    """How the behaviour policy picks a command."""
    epsilon: float = 0.1
    """Exploration rate of the epsilon-greedy command choice."""
    temperature: float = 0.05
    """Temperature of the Boltzmann command choice."""
    target: Target = "greedy"
    """V(X) of eqs. (20)-(21) under the greedy policy (Q-learning) or the behaviour policy."""
    q_init: float = 0.0
    """Initial Q-values."""
    q_features: QFeatures = "fcmac"
    """``fcmac``: Q(x, a) = sum_i b_i Q_i(a) over the memberships; ``cell``: a table over the home cell, the
    paper's literal Q-table (it learns far more slowly on the robot tasks: docs/reproduction.md)."""
    q_update: QUpdate = "always"
    """``moved``: skip the Q update when the observation did not change (the paper's remedy: update Q only when the move took effect)."""
    greedy_unstick: bool = False
    """An evaluation-time aid, off by default so that ``greedy()`` and ``predict(deterministic=True)`` are the
    policy as learned: when a greedy step left the observation unchanged (a deadlock against an obstacle),
    try the next-best command. The robot tasks report greedy success with it (``greedy_aided_*``) beside the
    plain figure (``greedy_*``), never instead of it; it changes no training step."""
    q_step: QStep = "lms"
    """How eq. (20)'s error is spread over the FCMAC memberships b_i: ``lms`` adds alpha * error * b_i to
    each active cell, so Q(x, a) itself moves by alpha * error * sum_i b_i^2, a fraction that shrinks with
    the number of active cells (1 / 2^n midway between centres in n dimensions, 1 / tilings more);
    ``normalised`` divides by sum_i b_i^2 (normalised LMS), so Q(x, a) moves by alpha * error wherever x
    lies and however many dimensions the grid has. Unused with ``q_features = cell``."""
    trace_lambda: float = 0.0
    """Watkins's Q(lambda) (rvq.units.traces): how far back along the episode eq. (20)'s error is credited,
    through replacing eligibility traces cut at every exploratory command. 0: the one-step update."""
    trace_cutoff: float = 0.01
    """A trace that decays below this is dropped from the live list (its size follows from it)."""
    sojourn: bool = False
    """The semi-Markov update (the paper's Section V, rvq.units.sojourn): Q learns once per stay in a cell
    with one command, toward the reward gathered there plus gamma^tau V(x'); ``q_update`` is then unused."""
    stuck_target: StuckTarget = "bellman"
    """How eq. (20) values the next state of a step that left the observation unchanged (a bump, a move
    the bar undid): ``bellman`` max Q(x, .) as any step (the paper); ``repeat`` reward / (1 - gamma),
    the value of repeating the command from that state for ever, as the greedy policy would; ``switch``
    the self-loop's fixed point max(max_{b != a} Q(x, b), reward / (1 - gamma)) (rvq.units.qlearning.stuck_value).
    Not used by the sojourn update."""

    def __post_init__(self) -> None:
        if isinstance(self.grid, int) and not isinstance(self.grid, bool):
            object.__setattr__(self, "grid", (self.grid,))  # one number for every dimension, stored as a list
        if (not isinstance(self.grid, (tuple, list)) or not self.grid
                or any(isinstance(c, bool) or not isinstance(c, int) or not 1 <= c <= MAX_GRID_CELLS for c in self.grid)):
            raise ConfigError(f"grid must be a positive integer (at most {MAX_GRID_CELLS}, MAX_GRID_CELLS) or a list of "
                              f"them, got {self.grid!r}: set grid = 9 for 9 cells along every dimension, or grid = [9, 5] "
                              "per dimension")
        if isinstance(self.tilings, bool) or not isinstance(self.tilings, int) or not 1 <= self.tilings <= MAX_TILINGS:
            raise ConfigError(f"tilings must be an integer in [1, {MAX_TILINGS}] (MAX_TILINGS), got {self.tilings!r}: "
                              "set tilings = 1 (one grid) or 8, say")
        check_counts(self.command_layout, self.commands)
        check_unit_interval("alpha", self.alpha)
        check_unit_interval("gamma", self.gamma)
        check_unit_interval("epsilon", self.epsilon)
        check_positive("temperature", self.temperature)
        check_finite("q_init", self.q_init)
        if self.stuck_target != "bellman" and self.gamma >= 1.0:
            raise ConfigError(f"stuck_target {self.stuck_target!r} needs gamma < 1 (it values a stay as "
                              f"reward / (1 - gamma)), got gamma = {self.gamma}: set gamma below 1 or stuck_target = 'bellman'")
        check_unit_interval("trace_lambda", self.trace_lambda)
        if not 0.0 < self.trace_cutoff <= 1.0:
            raise ConfigError(f"trace_cutoff must be in (0, 1], got {self.trace_cutoff}: set trace_cutoff = 0.01, say")
        if self.trace_lambda > 0.0:
            clashes = [name for name, on in (("q_features = 'cell'", self.q_features == "cell"),
                                             ("sojourn = true", self.sojourn),
                                             (f"stuck_target = '{self.stuck_target}'", self.stuck_target != "bellman"))
                       if on]
            if clashes:
                raise ConfigError(f"trace_lambda > 0 (Q(lambda) over the FCMAC) does not combine with {clashes[0]}: "
                                  "set trace_lambda = 0 or drop that option")
        if (self.obs_low is None) != (self.obs_high is None):
            raise ConfigError("obs_low and obs_high must be given together: set both (a bound per observation dimension) "
                              "or neither (the observation space's)")
        if isinstance(self.memory, bool) or not isinstance(self.memory, int) or not 1 <= self.memory <= MAX_MEMORY:
            raise ConfigError(f"memory must be an integer in [1, {MAX_MEMORY}] table rows (MAX_MEMORY), got "
                              f"{self.memory!r}: set memory = 1048576, say")
        if self.tile_groups != "joint" and self.features != "tiles":
            raise ConfigError(f"tile_groups {self.tile_groups!r} needs features = tiles (an FCMAC tiling over "
                              "fewer dimensions would still excite 2^n cells): set features = 'tiles' or tile_groups = 'joint'")


def check_table_size(rows: int, commands: int, width: int = 1) -> None:
    """Refuse a table of ``rows`` x ``commands`` x ``width`` entries above MAX_TABLE_ENTRIES, before it is allocated."""
    entries = rows * commands * width
    if entries > MAX_TABLE_ENTRIES:
        raise ConfigError(f"the agent's table would hold {rows} rows x {commands} commands"
                          f"{f' x {width} action dimensions' if width > 1 else ''} = {entries} entries, more than "
                          f"{MAX_TABLE_ENTRIES} (MAX_TABLE_ENTRIES): set a smaller memory, fewer grid cells or fewer commands")


def check_obs_bounds(config: CommandAgentConfig, low, high, dims: int) -> None:
    """The aggregated box: one finite bound per observation dimension, low below high, named by the keys that set it."""
    given = config.obs_low is not None
    names = "obs_low and obs_high" if given else "the observation space's bounds"
    if given and not (len(low) == len(high) == dims):
        raise ConfigError(f"obs_low has {len(low)} entries and obs_high {len(high)}, but the observation has {dims} "
                          f"dimensions: give obs_low and obs_high {dims} numbers each")
    if not all(map(math.isfinite, [*map(float, low), *map(float, high)])):
        raise ConfigError("the observation space is unbounded: give obs_low and obs_high in the agent config" if not given
                          else "obs_low and obs_high must be finite numbers: give finite bounds")
    check_low_below_high(low, high, names, "give obs_low below obs_high")


def check_low_below_high(low, high, names: str, fix: str) -> None:
    """Each dimension's low below its high, else one ConfigError naming the first that is not, and ``fix``."""
    for d, (lo, hi) in enumerate(zip(map(float, low), map(float, high))):
        if not lo < hi:
            raise ConfigError(f"{names} need low < high in every dimension; dimension {d} has low {lo:g}, high {hi:g}: "
                              f"{fix}")
