"""Robots joined by a bar pass a gate: the PettingZoo parallel environment.

:class:`BarCarryEnv` calls the task's rules (rvq.envs.bar_rules: :func:`bar_transition`,
:func:`bar_step`, the observations and the start draw, or rvq.envs.bar_chain's for three or
more robots), which the compiled engine compiles too, and adds actions, infos and drawing
around them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from rvq.config import from_mapping
from rvq.envs.bar_chain import FOLLOW_CODES, agent_names, chain_start, chain_starts, chain_step, check_chain_start, describe_robot
from rvq.envs.bar_config import BarCarryConfig
from rvq.envs.bar_drawing import draw_team
from rvq.envs.bar_gates import GateDraw, draw_gate, gate_observations, gate_wall, observe_gate, split_wall
from rvq.envs.bar_inputs import action_value, option_point, option_points
from rvq.envs.bar_layouts import BarLayout, check_team_start, scaled_slave_start
from rvq.envs.bar_rules import (  # noqa: F401  (the flags and rules are this module's public names too)
    AGENTS, BAR_FAULTS, BAR_OBSTACLE, BAR_TOO_LONG, BAR_TOO_SHORT, MASTER, MASTER_ANSWERS, MASTER_BUMP, MASTER_OUT,
    MASTER_UNDONE, MASTER_UNDONE_BITS, SLAVE, SLAVE_ANSWERS, SLAVE_BUMP, SLAVE_OUT, SLAVE_UNDONE, SLAVE_UNDONE_BITS,
    START_TRIES, BarWorld, bar_step,
    bar_transition, describe_violation, observe_master, observe_slave, team_start, undone_by_bar,
)
from rvq.envs.geometry import Point, Rect, segment_touches_box  # noqa: F401  (its home before geometry)
from rvq.envs.layouts import check_step_scale
from rvq.envs.render import close_human, show_human
from rvq.errors import ActionError, ConfigError, RvqError


# --- the environment ------------------------------------------------------------------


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
    ``"bar_obstacle"``, ``"bar_too_short"``, ``"bar_too_long"``, joined by ``+``) or is None, and
    ``infos[agent]["undone_by_bar"]`` says whether the bar alone undid that robot's move
    (:func:`rvq.envs.bar_rules.undone_by_bar`).

    ## More robots

    ``n_robots = N >= 3`` makes the load a chain: ``robot_0`` (the master) leads, and each
    ``robot_k`` holds link ``k``, a stretchable bar to ``robot_{k-1}`` with the same limits
    ``[L_min, L_max]`` (the paper's 200 to 282.8427, times ``bar_scale``). A chain rather than
    robots at the corners of a stretching polygon, because: each link is exactly the paper's
    bar, so the paper's slave (a robot keeping one bar valid behind the robot it follows)
    carries over to every link, and a team of N is N - 1 master-slave pairs in a row; the
    chain can thread the paper's gate (100 wide, narrower than the shortest link, so every
    link must turn to pass, as the bar does), whereas a triangle whose sides keep those
    limits is at least 141.42 across in every direction (the thinnest is the right isosceles
    one, legs 200 and hypotenuse 282.8427: 200 * 200 / 282.8427 across) and would need its
    own, wider gate; and for N >= 4 the sides do not fix a polygon's shape (it can fold flat
    or cross itself), so the corners would need limits the paper does not give. So the gate
    stays the layout's for any N: sized for the load's narrowest cross-section, a link held
    along +x. A drawn gate (below) works for any N. The chain is at least ``(N - 1) L_min``
    long (1000 for N = 6), so beyond the wall (420 x 500 on ``bar_gate``) a long team has to
    fold to fit; ``far_side = "chain"`` lengthens the field and moves the goal (N - 2) mid-length
    links further, where a straight chain at mid length fits with its master in the goal.

    The rules (rvq.envs.bar_chain) extend the paper's: a robot's own move is refused as
    before; then links are checked from the master outward, and a faulty link undoes its
    follower's move, or, when the follower stood still, its leader's (the master leads, so
    the chain gives way at the tail first). Robot ``k >= 1`` observes, is rewarded and
    answers for link ``k`` as the slave does for the bar, with ``robot_{k-1}`` in the
    master's place (and for link ``k + 1`` too on a step that link undid its move); the
    master's observation and reward are the paper's. Links may cross and
    robots share a point: only the obstacles and the field stop them. The episode
    terminates when every robot is past the wall and the master is in the goal. The start is
    a zigzag: even robots on the master's start row, odd ones on the slave's, each
    ``chain_stagger`` further back in x than the one before, the last at the master's start
    x (at most 8 robots fit before the paper's gate at the default stagger). ``N = 2`` is
    the paper's task, bit for bit, the rules of rvq.envs.bar_rules.

    ## Observation Space

    ``Box(-1, 1, float32)``, per agent:

    - master, shape ``(2,)``: its position, each coordinate mapped linearly from the field to [-1, 1];
    - slave, shape ``(5,)``: its position (as above), the master's position relative to it
      divided by the longest bar ``bar_max * bar_scale`` (the bar is never longer, so this
      stays in [-1, 1]), and the bar length mapped linearly from ``[L_min, L_max]`` to [-1, 1].
      ``slave_observation="relative"`` drops the length (shape ``(4,)``): the paper's slave
      state is its position plus the master's relative position.

    Raw field coordinates are in ``infos[agent]["position"]``, the bar length in ``"bar_length"``
    (with more robots, the length of the agent's link; the master's is link 1's).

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
    (noiseless) starts, ``{"starts": [(x, y), ...]}`` the N starts of a chain; other option
    keys are ignored.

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

    Terminated (every agent) when every robot is past the wall (``x > gate.x1``) and the
    master is inside the goal region. Truncated (both) after ``max_cycles`` steps.

    ## Arguments

    ``bar_carry_v0.parallel_env(render_mode=None, **kwargs)`` with the fields of
    :class:`BarCarryConfig`: ``layout`` (a shipped layout name such as ``"bar_gate"`` or
    a TOML path), ``n_robots=2``, ``chain_stagger=40``, ``bar_min=200``, ``bar_max=282.8427``, ``bar_scale=1`` (the paper's
    transfer test uses 1.5), ``master_step=20``, ``slave_step=24``, ``goal_reward=1``,
    ``step_reward=-0.01``, ``violation_reward=-0.1``, ``max_cycles=1000``,
    ``start_noise=0``, ``heading_noise=0`` (standard deviation in radians of Gaussian noise
    added to each heading), ``slave_observation="full"``, ``gate_y=None``, ``gate_width=None``,
    ``gate_y_held_out=None``, ``gate_draw="train"`` (the drawn gate), ``follower_reward="link"`` and
    ``far_side="layout"`` (chains). ``render_mode`` is ``"human"`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "bar_carry_v0", "is_parallelizable": True, "render_fps": 10}

    def __init__(self, render_mode: str | None = None, config: BarCarryConfig | None = None, **kwargs: Any) -> None:
        base = dataclasses.asdict(config) if config is not None else {}
        self.config = from_mapping(BarCarryConfig, {**base, **kwargs})
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        cfg = self.config
        self.layout: BarLayout = cfg.team_layout()
        for name in ("master_step", "slave_step"):
            check_step_scale(f"layout '{self.layout.name}'", name, getattr(cfg, name), self.layout.field)
        field = self.layout.field
        if cfg.start_noise > math.hypot(field.x1 - field.x0, field.y1 - field.y0):
            raise ConfigError(f"layout '{self.layout.name}': start_noise = {cfg.start_noise:g} is larger than the field: "
                              "set start_noise to a few steps (0 starts at the layout's points)")
        self.bar_min = cfg.bar_min * cfg.bar_scale
        self.bar_max = cfg.bar_max * cfg.bar_scale
        self._max_cycles = cfg.max_cycles
        self.n_robots = n = cfg.n_robots
        self.master_start: Point = self.layout.master_start
        self.slave_start: Point = scaled_slave_start(self.layout, cfg.bar_scale)
        if n == 2:
            self.starts: tuple[Point, ...] = (self.master_start, self.slave_start)
            check_team_start(self.layout, self.master_start, self.slave_start, self.bar_min, self.bar_max)
        else:
            self.starts = chain_starts(self.layout, self.slave_start, n, cfg.chain_stagger)
            check_chain_start(self.layout, self.starts, self.bar_min, self.bar_max)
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

        self.possible_agents = list(agent_names(n))
        self.agents: list[str] = []
        self._base_slave_dim = 5 if cfg.slave_observation == "full" else 4
        self._master_dim, self._slave_dim = 2 + gate_dims, self._base_slave_dim + gate_dims
        self._observation_spaces = {
            a: gymnasium.spaces.Box(-1.0, 1.0, (self._master_dim if k == 0 else self._slave_dim,), np.float32)
            for k, a in enumerate(self.possible_agents)
        }
        self._action_spaces = {a: gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32) for a in self.possible_agents}

        self.np_random: np.random.Generator | None = None
        self.np_random_seed: int | None = None
        self.num_steps = 0
        self._pos = np.array(self.starts, dtype=np.float64)  # (n, 2): the rules' form of the team
        # the chain rules' buffers (two robots step bar_step on plain floats instead)
        self._prev, self._fractions, self._headings = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
        self._flags, self._faults = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self._rewards = np.zeros(n)
        self._trails: tuple[list[Point], ...] = tuple([] for _ in range(n))
        self._viewer: dict = {}

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._action_spaces[agent]

    @property
    def positions(self) -> tuple[Point, ...]:
        """Every robot's position in field units, master first (master and slave for two robots)."""
        return tuple((x, y) for x, y in self._pos.tolist())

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
        """The bar's length; with more robots, link 1's (between the master and ``robot_1``)."""
        return self.link_lengths[0]

    @property
    def link_lengths(self) -> tuple[float, ...]:
        """Each link's length, link 1 (master to ``robot_1``) first; two robots have the bar only."""
        p = self._pos.tolist()
        return tuple(math.hypot(p[k - 1][0] - p[k][0], p[k - 1][1] - p[k][1]) for k in range(1, len(p)))

    def world(self) -> BarWorld:
        """This environment's geometry and parameters as the rules read them, rectangles as float64 arrays.

        What the compiled engine (rvq.compiled) and the native vector environment
        (rvq.vector) step; a fresh copy each call. With more robots, ``master_start`` and
        ``slave_start`` are robots 0 and 1's: the chain's starts are :attr:`starts`.
        """
        cfg, layout = self.config, self.layout
        f, g = layout.field, layout.goal
        (msx, msy), (ssx, ssy) = self.starts[0], self.starts[1]
        return BarWorld(
            field=np.array([f.x0, f.y0, f.x1, f.y1], dtype=np.float64), obstacles=self.obstacle_array.copy(),
            goal=np.array([g.x0, g.y0, g.x1, g.y1], dtype=np.float64), finish_x=float(layout.finish_x),
            master_start_x=float(msx), master_start_y=float(msy), slave_start_x=float(ssx), slave_start_y=float(ssy),
            master_step=float(cfg.master_step), slave_step=float(cfg.slave_step),
            bar_min=float(self.bar_min), bar_max=float(self.bar_max), goal_reward=float(cfg.goal_reward),
            step_reward=float(cfg.step_reward), violation_reward=float(cfg.violation_reward),
            max_cycles=int(self.max_cycles), start_noise=float(cfg.start_noise), heading_noise=float(cfg.heading_noise),
            full_slave=cfg.slave_observation == "full",
            x_scale=2.0 / (f.x1 - f.x0), y_scale=2.0 / (f.y1 - f.y0),
            follower_reward=FOLLOW_CODES[cfg.follower_reward],
        )

    # --- episode ------------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None or self.np_random is None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        if self._gate_draw is not None:  # before the start, whose check reads the wall
            self._place_gate(*draw_gate(self._gate_draw, self.np_random))
        self._start(options or {})
        self.agents = list(self.possible_agents)
        self.num_steps = 0
        self._trails = tuple([p] for p in self.positions)
        infos = {a: self._info(k, None) for k, a in enumerate(self.possible_agents)}
        if self.render_mode == "human":
            self.render()
        return self._observations(), infos

    def start_of(self, options: Mapping[str, Any] | None) -> tuple[Point, ...]:
        """The noiseless start (master, slave, ...) that ``reset(options=options)`` draws around, the options checked."""
        options = {} if options is None else options
        if not isinstance(options, Mapping):
            raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
        # other keys pass: PettingZoo's api_test resets with an option no environment knows
        if self.n_robots > 2:
            if "starts" not in options:
                return self.starts
            points = option_points(options["starts"], self.n_robots)
            check_chain_start(self.layout, points, self.bar_min, self.bar_max)
            return points
        master = option_point(options, "master_start", self.master_start)
        slave = option_point(options, "slave_start", self.slave_start)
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

    def _start(self, options: Mapping[str, Any]) -> None:
        starts = self.start_of(options)
        if self.n_robots == 2:
            (mx, my), (sx, sy) = starts
            self._pos[:] = np.reshape(team_start(self._world, self.np_random, mx, my, sx, sy), (2, 2))
        else:
            chain_start(self._world, self.np_random, np.array(starts, dtype=np.float64), self._pos)

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            when = "on a finished episode" if self.num_steps else "before reset()"
            raise RvqError(f"step() called {when}; call reset() first")
        if not isinstance(actions, Mapping):
            text = repr(actions)
            shown = text if len(text) <= 60 else text[:57] + "..."
            raise ActionError(f"step() takes a dict of actions by agent ({', '.join(self.possible_agents)}), "
                              f"got {type(actions).__name__} {shown}")
        unknown = [a for a in actions if a not in self.possible_agents]
        if unknown:
            raise ActionError(f"action given for unknown agent {unknown[0]!r} (agents: {', '.join(self.possible_agents)})")
        values = [action_value(a, actions) for a in self.possible_agents]
        if self.n_robots == 2:
            (mx, my), (sx, sy) = self.positions
            (mx, my, sx, sy, flags, master_reward, slave_reward, terminated,
             truncated) = bar_step(self._world, self.np_random, mx, my, sx, sy, self.num_steps, values[0], values[1])
            self._pos[:] = ((mx, my), (sx, sy))
            violations = [describe_violation(flags, MASTER), describe_violation(flags, SLAVE)]
            undone = [undone_by_bar(flags, *MASTER_UNDONE_BITS), undone_by_bar(flags, *SLAVE_UNDONE_BITS)]
            reward_values = [master_reward, slave_reward]
        else:
            self._fractions[:] = values
            terminated, truncated = chain_step(self._world, self.np_random, self._pos, self._prev, self.num_steps,
                                               self._fractions, self._headings, self._flags, self._faults, self._rewards)
            terminated, truncated = bool(terminated), bool(truncated)
            violations = [describe_robot(f) for f in self._flags.tolist()]
            undone = [undone_by_bar(f, *MASTER_UNDONE_BITS) for f in self._flags.tolist()]  # a chain robot's bits
            reward_values = self._rewards.tolist()
        self.num_steps += 1
        if self.render_mode is not None:
            for trail, point in zip(self._trails, self.positions):
                trail.append(point)

        agents = self.possible_agents
        observations = self._observations()
        rewards = dict(zip(agents, reward_values))
        terminations = {a: terminated for a in agents}
        truncations = {a: truncated for a in agents}
        infos = {a: self._info(k, violations[k], undone[k]) for k, a in enumerate(agents)}
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _observations(self) -> dict[str, np.ndarray]:
        p, w, d = self._pos.tolist(), self._world, self._gate_draw
        observations = {}
        for k, agent in enumerate(self.possible_agents):
            if k == 0:
                obs, base = np.empty(self._master_dim, dtype=np.float32), 2
                observe_master(w, p[0][0], p[0][1], obs)
            else:
                obs, base = np.empty(self._slave_dim, dtype=np.float32), self._base_slave_dim
                observe_slave(w, p[k - 1][0], p[k - 1][1], p[k][0], p[k][1], obs)
            if d is not None:  # each robot sees the gate relative to itself
                frame = self.config.gate_frame
                observe_gate(obs, 1 if frame else base, base if frame else base + 1, p[k][1], self.gate_centre,
                             self.gate_width, w.y_scale, d.width_low, d.width_high)
            observations[agent] = obs
        return observations

    def _info(self, k: int, violation: str | None, undone: bool = False) -> dict[str, Any]:
        x, y = self._pos[k].tolist()
        info = {"violation": violation, "undone_by_bar": undone, "position": (x, y),
                "bar_length": self.link_lengths[max(k, 1) - 1], "past_wall": x > self.layout.finish_x}
        if self._gate_draw is not None:
            info["gate"] = (self.gate_centre, self.gate_width)
        return info

    # --- drawing ------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        frame = draw_team(self.layout, self.obstacle_array, self._trails, self.positions)
        if self.render_mode == "rgb_array":
            return frame
        show_human(frame, self._viewer)
        return None

    def close(self) -> None:
        close_human(self._viewer)
