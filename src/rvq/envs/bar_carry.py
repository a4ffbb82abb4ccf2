"""Two robots joined by a bar pass a gate: the PettingZoo parallel environment.

:class:`BarCarryEnv` calls the task's rules (rvq.envs.bar_rules: :func:`bar_transition`,
:func:`bar_step`, the observations and the start draw), which the compiled engine compiles
too, and adds actions, infos and drawing around them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from rvq.config import check_finite, check_noise, check_non_negative, check_positive, check_step_limit, from_mapping
from rvq.envs.bar_layouts import DEFAULT_LAYOUT, BarLayout, check_team_start, load_bar_layout, scaled_slave_start
from rvq.envs.bar_rules import (  # noqa: F401  (the flags and rules are this module's public names too)
    AGENTS, BAR_FAULTS, BAR_OBSTACLE, BAR_TOO_LONG, BAR_TOO_SHORT, MASTER, MASTER_ANSWERS, MASTER_BUMP, MASTER_OUT,
    MASTER_UNDONE, SLAVE, SLAVE_ANSWERS, SLAVE_BUMP, SLAVE_OUT, SLAVE_UNDONE, START_TRIES, BarWorld, bar_step,
    bar_transition, describe_violation, observe_master, observe_slave, team_start,
)
from rvq.envs.bar_gates import GateDraw, draw_gate, gate_observations, gate_wall, observe_gate, split_wall
from rvq.envs.geometry import Point, Rect, segment_touches_box  # noqa: F401  (its home before geometry)
from rvq.envs.layouts import check_step_scale
from rvq.envs.navigation import MAX_HEADING_NOISE
from rvq.envs.render import Canvas, close_human, show_human
from rvq.errors import ActionError, ConfigError, RvqError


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
    """Truncation of a trial, at most rvq.config.MAX_EPISODE_STEPS."""
    start_noise: float = 0.0
    """Each robot starts up to this far (uniformly, per coordinate) from its layout start (see reset)."""
    heading_noise: float = 0.0
    """Standard deviation, in radians, of Gaussian noise added to each heading (at most
    rvq.envs.navigation.MAX_HEADING_NOISE)."""
    slave_observation: Literal["full", "relative"] = "full"
    """``relative``: own position and the master's relative position (the paper's slave state)."""
    gate_y: tuple[float, float] | None = None
    """Range ``[low, high]`` of the gate centre's y, drawn at every reset (the wall is redrawn around
    it); None, the default, keeps the layout's gate, the paper's task, and draws nothing."""
    gate_width: tuple[float, float] | None = None
    """Range ``[low, high]`` of the gate's width, drawn at every reset after the centre; None keeps
    the layout's width. Either range turns the drawn gate on, and each robot then observes it."""
    gate_y_held_out: tuple[float, float] | None = None
    """A band of gate centres inside ``gate_y`` that training draws never take (the held-out positions)."""
    gate_draw: Literal["train", "held_out"] = "train"
    """``train`` draws centres from ``gate_y`` minus ``gate_y_held_out``; ``held_out`` from the band
    alone (the evaluation on gates never seen in training)."""
    gate_frame: bool = True
    """With a drawn gate: each robot observes its height from the gate's centre instead of from the field's
    floor, in place of its absolute y (so a gate seen at another height is the same state), and the gate's
    height is not appended; a drawn width still is. False appends the gate's height relative to the robot
    after its absolute position (held-out gates: 0.57 plain greedy success against 0.83 in the frame,
    docs/reproduction.md). Without a drawn gate it changes nothing."""

    def __post_init__(self) -> None:
        for name in ("bar_min", "bar_max", "bar_scale", "master_step", "slave_step"):
            check_positive(name, getattr(self, name))
        if self.bar_max <= self.bar_min:
            raise ConfigError(f"bar_max must exceed bar_min, got bar_min={self.bar_min}, bar_max={self.bar_max}")
        for name in ("goal_reward", "step_reward", "violation_reward"):
            check_finite(name, getattr(self, name))
        check_non_negative("start_noise", self.start_noise)
        check_noise("heading_noise", self.heading_noise, MAX_HEADING_NOISE)
        check_step_limit("max_cycles", self.max_cycles)
        if self.slave_observation not in ("full", "relative"):
            raise ConfigError(f"slave_observation must be 'full' or 'relative', got {self.slave_observation!r}")
        for name in ("gate_y", "gate_width", "gate_y_held_out"):
            _check_range(name, getattr(self, name))
        if self.gate_width is not None and self.gate_width[0] <= 0:
            raise ConfigError(f"gate_width must be positive, got {list(self.gate_width)}")
        if self.gate_draw not in ("train", "held_out"):
            raise ConfigError(f"gate_draw must be 'train' or 'held_out', got {self.gate_draw!r}")
        held = self.gate_y_held_out
        if held is not None:
            y = self.gate_y
            if y is None or not (y[0] <= held[0] and held[1] <= y[1]) or (held[0] - y[0]) + (y[1] - held[1]) <= 0:
                raise ConfigError(f"gate_y_held_out {list(held)} must lie inside gate_y "
                                  f"{list(y) if y is not None else None} and leave some of it to train on")
        elif self.gate_draw == "held_out":
            raise ConfigError("gate_draw = 'held_out' needs gate_y_held_out, the band to draw from")

    @property
    def draws_gate(self) -> bool:
        """Whether a reset draws the gate (rvq.envs.bar_gates) rather than keeping the layout's."""
        return self.gate_y is not None or self.gate_width is not None

    @property
    def compiled_loop(self) -> bool:
        """Whether rvq.fast's compiled loops run this task: the layout's gate only (rvq.engine.runs)."""
        return not self.draws_gate


def _check_range(name: str, value) -> None:
    if value is None:
        return
    if len(value) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value) \
            or value[0] > value[1]:
        raise ConfigError(f"{name} must be a range [low, high] of finite numbers with low <= high, got {list(value)}")


# --- the environment ------------------------------------------------------------------

_MASTER_COLOUR = (31, 119, 180)
_SLAVE_COLOUR = (230, 120, 20)
_MASTER_TRAIL = (150, 190, 225)
_SLAVE_TRAIL = (245, 195, 150)
_BAR_COLOUR = (30, 30, 30)
_WALL_COLOUR = (90, 90, 90)
_GOAL_COLOUR = (200, 235, 200)
_ROBOT_RADIUS_DRAWN = 9.0  # field units; robots are points for collisions, discs only on screen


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

    ## Drawn gate

    With ``gate_y = (low, high)`` and/or ``gate_width = (low, high)``, every reset draws the
    gate from ``self.np_random`` before the start: its centre's y uniformly from ``gate_y``
    (the layout's centre when None), then its width uniformly from ``gate_width`` (the
    layout's when None); the wall (the obstacles exactly as wide as the gate) is redrawn
    around it. ``gate_y_held_out = (a, b)`` holds a band of centres out: ``gate_draw="train"``
    draws from ``gate_y`` minus the band, ``gate_draw="held_out"`` from the band alone, so a
    team can be evaluated on gate positions it never saw. Each robot then observes the gate
    relative to itself: the gate centre's y minus its own, scaled as the positions are
    (``2 / field height``) and clipped to [-1, 1], in place of its own y (``gate_frame=True``,
    the default: the robot sees the field in the gate's frame, so a gate at another height
    looks the same), and when widths vary, the width mapped from ``gate_width`` to [-1, 1]
    appended (master ``(2,)`` or ``(3,)``, slave 0 or 1 more than above). ``gate_frame=False``
    keeps the absolute y and appends the gate's relative height (master ``(3,)`` or ``(4,)``,
    slave 1 or 2 more). ``infos[agent]["gate"]`` is ``(centre_y, width)``.
    Left at None (the default), nothing is drawn and the task is the paper's, bit for bit.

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
    added to each heading), ``slave_observation="full"``, ``gate_y=None``, ``gate_width=None``,
    ``gate_y_held_out=None``, ``gate_draw="train"`` (the drawn gate). ``render_mode`` is ``"human"``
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
        for name in ("master_step", "slave_step"):
            check_step_scale(f"layout '{self.layout.name}'", name, getattr(cfg, name), self.layout.field)
        field = self.layout.field
        if cfg.start_noise > math.hypot(field.x1 - field.x0, field.y1 - field.y0):
            raise ConfigError(f"layout '{self.layout.name}': start_noise = {cfg.start_noise:g} is larger than the field: "
                              "set start_noise to a few steps (0 starts at the layout's points)")
        self.bar_min = cfg.bar_min * cfg.bar_scale
        self.bar_max = cfg.bar_max * cfg.bar_scale
        self._max_cycles = cfg.max_cycles
        self.master_start: Point = self.layout.master_start
        self.slave_start: Point = scaled_slave_start(self.layout, cfg.bar_scale)
        check_team_start(self.layout, self.master_start, self.slave_start, self.bar_min, self.bar_max)
        self.obstacle_array = np.array([[o.x0, o.y0, o.x1, o.y1] for o in self.layout.obstacles], dtype=np.float64).reshape(-1, 4)
        gate = self.layout.gate
        self.gate_centre, self.gate_width = 0.5 * (gate.y0 + gate.y1), gate.y1 - gate.y0
        self._gate_draw: GateDraw | None = None
        gate_dims = 0
        if cfg.draws_gate:
            y_range = tuple(cfg.gate_y) if cfg.gate_y is not None else (self.gate_centre, self.gate_centre)
            width_range = tuple(cfg.gate_width) if cfg.gate_width is not None else (self.gate_width, self.gate_width)
            self._other_rows = split_wall(self.layout, y_range, width_range)
            held = tuple(cfg.gate_y_held_out) if cfg.gate_y_held_out is not None else (0.0, 0.0)
            self._gate_draw = GateDraw(y_range[0], y_range[1], held[0], held[1], cfg.gate_draw == "held_out",
                                       width_range[0], width_range[1])
            gate_dims = gate_observations(width_range[0], width_range[1], cfg.gate_frame)
        self._world = self.world().plain()

        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._base_slave_dim = 5 if cfg.slave_observation == "full" else 4
        self._master_dim, self._slave_dim = 2 + gate_dims, self._base_slave_dim + gate_dims
        self._observation_spaces = {
            MASTER: gymnasium.spaces.Box(-1.0, 1.0, (self._master_dim,), np.float32),
            SLAVE: gymnasium.spaces.Box(-1.0, 1.0, (self._slave_dim,), np.float32),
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
    def max_cycles(self) -> int:
        """Truncation of a trial; assignable (PettingZoo's parallel API test sets it)."""
        return self._max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self._max_cycles = value
        if hasattr(self, "_world"):
            self._world = self._world._replace(max_cycles=int(value))

    @property
    def bar_length(self) -> float:
        return math.hypot(self._mx - self._sx, self._my - self._sy)

    def world(self) -> BarWorld:
        """This environment's geometry and parameters as the rules read them, rectangles as float64 arrays.

        What the compiled engine (rvq.fast) and the native vector environment
        (rvq.vector) step; a fresh copy each call.
        """
        cfg, layout = self.config, self.layout
        f, g = layout.field, layout.goal
        return BarWorld(
            field=np.array([f.x0, f.y0, f.x1, f.y1], dtype=np.float64), obstacles=self.obstacle_array.copy(),
            goal=np.array([g.x0, g.y0, g.x1, g.y1], dtype=np.float64), finish_x=float(layout.finish_x),
            master_start_x=float(self.master_start[0]), master_start_y=float(self.master_start[1]),
            slave_start_x=float(self.slave_start[0]), slave_start_y=float(self.slave_start[1]),
            master_step=float(cfg.master_step), slave_step=float(cfg.slave_step),
            bar_min=float(self.bar_min), bar_max=float(self.bar_max), goal_reward=float(cfg.goal_reward),
            step_reward=float(cfg.step_reward), violation_reward=float(cfg.violation_reward),
            max_cycles=int(self.max_cycles), start_noise=float(cfg.start_noise), heading_noise=float(cfg.heading_noise),
            full_slave=cfg.slave_observation == "full",
            x_scale=2.0 / (f.x1 - f.x0), y_scale=2.0 / (f.y1 - f.y0),
        )

    # --- episode ------------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None or self.np_random is None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        if self._gate_draw is not None:  # before the start, whose check reads the wall
            self._place_gate(*draw_gate(self._gate_draw, self.np_random))
        master, slave = self._start(options or {})
        (self._mx, self._my), (self._sx, self._sy) = master, slave
        self.agents = list(AGENTS)
        self.num_steps = 0
        self._trails = ([master], [slave])
        infos = {a: self._info(a, None) for a in AGENTS}
        if self.render_mode == "human":
            self.render()
        return self._observations(), infos

    def start_of(self, options: Mapping[str, Any] | None) -> tuple[Point, Point]:
        """The noiseless start (master, slave) that ``reset(options=options)`` draws around, the options checked."""
        options = {} if options is None else options
        if not isinstance(options, Mapping):
            raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
        # other keys pass: PettingZoo's api_test resets with an option no environment knows
        master = _option_point(options, "master_start", self.master_start)
        slave = _option_point(options, "slave_start", self.slave_start)
        check_team_start(self.layout, master, slave, self.bar_min, self.bar_max)
        return master, slave

    def _place_gate(self, centre: float, width: float) -> None:
        gate, field = self.layout.gate, self.layout.field
        rows = gate_wall(self._other_rows, gate.x0, gate.x1, field.y0, field.y1, centre, width)
        self.gate_centre, self.gate_width = centre, width
        self.obstacle_array = np.array(rows, dtype=np.float64).reshape(-1, 4)
        self._world = self._world._replace(obstacles=rows)

    @property
    def gate(self) -> Rect:
        """The gate of the current episode (the layout's, unless the gate is drawn)."""
        g = self.layout.gate
        return Rect(g.x0, self.gate_centre - 0.5 * self.gate_width, g.x1, self.gate_centre + 0.5 * self.gate_width)

    def _start(self, options: Mapping[str, Any]) -> tuple[Point, Point]:
        master, slave = self.start_of(options)
        mx, my, sx, sy = team_start(self._world, self.np_random, master[0], master[1], slave[0], slave[1])
        return (mx, my), (sx, sy)

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            when = "on a finished episode" if self.num_steps else "before reset()"
            raise RvqError(f"step() called {when}; call reset() first")
        if not isinstance(actions, Mapping):
            raise ActionError(f"step() takes a dict of actions by agent ({', '.join(AGENTS)}), got {describe_action(actions)}")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise ActionError(f"action given for unknown agent {unknown[0]!r} (agents: {', '.join(AGENTS)})")
        (self._mx, self._my, self._sx, self._sy, flags, master_reward, slave_reward, terminated,
         truncated) = bar_step(self._world, self.np_random, self._mx, self._my, self._sx, self._sy, self.num_steps,
                               _action_value(MASTER, actions), _action_value(SLAVE, actions))
        self.num_steps += 1
        if self.render_mode is not None:
            self._trails[0].append((self._mx, self._my))
            self._trails[1].append((self._sx, self._sy))

        master_violation = describe_violation(flags, MASTER)
        slave_violation = describe_violation(flags, SLAVE)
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

    def _observations(self) -> dict[str, np.ndarray]:
        master, slave = np.empty(self._master_dim, dtype=np.float32), np.empty(self._slave_dim, dtype=np.float32)
        observe_master(self._world, self._mx, self._my, master)
        observe_slave(self._world, self._mx, self._my, self._sx, self._sy, slave)
        d = self._gate_draw
        if d is not None:  # each robot sees the gate relative to itself
            w, frame = self._world, self.config.gate_frame
            for obs, y, base in ((master, self._my, 2), (slave, self._sy, self._base_slave_dim)):
                observe_gate(obs, 1 if frame else base, base if frame else base + 1, y, self.gate_centre,
                             self.gate_width, w.y_scale, d.width_low, d.width_high)
        return {MASTER: master, SLAVE: slave}

    def _info(self, agent: str, violation: str | None) -> dict[str, Any]:
        x, y = (self._mx, self._my) if agent == MASTER else (self._sx, self._sy)
        info = {"violation": violation, "position": (x, y), "bar_length": self.bar_length, "past_wall": x > self.layout.finish_x}
        if self._gate_draw is not None:
            info["gate"] = (self.gate_centre, self.gate_width)
        return info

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
        for o in self.obstacle_array:  # the current wall, which a drawn gate moves
            canvas.rect(Rect(*(float(v) for v in o)), _WALL_COLOUR)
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


def describe_action(value: Any) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text[:60]}" if len(text) <= 60 else f"{type(value).__name__} {text[:57]}..."


def _action_value(agent: str, actions: Mapping[str, Any]) -> float:
    """``agent``'s action as a float (the heading in fractions of pi), refusing malformed input."""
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
    return value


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
