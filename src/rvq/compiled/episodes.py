"""A whole navigation training run as a numba kernel, its episodes inlined (rvq.runs.navigation.train_seed,
rvq.runs.episodes.run_episode).

``learn_episode`` is ``mode="learn"`` (act, step, update), ``eval_episode`` is
``mode="greedy"`` and ``mode="epsilon"``. The robot's position is the environment's whole
state, so a reset is placing it at the start; a state is encoded once, when observed,
and reused by the next act (the reference encodes it twice, to the same result).

:func:`train_run` takes what a run is made of as plain tuples and Generators (the agent's
parts, the environment's world, the environments' and the epsilon policy's Generators,
the plan and the record of rvq.runs.fast_runs), trains the agent's own arrays in place
and fills the record, which the engine layer turns into a SeedRun. It releases the GIL, so
runs of different seeds can share a process, one thread each. It is the one kernel: the
episodes are inlined into it (as kernels of their own, each was optimised once alone and
once more inside the run), and a bar master's pretraining is a run without checkpoints.
"""

from __future__ import annotations

import numpy as np

from rvq.compiled.jit import helper, kernel, leaf
from rvq.envs.navigation import in_goal, observe, step_robot
from rvq.features.fcmac import encode_into
from rvq.units.learner import act, greedy, learn, same_values
from rvq.units.numerics import hypot
from rvq.units.qlearning import reset_greedy_memory


@leaf
def measured(moves, n, travelled):
    """``travelled`` plus the lengths of the first n moves, added in order (as step by step)."""
    for i in range(n):
        travelled += hypot(moves[i, 0], moves[i, 1])
    return travelled


@helper
def learn_episode(fc, p, tables, ws, world, agent_rng, env_rng, max_steps, units_learn, o):
    """One training episode: ``(steps, return, success, path_length, bumps)``."""
    obs, next_obs = o.obs, o.next_obs
    indices, weights, next_indices, next_weights = o.indices, o.weights, o.next_indices, o.next_weights
    x, y = world.start_x, world.start_y
    observe(world, x, y, obs)
    home = encode_into(fc, obs, o.fcmac, indices, weights)
    reset_greedy_memory(ws)
    total, bumps, success, travelled = 0.0, 0, False, 0.0
    steps, command, row_kept = 0, 0, False
    # each move's length (CPython's hypot, emulated) was a long chain of dependent arithmetic
    # inside the step, about a tenth of it; measured in batches, the lengths overlap
    moves, unmeasured = o.moves, 0
    for steps in range(1, max_steps + 1):
        # the last update computed this state's row but for its command's column (row_kept)
        command = act(p, tables, ws, agent_rng, home, indices, weights, units_learn, row_kept, command)
        nx, ny, reward, terminated, bumped, _ = step_robot(world, env_rng, x, y, ws.action[0], False)
        if not bumped:
            moves[unmeasured, 0], moves[unmeasured, 1] = nx - x, ny - y
            unmeasured += 1
            if unmeasured == moves.shape[0]:
                travelled, unmeasured = measured(moves, unmeasured, travelled), 0
        x, y = nx, ny
        observe(world, x, y, next_obs)
        next_home = encode_into(fc, next_obs, o.fcmac, next_indices, next_weights)
        row_kept = learn(p, tables, ws, home, indices, weights, command, ws.offset, reward, next_home, next_indices,
                         next_weights, terminated, not same_values(obs, next_obs), True, units_learn)
        total, bumps = total + reward, bumps + bumped
        obs, next_obs, indices, next_indices = next_obs, obs, next_indices, indices
        weights, next_weights, home = next_weights, weights, next_home
        if terminated:
            success = in_goal(world, x, y)
            break
    return steps, total, success, measured(moves, unmeasured, travelled), bumps


@helper
def eval_episode(fc, p, tables, ws, world, env_rng, policy_rng, max_steps, unstick, epsilon, random_low,
                 random_high, o):
    """One greedy (``epsilon < 0``) or epsilon-policy episode: ``(steps, success, path_length)``."""
    obs = o.obs
    x, y = world.start_x, world.start_y
    observe(world, x, y, obs)
    reset_greedy_memory(ws)
    success, travelled = False, 0.0
    steps = 0
    action = ws.action
    for steps in range(1, max_steps + 1):
        if epsilon >= 0.0 and policy_rng.random() < epsilon:
            for j in range(action.shape[0]):
                action[j] = np.float32(policy_rng.uniform(random_low[j], random_high[j]))
        else:
            home = encode_into(fc, obs, o.fcmac, o.indices, o.weights)
            greedy(p, tables, ws, home, o.indices, o.weights, obs, unstick)
        x, y, reward, terminated, bumped, moved = step_robot(world, env_rng, x, y, action[0])
        if not bumped:
            travelled += moved
        observe(world, x, y, obs)
        if terminated:
            success = in_goal(world, x, y)
            break
    return steps, success, travelled


@kernel
def train_run(fc, p, tables, ws, world, agent_rng, env_rng, eval_env_rng, eval_policy_rng, plan, o, record):
    """train_seed's loop: the training episodes, and the evaluations at the checkpoints."""
    checkpoint = 0
    for ep in range(plan.episodes):
        steps, total, success, path, bumps = learn_episode(
            fc, p, tables, ws, world, agent_rng, env_rng, plan.max_steps, ep >= plan.q_first_episodes, o)
        record.steps[ep], record.returns[ep], record.success[ep] = steps, total, success
        record.path_length[ep], record.bumps[ep] = path, bumps
        if checkpoint == plan.checkpoints.shape[0] or plan.checkpoints[checkpoint] != ep + 1:
            continue
        for e in range(2 + plan.eval_epsilon_episodes):
            if e == 0:  # "greedy_aided": with the deadlock remedy
                unstick, epsilon = True, -1.0
            elif e == 1:  # "greedy": the policy as learned
                unstick, epsilon = False, -1.0
            else:  # the epsilon policy, with the config's remedy (off by default)
                unstick, epsilon = p.greedy_unstick, plan.eval_epsilon
            steps, success, path = eval_episode(fc, p, tables, ws, world, eval_env_rng, eval_policy_rng,
                                                plan.max_steps, unstick, epsilon, plan.random_low,
                                                plan.random_high, o)
            record.eval_steps[checkpoint, e] = steps
            record.eval_success[checkpoint, e] = success
            record.eval_path_length[checkpoint, e] = path
        checkpoint += 1
