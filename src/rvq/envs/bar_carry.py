"""Two robots joined by a bar pass a gate: the PettingZoo parallel environment and its transition.

:func:`bar_transition` is the whole physics as a pure function of plain floats, so a
compiled engine can mirror it line by line; :class:`BarCarryEnv` adds actions, noise,
rewards, observations and drawing around it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from rvq.config import check_finite, check_non_negative, check_positive, from_mapping
from rvq.envs.bar_layouts import DEFAULT_LAYOUT, BarLayout, check_team_start, load_bar_layout, scaled_slave_start
from rvq.envs.geometry import Point, segment_touches_box
from rvq.envs.render import Canvas, close_human, show_human
from rvq.errors import ActionError, ConfigError, RvqError

MASTER = "robot_0"
SLAVE = "robot_1"
AGENTS = (MASTER, SLAVE)

# Violation flags returned by bar_transition; ints so that a compiled twin can return them.
MASTER_OUT = 1  # the master's move would leave the field: it stays
MASTER_BUMP = 2  # the master's move would touch an obstacle: it stays
SLAVE_OUT = 4
SLAVE_BUMP = 8
BAR_OBSTACLE = 16  # the bar after the moves would touch an obstacle
BAR_TOO_SHORT = 32
BAR_TOO_LONG = 64
SLAVE_UNDONE = 128  # the bar was invalid, so the slave's move was undone
MASTER_UNDONE = 256  # still invalid without the slave's move, so the master's was undone too

BAR_FAULTS = ((BAR_OBSTACLE, "bar_obstacle"), (BAR_TOO_SHORT, "bar_too_short"), (BAR_TOO_LONG, "bar_too_long"))


# --- the transition -------------------------------------------------------------------


def bar_transition(
    mx: float,
    my: float,
    sx: float,
    sy: float,
    master_heading: float,
    slave_heading: float,
    master_step: float,
    slave_step: float,
    bar_min: float,
    bar_max: float,
    fx0: float,
    fy0: float,
    fx1: float,
    fy1: float,
    obstacles: Sequence[Sequence[float]],
) -> tuple[float, float, float, float, int]:
    """One simultaneous move of master ``(mx, my)`` and slave ``(sx, sy)``; headings in radians.

    ``obstacles`` holds rows ``(x0, y0, x1, y1)``: a float64 ``(n, 4)`` array or, faster
    in pure Python, its ``tolist()``. Returns the new positions and the violation flags.

    The rule: a robot whose own move (the segment it sweeps) touches an obstacle or ends
    outside the field stays where it was. If the bar between the resulting positions then
    touches an obstacle or has a length outside ``[bar_min, bar_max]``, the slave's move
    is undone, since the master leads; if the bar is still invalid, the master's move is
    undone too, which restores the previous (valid) configuration.
    """
    flags = 0
    nmx = mx + master_step * math.cos(master_heading)
    nmy = my + master_step * math.sin(master_heading)
    if not (fx0 <= nmx <= fx1 and fy0 <= nmy <= fy1):
        flags |= MASTER_OUT
        nmx, nmy = mx, my
    elif _segment_touches_any(mx, my, nmx, nmy, obstacles):
        flags |= MASTER_BUMP
        nmx, nmy = mx, my
    nsx = sx + slave_step * math.cos(slave_heading)
    nsy = sy + slave_step * math.sin(slave_heading)
    if not (fx0 <= nsx <= fx1 and fy0 <= nsy <= fy1):
        flags |= SLAVE_OUT
        nsx, nsy = sx, sy
    elif _segment_touches_any(sx, sy, nsx, nsy, obstacles):
        flags |= SLAVE_BUMP
        nsx, nsy = sx, sy
    fault = _bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
    if fault:
        flags |= fault | SLAVE_UNDONE
        if nsx != sx or nsy != sy:
            nsx, nsy = sx, sy
            fault = _bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
        if fault:
            flags |= fault | MASTER_UNDONE
            nmx, nmy = mx, my
    return nmx, nmy, nsx, nsy, flags


def _bar_fault(mx: float, my: float, sx: float, sy: float, bar_min: float, bar_max: float, obstacles) -> int:
    length = math.hypot(mx - sx, my - sy)
    fault = 0
    if length < bar_min:
        fault |= BAR_TOO_SHORT
    elif length > bar_max:
        fault |= BAR_TOO_LONG
    if _segment_touches_any(mx, my, sx, sy, obstacles):
        fault |= BAR_OBSTACLE
    return fault


def _segment_touches_any(px: float, py: float, qx: float, qy: float, obstacles) -> bool:
    for x0, y0, x1, y1 in obstacles:
        if segment_touches_box(px, py, qx, qy, x0, y0, x1, y1):
            return True
    return False


def describe_violation(flags: int, agent: str) -> str | None:
    """The violation ``agent`` took part in, as names joined by ``+``; None when there was none.

    The master answers for its own move and for bar faults only when they undid its move;
    the slave for its own move and for every bar fault (its job is to keep the bar valid).
    """
    if agent == MASTER:
        out, bump, answers_for_bar = MASTER_OUT, MASTER_BUMP, flags & MASTER_UNDONE
    else:
        out, bump, answers_for_bar = SLAVE_OUT, SLAVE_BUMP, flags & SLAVE_UNDONE
    names = []
    if flags & out:
        names.append("out_of_field")
    if flags & bump:
        names.append("obstacle")
    if answers_for_bar:
        names.extend(name for bit, name in BAR_FAULTS if flags & bit)
    return "+".join(names) if names else None


# --- configuration --------------------------------------------------------------------


@dataclass(frozen=True)
class BarCarryConfig:
    """Parameters of :class:`BarCarryEnv`; see its docstring for their meaning."""

    layout: str = DEFAULT_LAYOUT
    """A shipped layout name (``bar_gate``) or a layout TOML file."""
    bar_min: float = 200.0
    bar_max: float = 282.8427
    bar_scale: float = 1.0
    """Multiplies both bar limits: the paper's transfer test uses 1.5."""
    master_step: float = 20.0
    slave_step: float = 24.0
    """Slightly above the master's, so the slave can catch up (Section IV)."""
    goal_reward: float = 1.0
    step_reward: float = -0.01
    violation_reward: float = -0.1
    max_cycles: int = 1000
    """Truncation of a trial."""
    start_noise: float = 0.0
    """Each robot starts up to this far (uniformly, per coordinate) from its layout start (see reset)."""
    heading_noise: float = 0.0
    """Standard deviation, in radians, of Gaussian noise added to each heading."""
    slave_observation: Literal["full", "relative"] = "full"
    """``relative``: own position and the master's relative position (the paper's slave state)."""

    def __post_init__(self) -> None:
        for name in ("bar_min", "bar_max", "bar_scale", "master_step", "slave_step"):
            check_positive(name, getattr(self, name))
        if self.bar_max <= self.bar_min:
            raise ConfigError(f"bar_max must exceed bar_min, got bar_min={self.bar_min}, bar_max={self.bar_max}")
        for name in ("goal_reward", "step_reward", "violation_reward"):
            check_finite(name, getattr(self, name))
        for name in ("start_noise", "heading_noise"):
            check_non_negative(name, getattr(self, name))
        if isinstance(self.max_cycles, bool) or not isinstance(self.max_cycles, int) or self.max_cycles < 1:
            raise ConfigError(f"max_cycles must be a positive integer, got {self.max_cycles!r}")
        if self.slave_observation not in ("full", "relative"):
            raise ConfigError(f"slave_observation must be 'full' or 'relative', got {self.slave_observation!r}")


# --- the environment ------------------------------------------------------------------

_MASTER_COLOUR = (31, 119, 180)
_SLAVE_COLOUR = (230, 120, 20)
_MASTER_TRAIL = (150, 190, 225)
_SLAVE_TRAIL = (245, 195, 150)
_BAR_COLOUR = (30, 30, 30)
_WALL_COLOUR = (90, 90, 90)
_GOAL_COLOUR = (200, 235, 200)
_ROBOT_RADIUS_DRAWN = 9.0  # field units; robots are points for collisions, discs only on screen
_START_TRIES = 100


class BarCarryEnv(ParallelEnv):
    """
    ## Description

    The second task of Hwang, Lo and Chen, "Real-Valued Q-learning in Multi-agent
    Cooperation" (Section IV): two robots hold the ends of a straight bar whose length may
    vary within ``[bar_min, bar_max]`` and must carry it through a gate in a wall that
    spans the 900 x 500 field. The gate is narrower than the shortest bar, so the team has
    to turn the bar towards the direction of travel (+x) to pass. ``robot_0`` is the
    master: it leads towards the goal. ``robot_1`` is the slave: it keeps the bar at a
    comfortable length and out of the wall. Both move at once, every step.

    Robots are points; the bar is the segment between them. A step is a *violation* when
    a robot's move touches an obstacle or leaves the field (that robot stays), or the bar
    touches an obstacle or leaves its length range (the slave's move is undone, and if
    that is not enough, the master's too; see :func:`bar_transition`).
    ``infos[agent]["violation"]`` names it (``"out_of_field"``, ``"obstacle"``,
    ``"bar_obstacle"``, ``"bar_too_short"``, ``"bar_too_long"``, joined by ``+``) or is None.

    ## Observation Space

    ``Box(-1, 1, float32)``, per agent:

    - master, shape ``(2,)``: its position, each coordinate mapped linearly from the field to [-1, 1];
    - slave, shape ``(5,)``: its position (as above), the master's position relative to it
      divided by the longest bar ``bar_max * bar_scale`` (the bar is never longer, so this
      stays in [-1, 1]), and the bar length mapped linearly from ``[L_min, L_max]`` to [-1, 1].
      ``slave_observation="relative"`` drops the length (shape ``(4,)``): the paper's slave
      state is its position plus the master's relative position.

    Raw field coordinates are in ``infos[agent]["position"]``, the bar length in ``"bar_length"``.

    ## Action Space

    ``Box(-1, 1, (1,), float32)`` per agent: the heading ``action * pi`` (0 is +x, 0.5 is
    +y). The master moves ``master_step`` along it, the slave ``slave_step`` (a little
    more, so that it can keep up, as in the paper). There is no speed component: the
    paper's robots choose a direction only. The heading is periodic, so a finite action
    outside [-1, 1] is not clipped but turns further; NaN or infinite actions raise
    :class:`rvq.errors.ActionError`.

    ## Reward

    Master: ``step_reward`` every step, plus ``violation_reward`` when its own move was
    refused or undone, plus ``goal_reward`` on the step the episode terminates.
    Slave: 0 on a step with a violation it answers for (its own move, or any bar fault);
    otherwise ``1 - |L - L_mid| / (L_max - L_mid)`` for the bar length ``L`` after the
    step: 1 at ``L_mid = (L_min + L_max) / 2``, falling linearly to 0 at both limits.
    (``L_min = bar_min * bar_scale``, ``L_max = bar_max * bar_scale``.)

    ## Starting State

    The layout's starts; the slave's offset from the master is multiplied by
    ``bar_scale`` (a longer bar holds it further away). With ``start_noise > 0`` each
    robot is moved by a uniform offset in ``[-start_noise, start_noise]`` per coordinate,
    redrawn until the start is valid (up to 100 draws, then the noiseless start).
    ``reset(options={"master_start": (x, y), "slave_start": (x, y)})`` overrides the
    (noiseless) starts; other option keys are ignored.

    ## Episode End

    Terminated (both agents) when both robots are past the wall (``x > gate.x1``) and the
    master is inside the goal region. Truncated (both) after ``max_cycles`` steps.

    ## Arguments

    ``bar_carry_v0.parallel_env(render_mode=None, **kwargs)`` with the fields of
    :class:`BarCarryConfig`: ``layout`` (a shipped layout name such as ``"bar_gate"`` or
    a TOML path), ``bar_min=200``, ``bar_max=282.8427``, ``bar_scale=1`` (the paper's
    transfer test uses 1.5), ``master_step=20``, ``slave_step=24``, ``goal_reward=1``,
    ``step_reward=-0.01``, ``violation_reward=-0.1``, ``max_cycles=1000``,
    ``start_noise=0``, ``heading_noise=0`` (standard deviation in radians of Gaussian noise
    added to each heading), ``slave_observation="full"``. ``render_mode`` is ``"human"``
    or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "bar_carry_v0", "is_parallelizable": True, "render_fps": 10}

    def __init__(self, render_mode: str | None = None, config: BarCarryConfig | None = None, **kwargs: Any) -> None:
        base = dataclasses.asdict(config) if config is not None else {}
        self.config = from_mapping(BarCarryConfig, {**base, **kwargs})
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        cfg = self.config
        self.layout: BarLayout = load_bar_layout(cfg.layout)
        self.bar_min = cfg.bar_min * cfg.bar_scale
        self.bar_max = cfg.bar_max * cfg.bar_scale
        self.max_cycles = cfg.max_cycles
        self.master_start: Point = self.layout.master_start
        self.slave_start: Point = scaled_slave_start(self.layout, cfg.bar_scale)
        check_team_start(self.layout, self.master_start, self.slave_start, self.bar_min, self.bar_max)
        self.obstacle_array = np.array([[o.x0, o.y0, o.x1, o.y1] for o in self.layout.obstacles], dtype=np.float64).reshape(-1, 4)
        self._obstacle_rows = self.obstacle_array.tolist()
        f = self.layout.field
        self._field = (f.x0, f.y0, f.x1, f.y1)

        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        slave_dim = 5 if cfg.slave_observation == "full" else 4
        self._observation_spaces = {
            MASTER: gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32),
            SLAVE: gymnasium.spaces.Box(-1.0, 1.0, (slave_dim,), np.float32),
        }
        self._action_spaces = {a: gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32) for a in AGENTS}

        self.np_random: np.random.Generator | None = None
        self.np_random_seed: int | None = None
        self.num_steps = 0
        (self._mx, self._my), (self._sx, self._sy) = self.master_start, self.slave_start
        self._trails: tuple[list[Point], list[Point]] = ([], [])
        self._viewer: dict = {}

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._action_spaces[agent]

    @property
    def positions(self) -> tuple[Point, Point]:
        """Master and slave positions in field units."""
        return (self._mx, self._my), (self._sx, self._sy)

    @property
    def bar_length(self) -> float:
        return math.hypot(self._mx - self._sx, self._my - self._sy)

    # --- episode ------------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None or self.np_random is None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        master, slave = self._start(options or {})
        (self._mx, self._my), (self._sx, self._sy) = master, slave
        self.agents = list(AGENTS)
        self.num_steps = 0
        self._trails = ([master], [slave])
        infos = {a: self._info(a, None) for a in AGENTS}
        if self.render_mode == "human":
            self.render()
        return self._observations(), infos

    def _start(self, options: Mapping[str, Any]) -> tuple[Point, Point]:
        master = _option_point(options, "master_start", self.master_start)
        slave = _option_point(options, "slave_start", self.slave_start)
        check_team_start(self.layout, master, slave, self.bar_min, self.bar_max)
        noise = self.config.start_noise
        if noise == 0.0:
            return master, slave
        for _ in range(_START_TRIES):
            dmx, dmy, dsx, dsy = self.np_random.uniform(-noise, noise, size=4).tolist()
            candidate = (master[0] + dmx, master[1] + dmy), (slave[0] + dsx, slave[1] + dsy)
            try:
                check_team_start(self.layout, *candidate, self.bar_min, self.bar_max)
            except ConfigError:
                continue
            return candidate
        return master, slave

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            raise RvqError("step() called on a finished episode; call reset() first")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise ActionError(f"action given for unknown agent {unknown[0]!r} (agents: {', '.join(AGENTS)})")
        master_heading = _heading(MASTER, actions)
        slave_heading = _heading(SLAVE, actions)
        cfg = self.config
        if cfg.heading_noise > 0.0:
            noise_m, noise_s = self.np_random.normal(0.0, cfg.heading_noise, size=2).tolist()
            master_heading += noise_m
            slave_heading += noise_s
        fx0, fy0, fx1, fy1 = self._field
        self._mx, self._my, self._sx, self._sy, flags = bar_transition(
            self._mx, self._my, self._sx, self._sy, master_heading, slave_heading,
            cfg.master_step, cfg.slave_step, self.bar_min, self.bar_max,
            fx0, fy0, fx1, fy1, self._obstacle_rows,
        )
        self.num_steps += 1
        if self.render_mode is not None:
            self._trails[0].append((self._mx, self._my))
            self._trails[1].append((self._sx, self._sy))

        master_violation = describe_violation(flags, MASTER)
        slave_violation = describe_violation(flags, SLAVE)
        finish = self.layout.finish_x
        terminated = self._mx > finish and self._sx > finish and self.layout.goal.contains((self._mx, self._my))
        truncated = not terminated and self.num_steps >= self.max_cycles

        master_reward = cfg.step_reward
        if master_violation is not None:
            master_reward += cfg.violation_reward
        if terminated:
            master_reward += cfg.goal_reward
        slave_reward = 0.0 if slave_violation is not None else self._length_reward()

        observations = self._observations()
        rewards = {MASTER: master_reward, SLAVE: slave_reward}
        terminations = {MASTER: terminated, SLAVE: terminated}
        truncations = {MASTER: truncated, SLAVE: truncated}
        infos = {MASTER: self._info(MASTER, master_violation), SLAVE: self._info(SLAVE, slave_violation)}
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _length_reward(self) -> float:
        mid = 0.5 * (self.bar_min + self.bar_max)
        return max(0.0, 1.0 - abs(self.bar_length - mid) / (self.bar_max - mid))

    def _observations(self) -> dict[str, np.ndarray]:
        fx0, fy0, fx1, fy1 = self._field
        sx_scale, sy_scale = 2.0 / (fx1 - fx0), 2.0 / (fy1 - fy0)
        master = np.array([(self._mx - fx0) * sx_scale - 1.0, (self._my - fy0) * sy_scale - 1.0], dtype=np.float32)
        slave_values = [
            (self._sx - fx0) * sx_scale - 1.0,
            (self._sy - fy0) * sy_scale - 1.0,
            (self._mx - self._sx) / self.bar_max,
            (self._my - self._sy) / self.bar_max,
        ]
        if self.config.slave_observation == "full":
            slave_values.append(2.0 * (self.bar_length - self.bar_min) / (self.bar_max - self.bar_min) - 1.0)
        slave = np.array(slave_values, dtype=np.float32)
        # Rounding to float32 may step a hair outside the box at the field's edge.
        np.clip(master, -1.0, 1.0, out=master)
        np.clip(slave, -1.0, 1.0, out=slave)
        return {MASTER: master, SLAVE: slave}

    def _info(self, agent: str, violation: str | None) -> dict[str, Any]:
        x, y = (self._mx, self._my) if agent == MASTER else (self._sx, self._sy)
        return {"violation": violation, "position": (x, y), "bar_length": self.bar_length, "past_wall": x > self.layout.finish_x}

    # --- drawing ------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        frame = self._draw()
        if self.render_mode == "rgb_array":
            return frame
        show_human(frame, self._viewer)
        return None

    def _draw(self) -> np.ndarray:
        canvas = Canvas(self.layout.field)
        canvas.rect(self.layout.goal, _GOAL_COLOUR)
        for o in self.layout.obstacles:
            canvas.rect(o, _WALL_COLOUR)
        master_trail, slave_trail = self._trails
        if len(master_trail) > 1:
            canvas.polyline(master_trail, _MASTER_TRAIL, width=2)
            canvas.polyline(slave_trail, _SLAVE_TRAIL, width=2)
        canvas.line((self._mx, self._my), (self._sx, self._sy), _BAR_COLOUR, width=3)
        canvas.disc((self._sx, self._sy), _ROBOT_RADIUS_DRAWN, _SLAVE_COLOUR)
        canvas.disc((self._mx, self._my), _ROBOT_RADIUS_DRAWN, _MASTER_COLOUR)
        return canvas.to_array()

    def close(self) -> None:
        close_human(self._viewer)


def _heading(agent: str, actions: Mapping[str, Any]) -> float:
    """The heading in radians commanded by ``agent``'s action, refusing malformed input."""
    if agent not in actions:
        raise ActionError(f"no action given for {agent}")
    action = actions[agent]
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ActionError(f"action for {agent} must be a number or an array of shape (1,), got {action!r}") from None
    if values.size != 1 or values.ndim > 1:
        raise ActionError(f"action for {agent} must have shape (1,), got shape {values.shape}")
    value = float(values.reshape(-1)[0])
    if not math.isfinite(value):
        raise ActionError(f"action for {agent} is not finite: {value}")
    return value * math.pi


def _option_point(options: Mapping[str, Any], key: str, default: Point) -> Point:
    if key not in options:
        return default
    value = options[key]
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"reset option {key} must be a pair of numbers (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"reset option {key} must be finite, got {value!r}")
    return (x, y)
