"""The bar task for three or more robots: a chain of stretchable links, each one of the paper's bars.

Robot 0 is the master; robot ``k >= 1`` holds link ``k``, the bar between it and robot ``k - 1``
(its neighbour toward the master), and answers for that link as the paper's slave answers for
its bar. Every link keeps the bar's limits ``[bar_min, bar_max]`` (times ``bar_scale``) and may not
touch an obstacle. With two robots the chain is the paper's bar: :func:`chain_step` then moves,
rewards and flags as :func:`rvq.envs.bar_rules.bar_step` does (tests/envs/test_bar_team.py checks
it), though the two-robot environment keeps calling ``bar_step`` itself.

The rules are written in the subset of Python numba compiles, over a
:class:`rvq.envs.bar_rules.BarWorld` and the team's ``(n, 2)`` float64 positions.
"""

from __future__ import annotations

import math

import numpy as np

from rvq.envs.bar_layouts import BarLayout, check_robot_position, robot_may_stand
from rvq.envs.bar_rules import (BAR_FAULTS, BAR_OBSTACLE, BAR_TOO_LONG, BAR_TOO_SHORT, MASTER_BUMP, MASTER_OUT,
                                MASTER_UNDONE, START_TRIES, BarWorld, bar_fault, observe_master, observe_slave)
from rvq.envs.geometry import Point, segment_intersects_rect, segment_touches_any
from rvq.errors import ConfigError
from rvq.rule import rule
from rvq.units.numerics import generator_at, hypot

# A robot's flags: the master's bits of bar_rules, for every robot, with the faults it answers for.
ROBOT_OUT = MASTER_OUT  # its move would leave the field: it stays
ROBOT_BUMP = MASTER_BUMP  # its move would touch an obstacle: it stays
ROBOT_UNDONE = MASTER_UNDONE  # a link fault undid its move
LINK_FAULTS = BAR_OBSTACLE | BAR_TOO_SHORT | BAR_TOO_LONG
_BY_NEXT = 512  # while stepping: undone for the link behind it (its follower could not give way)
FLAG_VALUES = 512
"""Every robot's flags are below this (the describe table of rvq.vector.bar has one entry each)."""

# A follower's reward rule (BarCarryConfig.follower_reward), as the int the compiled rules read.
FOLLOW_LINK = 0  # the paper's slave reward for its link's length
FOLLOW_ALIGNED = 1  # that reward times how directly its leader is ahead of it in +x
FOLLOW_ALIGNED_TO_WALL = 2  # aligned until the follower is past the wall, the paper's reward after
FOLLOW_CLOSE = 3  # paid for a short link, aligned until past the wall
FOLLOW_CODES = {"link": FOLLOW_LINK, "aligned": FOLLOW_ALIGNED, "aligned-to-wall": FOLLOW_ALIGNED_TO_WALL,
                "close": FOLLOW_CLOSE}


def agent_names(n_robots: int) -> tuple[str, ...]:
    """``robot_0`` (the master) to ``robot_{n-1}``, in chain order."""
    return tuple(f"robot_{k}" for k in range(n_robots))


# --- the transition -------------------------------------------------------------------


@rule(reach="called")
def chain_transition(world: BarWorld, pos, prev, headings, flags, faults) -> None:
    """One simultaneous move of every robot of the chain at ``pos`` (``(n, 2)``, updated in place).

    ``headings`` in radians; ``prev`` receives the positions before the move. Writes each robot's
    flags and, at ``faults[k]``, every fault link ``k`` showed (``faults[0]`` stays 0).

    The rule, the paper's extended: a robot whose own move touches an obstacle or leaves the field
    stays. Then the links are checked from the master outward. A faulty link whose follower moved
    has the follower's move undone; one whose follower stands has its leader's move undone (the
    master leads, so a link gives way at its tail first), and the link before is checked again.
    Each robot is undone at most once, so this ends with every link valid: at worst every move is
    undone, the previous (valid) configuration.
    """
    n = pos.shape[0]
    f = world.field
    for k in range(n):
        x, y = pos[k, 0], pos[k, 1]
        prev[k, 0], prev[k, 1] = x, y
        step = world.master_step if k == 0 else world.slave_step
        nx = x + step * math.cos(headings[k])
        ny = y + step * math.sin(headings[k])
        flags[k], faults[k] = 0, 0
        if not (f[0] <= nx <= f[2] and f[1] <= ny <= f[3]):
            flags[k] = ROBOT_OUT
        elif segment_touches_any(x, y, nx, ny, world.obstacles):
            flags[k] = ROBOT_BUMP
        else:
            pos[k, 0], pos[k, 1] = nx, ny
    k = 1
    while k < n:
        fault = bar_fault(pos[k - 1, 0], pos[k - 1, 1], pos[k, 0], pos[k, 1], world.bar_min, world.bar_max,
                          world.obstacles)
        if fault == 0:
            k += 1
            continue
        faults[k] |= fault
        if pos[k, 0] != prev[k, 0] or pos[k, 1] != prev[k, 1]:
            pos[k, 0], pos[k, 1] = prev[k, 0], prev[k, 1]
            flags[k] |= ROBOT_UNDONE
        elif pos[k - 1, 0] != prev[k - 1, 0] or pos[k - 1, 1] != prev[k - 1, 1]:
            pos[k - 1, 0], pos[k - 1, 1] = prev[k - 1, 0], prev[k - 1, 1]
            flags[k - 1] |= ROBOT_UNDONE | _BY_NEXT
            k = max(k - 1, 1)
        else:  # both ends stand: the link was already so (a start no check refused); nothing to undo
            k += 1
    for k in range(n):
        if k > 0:
            flags[k] |= faults[k]  # a follower answers for its own link, as the paper's slave for the bar
        if flags[k] & _BY_NEXT:
            flags[k] = (flags[k] ^ _BY_NEXT) | faults[k + 1]


@rule
def chain_step(world: BarWorld, rng: np.random.Generator, pos, prev, steps: int, fractions, headings, flags, faults,
               rewards):
    """:meth:`BarCarryEnv.step` for a chain: moves ``pos`` and writes each robot's flags and reward.

    ``fractions[k]`` is robot ``k``'s action (a fraction of pi); ``headings``, ``prev`` and ``faults``
    are scratch. Returns ``(terminated, truncated)``. The master's reward is the paper's; robot
    ``k >= 1`` earns 0 when any of its flags is set, otherwise :func:`follower_reward` for link ``k``
    (by default the paper's slave reward, ``1 - |L_k - L_mid| / (L_max - L_mid)``).
    """
    n = pos.shape[0]
    for k in range(n):
        headings[k] = fractions[k] * math.pi
    if world.heading_noise > 0.0:
        for k in range(n):  # bar_step's draws, robot by robot
            headings[k] += 0.0 + world.heading_noise * rng.standard_normal()
    chain_transition(world, pos, prev, headings, flags, faults)
    g = world.goal
    terminated = g[0] <= pos[0, 0] <= g[2] and g[1] <= pos[0, 1] <= g[3]
    for k in range(n):
        terminated = terminated and pos[k, 0] > world.finish_x
    truncated = not terminated and steps + 1 >= world.max_cycles
    rewards[0] = world.step_reward
    if flags[0] & (ROBOT_OUT | ROBOT_BUMP | ROBOT_UNDONE):
        rewards[0] += world.violation_reward
    if terminated:
        rewards[0] += world.goal_reward
    for k in range(1, n):
        rewards[k] = 0.0
        if flags[k] == 0:
            rewards[k] = follower_reward(world, pos[k - 1, 0], pos[k - 1, 1], pos[k, 0], pos[k, 1])
    return terminated, truncated


@rule
def follower_reward(world: BarWorld, lx: float, ly: float, x: float, y: float) -> float:
    """The reward of a follower at ``(x, y)`` whose leader is at ``(lx, ly)``, its link valid and its flags clear.

    ``link`` (the paper's): ``1 - |L - L_mid| / (L_max - L_mid)``, floored at 0. ``aligned`` multiplies
    it by ``max(0, dx / L)``, ``dx = lx - x``: a chain is paid for lining up behind its master, the
    one shape that goes through a gate narrower than a link. ``aligned-to-wall`` multiplies only
    while the follower has not passed the wall (``x <= finish_x``): past it, the chain has to fold
    on the far side to bring its tail through, which a straight line forbids. ``close`` pays
    ``(L_max - L) / (L_max - L_min)`` instead, most for the shortest link, times the same factor
    until past the wall: a straight chain held at mid length spans ``(N - 1) L_mid``, more than
    the far side's width from three robots on; closed up, a chain of three fits (a longer one
    still has to fold).
    """
    dx = lx - x
    length = hypot(dx, ly - y)
    rule_code = world.follower_reward
    if rule_code == FOLLOW_CLOSE:
        reward = max(0.0, (world.bar_max - length) / (world.bar_max - world.bar_min))
    else:
        mid = 0.5 * (world.bar_min + world.bar_max)
        reward = max(0.0, 1.0 - abs(length - mid) / (world.bar_max - mid))
    aligned_here = rule_code == FOLLOW_ALIGNED_TO_WALL or rule_code == FOLLOW_CLOSE
    if rule_code == FOLLOW_ALIGNED or (aligned_here and x <= world.finish_x):
        reward *= max(0.0, dx / length)
    return reward


@rule
def observe_chain(world: BarWorld, pos, obs) -> None:
    """Every robot's observation, concatenated into ``obs`` in chain order (the joint observation).

    The master's is :func:`observe_master`'s; robot ``k``'s is :func:`observe_slave`'s with robot
    ``k - 1`` as its master (5 values, or 4 with the relative slave observation).
    """
    observe_master(world, pos[0, 0], pos[0, 1], obs)
    width = 5 if world.full_slave else 4
    for k in range(1, pos.shape[0]):
        observe_slave(world, pos[k - 1, 0], pos[k - 1, 1], pos[k, 0], pos[k, 1], obs[2 + (k - 1) * width:])


@rule(reach="called")
def chain_may_start(world: BarWorld, pos) -> bool:
    """Whether the chain may start at ``pos``: every robot in the field and off the obstacles, every link valid."""
    for k in range(pos.shape[0]):
        if not robot_may_stand(world.field, world.obstacles, pos[k, 0], pos[k, 1]):
            return False
        if k > 0:
            length = hypot(pos[k - 1, 0] - pos[k, 0], pos[k - 1, 1] - pos[k, 1])
            if not world.bar_min <= length <= world.bar_max:
                return False
            if segment_touches_any(pos[k - 1, 0], pos[k - 1, 1], pos[k, 0], pos[k, 1], world.obstacles):
                return False
    return True


@rule(reach="called")
def chain_start(world: BarWorld, rng: np.random.Generator, starts, pos) -> None:
    """The reset's start around the noiseless ``starts``, into ``pos``: :func:`rvq.envs.bar_rules.team_start`'s draw.

    Each coordinate, robot by robot, moves by a uniform draw in ``[-start_noise, start_noise]``,
    redrawn until :func:`chain_may_start`, :data:`START_TRIES` times at most; then ``starts``.
    """
    noise = world.start_noise
    if noise > 0.0:
        for _ in range(START_TRIES):
            for k in range(starts.shape[0]):
                pos[k, 0] = starts[k, 0] + rng.uniform(-noise, noise)
                pos[k, 1] = starts[k, 1] + rng.uniform(-noise, noise)
            if chain_may_start(world, pos):
                return
    for k in range(starts.shape[0]):
        pos[k, 0], pos[k, 1] = starts[k, 0], starts[k, 1]


@rule
def step_chains(world, generators, slave_reward_weight, starts, fractions, positions, prev, headings, steps,
                reset_next, obs, robot_rewards, rewards, terminated, truncated, flags, faults) -> None:
    """One step of ``m`` joint chain environments (``positions[i]`` the ``(n, 2)`` team), autoreset next step.

    As :func:`rvq.envs.bar_joint.step_teams` for the two-robot bar: a team whose episode ended on
    its previous step starts anew from ``starts`` (reward 0). The joint reward is the master's plus
    ``slave_reward_weight`` times the followers' mean.
    """
    for i in range(positions.shape[0]):
        p = positions[i]
        rng = generator_at(generators, i)
        n = p.shape[0]
        if reset_next[i]:
            chain_start(world, rng, starts, p)
            steps[i] = 0
            for k in range(n):
                flags[i, k], robot_rewards[i, k] = 0, 0.0
            rewards[i], terminated[i], truncated[i] = 0.0, False, False
        else:
            ended, cut = chain_step(world, rng, p, prev[i], steps[i], fractions[i], headings[i], flags[i], faults[i],
                                    robot_rewards[i])
            steps[i] += 1
            total = 0.0
            for k in range(1, n):
                total += robot_rewards[i, k]
            rewards[i] = robot_rewards[i, 0] + slave_reward_weight * (total / (n - 1))
            terminated[i], truncated[i] = ended, cut
        observe_chain(world, p, obs[i])
        reset_next[i] = terminated[i] or truncated[i]


# --- what the environment adds around the rules ---------------------------------------


def describe_robot(flags: int) -> str | None:
    """A chain robot's violation, as :func:`rvq.envs.bar_rules.describe_violation` names them; None if none."""
    names = []
    if flags & ROBOT_OUT:
        names.append("out_of_field")
    if flags & ROBOT_BUMP:
        names.append("obstacle")
    names.extend(name for bit, name in BAR_FAULTS if flags & bit)
    return "+".join(names) if names else None


def chain_starts(layout: BarLayout, slave_start: Point, n_robots: int, stagger: float) -> tuple[Point, ...]:
    """The noiseless start of ``n_robots >= 3``: a zigzag between the layout's two starts, the master in front.

    Even robots stand on the master's row, odd ones on the (scaled) slave's; each stands ``stagger``
    further back (-x) than the one before it, the last at the master's own x.
    """
    (mx, my), (sx, sy) = layout.master_start, slave_start
    points = []
    for k in range(n_robots):
        x = mx + (n_robots - 1 - k) * stagger
        points.append((x + (sx - mx), sy) if k % 2 else (x, my))
    return tuple(points)


def check_chain_start(layout: BarLayout, points, bar_min: float, bar_max: float) -> None:
    """Raise a ConfigError unless a chain may start at ``points``: the validator beside :func:`chain_may_start`."""
    where = f"layout '{layout.name}'"
    for k, p in enumerate(points):
        check_robot_position(layout, f"robot_{k} start", p)
        if p[0] >= layout.gate.x0:
            raise ConfigError(f"{where}: robot_{k} start ({p[0]:g}, {p[1]:g}) must lie before the gate "
                              f"(x < {layout.gate.x0:g}); fewer robots or a smaller chain_stagger fit")
    for k in range(1, len(points)):
        length = math.dist(points[k - 1], points[k])
        if not bar_min <= length <= bar_max:
            raise ConfigError(f"{where}: link {k} at the start is {length:.2f} long, outside [{bar_min:g}, {bar_max:g}]")
        for i, o in enumerate(layout.obstacles):
            if segment_intersects_rect(points[k - 1], points[k], o):
                raise ConfigError(f"{where}: link {k} at the start touches obstacle {i}")
