"""One bar team's seed on the reference engine (Section IV, second half; Figs. 6-7).

The master (``robot_0``) and the slave (``robot_1``) are independent learners acting and
updating simultaneously, as in the paper; the remedies of Section V (pretraining the
master, sharing the bar's faults, skipping the master's update on a move the bar undid)
are options of the config (rvq.experiments.bar.BarConfig). A chain of ``env.n_robots``
robots (rvq.envs.bar_chain) is N - 1 such pairs in a row: robot ``k`` is the slave of robot
``k - 1``, and ``scheme`` chooses what each learns from and sees.

``cfg`` is duck-typed (rvq.experiments.bar.BarConfig is one); these read its ``agent``,
``base_seed``, ``trials``, ``checkpoints``, ``pretrain_master``, ``freeze_master``,
``master_shares_violations``, ``master_skips_team_undo``, ``eval_epsilon``,
``eval_epsilon_episodes``, ``eval_held_out``, ``scheme`` (if it has one), ``master`` and ``slave`` (each with ``for_kind(agent)``, the
robot's agent config), and ``env``: a rvq.envs.bar_carry.BarCarryConfig with ``make(**overrides)``
(the team's environment) and ``master_alone()`` (the master's pretraining environment).

``agent_engine`` (``train_team``, ``train_seed``): the agents' own steps, ``reference`` or
``fast`` (compiled, the same numbers): a drawn gate has no compiled loop (rvq.runs.engines),
so its runs step this loop with compiled agents.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium
import numpy as np

from rvq.agents import make_agent
from rvq.envs.bar_carry import MASTER, SLAVE  # noqa: F401  (this module's names too)
from rvq.envs.bar_chain import agent_names
from rvq.envs.bar_layouts import master_min_steps
from rvq.errors import ConfigError
from rvq.runs import episodes, monitor
from rvq.runs.episodes import SeedRun
from rvq.runs.seeding import run_seeds


def make_team(cfg: Any, env, agent_seed: int, slave_seed: int, agent_engine: str = "reference"):
    """The two robots' agents (master, slave): :func:`make_robots` of a team of two."""
    return tuple(make_robots(cfg, env, (agent_seed, slave_seed), agent_engine))


def make_robots(cfg: Any, env, seeds: Sequence[int], agent_engine: str = "reference") -> list:
    """One agent a robot, in chain order: robot 0 from ``cfg.master``, every other from ``cfg.slave``."""
    # interpreted steps by default: the reference's trials run them; the compiled engine reads only their arrays
    return [make_agent(cfg.agent, space, env.action_space(name), config, seed=seed, engine=agent_engine)
            for (name, space, config), seed in zip(robot_configs(cfg, env), seeds)]


def robot_configs(cfg: Any, env) -> list[tuple[str, Any, Any]]:
    """Each robot's ``(name, observation space, agent config)``, checked against each other.

    With ``cfg.scheme == "neighbours"`` a robot that has a follower observes its offset too
    (:func:`neighbour_spaces`), and a grid given for the plain observation is widened to it,
    the offset as finely as a slave's leader's.
    """
    spaces = neighbour_spaces(env) if scheme_of(cfg) == "neighbours" else [
        env.observation_space(name) for name in env.possible_agents]
    slave_grid = tuple(cfg.slave.for_kind(cfg.agent).grid)
    offset_grid = slave_grid[2:4] if len(slave_grid) >= 4 else slave_grid[:1] * 2
    out = []
    for k, (name, space) in enumerate(zip(env.possible_agents, spaces)):
        role, agents = ("master", cfg.master) if k == 0 else ("slave", cfg.slave)
        config = agents.for_kind(cfg.agent)
        dims, plain = space.shape[0], env.observation_space(name).shape[0]
        if dims > plain and len(config.grid) == plain > 1:
            config = dataclasses.replace(config, grid=tuple(config.grid) + offset_grid)
        if len(config.grid) not in (1, dims):  # the slave's state depends on env.slave_observation: say so
            raise ConfigError(
                f"{role}.{cfg.agent}.grid has {len(config.grid)} entries but {name} observes {dims} numbers "
                f"(env.slave_observation = {cfg.env.slave_observation!r}); give one per number, e.g. "
                f"--set {role}.{cfg.agent}.grid=[{','.join(['5'] * dims)}]")
        out.append((name, space, config))
    return out


def scheme_of(cfg: Any) -> str:
    """The run's learning scheme (rvq.experiments.bar.BarConfig.scheme); configs without one are master-slave."""
    return getattr(cfg, "scheme", "master-slave")


def neighbour_spaces(env) -> list:
    """Each robot's observation space when it also sees its follower: two numbers more, but the last robot's."""
    names = env.possible_agents
    spaces = []
    for k, name in enumerate(names):
        dims = env.observation_space(name).shape[0] + (2 if k + 1 < len(names) else 0)
        spaces.append(gymnasium.spaces.Box(-1.0, 1.0, (dims,), np.float32))
    return spaces


def with_neighbours(obs: dict, infos: dict, names: Sequence[str], scale: float) -> dict:
    """``obs`` with each robot's follower's offset from it (field units over ``scale``, the longest link) appended.

    Section V's remedy for "the master doesn't know the existence of the slave": the master sees
    where the robot behind it is, and each follower the robot behind it as well as the one ahead.
    An offset does not depend on where the gate is, so it is in the gate's frame as it stands.
    """
    out = {}
    for k, name in enumerate(names):
        if k + 1 == len(names):
            out[name] = obs[name]
            continue
        (x, y), (fx, fy) = infos[name]["position"], infos[names[k + 1]]["position"]
        offset = np.clip(np.array([(fx - x) / scale, (fy - y) / scale], dtype=np.float32), -1.0, 1.0)
        out[name] = np.concatenate([obs[name], offset])
    return out


class TrialStats(NamedTuple):
    """A learning trial's outcome (a tuple, as the compiled trial returns it)."""

    steps: int
    master_return: float
    slave_return: float
    success: bool
    violations: int


def run_trial(env, *team, mode: str, max_cycles: int, shares_violations: bool = False,
              violation_reward: float = 0.0, rng: np.random.Generator | None = None, epsilon: float = 0.05,
              trace: list | None = None, master_fixed: bool = False, skip_team_undo: bool = False,
              until: Callable[[Any], bool] | None = None, team_reward: bool = False,
              neighbours: float | None = None) -> TrialStats:
    """One trial of the team (master, slave, ... in chain order); ``learn`` explores and updates every
    robot, ``greedy``/``epsilon`` evaluate.

    Compiled twins (two robots): rvq.compiled.bar_trial.learn_trial and eval_trial.

    ``master_fixed`` (learning mode only): the master acts greedily and does not learn.
    ``skip_team_undo``: the master does not learn from a step that the bar undid.
    ``until``: sees every robot's observation, one after the other, after the reset and every step,
    and ends the trial (as a truncation) where it answers True (rvq.runs.episodes.CycleWatch).
    ``team_reward``: every robot learns from the master's reward with the team's faults charged
    (as ``shares_violations`` charges them), not from its own link's.
    ``neighbours``: each robot's observation gains its follower's offset over this length
    (:func:`with_neighbours`); None, the default, leaves the observations as the env gives them.
    """
    names = agent_names(len(team))
    master, followers = team[0], team[1:]
    obs, infos = env.reset()
    for agent in team:
        agent.reset()
    if neighbours is not None:
        obs = with_neighbours(obs, infos, names, neighbours)
    if trace is not None:
        trace.append(tuple(infos[name]["position"] for name in names))
    if until is not None:
        until(np.concatenate([obs[name] for name in names]))
    m_ret = 0.0
    f_ret = np.zeros(len(followers))
    violations = 0
    success = False
    steps = 0
    for steps in range(1, max_cycles + 1):
        actions = {}
        for name, agent in zip(names, team):
            if mode == "learn" and not (master_fixed and agent is master):
                actions[name] = agent.act(obs[name])
            elif mode == "epsilon" and rng.random() < epsilon:
                space = env.action_space(name)
                actions[name] = rng.uniform(space.low, space.high).astype(np.float32)
            else:
                actions[name] = agent.greedy(obs[name])
        next_obs, rewards, terms, truncs, infos = env.step(actions)
        if neighbours is not None:
            next_obs = with_neighbours(next_obs, infos, names, neighbours)
        m_reward = rewards[MASTER]
        follower_fault = any(infos[name]["violation"] is not None for name in names[1:])
        if (shares_violations or team_reward) and follower_fault and infos[MASTER]["violation"] is None:
            m_reward += violation_reward
        if mode == "learn" and not master_fixed and not (skip_team_undo and infos[MASTER]["undone_by_bar"]):
            master.update(obs[MASTER], actions[MASTER], m_reward, next_obs[MASTER], terms[MASTER], truncs[MASTER])
        for k, (name, agent) in enumerate(zip(names[1:], followers)):
            reward = m_reward if team_reward else rewards[name]
            if mode == "learn":
                agent.update(obs[name], actions[name], reward, next_obs[name], terms[name], truncs[name])
            f_ret[k] += reward
        m_ret += m_reward
        violations += follower_fault or infos[MASTER]["violation"] is not None
        if trace is not None:
            trace.append(tuple(infos[name]["position"] for name in names))
        obs = next_obs
        if terms[MASTER]:
            success = True
            break
        if truncs[MASTER] or (until is not None and until(np.concatenate([obs[name] for name in names]))):
            break
    # the followers' mean: with one follower, the slave's return as it always was
    return TrialStats(steps, m_ret, float(f_ret.sum() / len(followers)), success, violations)


def evaluate_team(cfg: Any, env, master, slave, min_steps: int, rng: np.random.Generator) -> dict:
    """A checkpoint of a team of two: :func:`evaluate_robots`."""
    return evaluate_robots(cfg, env, (master, slave), min_steps, rng)


def evaluate_robots(cfg: Any, env, team: Sequence, min_steps: int, rng: np.random.Generator) -> dict:
    played = {}
    neighbours = neighbour_scale(cfg, env)
    # the aided trial first, as it always was, so the evaluation environment's draws are unchanged
    for label, flag in (("greedy_aided", True), ("greedy", False)):
        saved = [agent.config for agent in team]
        for agent in team:
            agent.config = dataclasses.replace(agent.config, greedy_unstick=flag)
        g = run_trial(env, *team, mode="greedy", max_cycles=cfg.env.max_cycles, neighbours=neighbours)
        for agent, config in zip(team, saved):
            agent.config = config
        played[label] = (g.steps, g.success)
    greedy = {"greedy": played["greedy"], "greedy_aided": played["greedy_aided"]}  # the policy as learned first
    eps = [run_trial(env, *team, mode="epsilon", max_cycles=cfg.env.max_cycles, rng=rng, epsilon=cfg.eval_epsilon,
                     neighbours=neighbours) for _ in range(cfg.eval_epsilon_episodes)]
    return team_metrics(greedy, [(e.steps, e.success) for e in eps], min_steps)


def neighbour_scale(cfg: Any, env) -> float | None:
    """run_trial's ``neighbours``: the longest link where robots see their followers, else None."""
    return float(env.bar_max) if scheme_of(cfg) == "neighbours" else None


def team_metrics(greedy: dict[str, tuple[int, bool]], eps: Sequence[tuple[int, bool]], min_steps: int) -> dict:
    """A checkpoint's metrics from its greedy trials' ``(steps, success)`` (by label) and its epsilon-policy ones.

    Shared with the compiled engine (rvq.runs.fast_runs), which runs the same trials.
    """
    out: dict = {}
    for label, (steps, success) in greedy.items():
        out[f"{label}_success"] = float(success)
        out[f"{label}_steps"] = float(steps) if success else math.nan
        out[f"{label}_step_ratio"] = steps / min_steps if success else math.nan
    out["epsilon_success"] = float(np.mean([success for _, success in eps]))
    ok = [steps for steps, success in eps if success]
    out["epsilon_steps"] = float(np.median(ok)) if ok else math.nan
    return out


def pretrain(cfg: Any, master, env_seed: int) -> None:
    """The master alone on the same field for ``pretrain_master`` episodes."""
    nav = cfg.env.master_alone()
    nav.reset(seed=env_seed)
    for _ in range(cfg.pretrain_master):
        episodes.run_episode(nav, master, mode="learn", max_steps=cfg.env.max_cycles)


def train_team(cfg: Any, seed: int, master=None, slave=None, env_overrides: dict | None = None,
               agent_engine: str = "reference"):
    """Train one team (a fresh one, or the given agents) for ``cfg.trials``; returns (SeedRun, master, slave).

    With ``cfg.env.n_robots`` above two, (SeedRun, master, slave, robot_2, ...): :func:`train_robots`.
    The compiled engine runs the same :func:`trial_loop` (rvq.runs.fast_runs.train_team), with
    the master's pretraining on rvq.compiled.episodes."""
    run, team = train_robots(cfg, seed, None if master is None else (master, slave), env_overrides, agent_engine)
    return (run, *team)


def train_robots(cfg: Any, seed: int, team: Sequence | None = None, env_overrides: dict | None = None,
                 agent_engine: str = "reference") -> tuple[SeedRun, list]:
    """Train a team of ``cfg.env.n_robots`` (fresh, or the given agents in chain order); returns (SeedRun, agents).

    ``cfg.scheme``: ``master-slave`` (each robot learns from its own reward, the master from reaching
    the goal, each follower from its link), ``team-reward`` (every robot from the master's reward with
    the team's faults charged) or ``neighbours`` (master-slave, each robot seeing its follower's offset).
    """
    n = cfg.env.n_robots
    # a third robot's and later seeds come after the paper's six streams, so a team of two keeps its draws
    env_seed, agent_seed, slave_seed, eval_seed, eval_policy_seed, pre_seed, *more = run_seeds(
        cfg.base_seed, seed, 6 + n - 2)
    env, eval_env = cfg.env.make(**(env_overrides or {})), cfg.env.make(**eval_overrides(cfg, env_overrides))
    if team is None:
        team = make_robots(cfg, env, (agent_seed, slave_seed, *more), agent_engine)
        if cfg.pretrain_master:
            pretrain(cfg, team[0], pre_seed)
    team = list(team)
    min_steps = master_min_steps(cfg.env.master_layout(), cfg.env.master_step)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    scheme, neighbours = scheme_of(cfg), neighbour_scale(cfg, env)

    def learn() -> TrialStats:
        return run_trial(env, *team, mode="learn", max_cycles=cfg.env.max_cycles,
                         shares_violations=cfg.master_shares_violations, violation_reward=cfg.env.violation_reward,
                         master_fixed=cfg.freeze_master, skip_team_undo=cfg.master_skips_team_undo,
                         team_reward=scheme == "team-reward", neighbours=neighbours)

    run = trial_loop(seed, cfg.trials, cfg.checkpoints, learn,
                     lambda: evaluate_robots(cfg, eval_env, team, min_steps, eval_rng))
    return run, team


def trial_loop(seed: int, trials: int, checkpoints: Sequence[int], learn: Callable[[], tuple],
               evaluate: Callable[[], dict]) -> SeedRun:
    """A team's run on either engine: ``trials`` calls of ``learn`` (a trial's TrialStats, or its
    tuple), and ``evaluate`` (a checkpoint's metrics) after each trial that ``checkpoints`` names.

    The reference's trials are :func:`run_trial`'s; the compiled engine's are rvq.compiled.bar_trial's.
    """
    cols = {k: np.zeros(trials, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("slave_return", np.float64), ("success", np.bool_),
             ("violations", np.int64))}
    steps, master_return, slave_return = cols["steps"], cols["return"], cols["slave_return"]
    wins, violations = cols["success"], cols["violations"]
    rows, first_success = [], None
    marks = set(checkpoints)
    for trial in range(trials):
        n, m_ret, s_ret, success, faults = learn()
        steps[trial], master_return[trial], slave_return[trial], wins[trial], violations[trial] = (
            n, m_ret, s_ret, success, faults)
        if success and first_success is None:
            first_success = trial + 1
        if trial + 1 in marks:
            rows.append({"episode": trial + 1, **evaluate()})
            monitor.checkpoint_done(seed, rows[-1])
        monitor.episode_done(seed)
    return SeedRun(seed, cols, rows, first_success)


def eval_overrides(cfg: Any, env_overrides: dict | None) -> dict:
    """The evaluation environment's overrides: the run's, and the held-out gates with ``cfg.eval_held_out``."""
    return {**(env_overrides or {}), **({"gate_draw": "held_out"} if cfg.eval_held_out else {})}


def train_seed(cfg: Any, agent_dir: Path | None, seed: int, agent_engine: str = "reference") -> SeedRun:
    run, team = train_robots(cfg, seed, agent_engine=agent_engine)
    if agent_dir is not None:
        save_robots(agent_dir, seed, team)
        run.agent_path = str(agent_dir / robot_file(seed, 0))
    return run


def robot_file(seed: int, k: int) -> str:
    """Robot ``k``'s agent file in a run's ``agents/``: ``master`` and ``slave`` for the paper's two, then ``robot_K``."""
    return f"seed_{seed:03d}_{ROLES[k] if k < 2 else f'robot_{k}'}.npz"


ROLES = ("master", "slave")


def robot_role(k: int) -> str:
    """The role robot ``k``'s file records: the master, or a slave of the robot ahead of it."""
    return ROLES[min(k, 1)]


def save_robots(agent_dir: Path, seed: int, team: Sequence) -> None:
    agent_dir.mkdir(parents=True, exist_ok=True)
    for k, agent in enumerate(team):
        agent.save(agent_dir / robot_file(seed, k), role=robot_role(k))
