"""A whole navigation training run as one numba kernel (rvq.engine.navigation.train_seed).

:func:`train_run` takes what a run is made of as plain tuples and Generators (the agent's
parts, the environment's world, the environments' and the epsilon policy's Generators,
the plan and the record of rvq.engine.fast_runs), trains the agent's own arrays in place
and fills the record, which the engine layer turns into a SeedRun. The kernel releases
the GIL, so runs of different seeds can share a process, one thread each.
"""

from __future__ import annotations

from rvq.fast.episodes import eval_episode, learn_episode
from rvq.fast.jit import kernel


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
            if e == 0:  # "greedy": with the deadlock remedy
                unstick, epsilon = True, -1.0
            elif e == 1:  # "greedy_plain": without it
                unstick, epsilon = False, -1.0
            else:  # the epsilon policy, with the config's remedy
                unstick, epsilon = p.greedy_unstick, plan.eval_epsilon
            steps, success, path = eval_episode(fc, p, tables, ws, world, eval_env_rng, eval_policy_rng,
                                                plan.max_steps, unstick, epsilon, plan.random_low,
                                                plan.random_high, o)
            record.eval_steps[checkpoint, e] = steps
            record.eval_success[checkpoint, e] = success
            record.eval_path_length[checkpoint, e] = path
        checkpoint += 1
