"""A whole bar team's training (rvq.engine.bar.train_team) and evaluation as a numba kernel.

:func:`team_run` takes what a run is made of as plain tuples and Generators (both agents'
parts, the environments' worlds and Generators after their seeding reset, the epsilon
policy's Generator, the plan and the record of rvq.engine.fast_runs), trains the agents'
own arrays in place and fills the record; evaluate_team alone (the transfer's zero-shot
test) is a plan with no trials. It releases the GIL, so seeds can run on threads. The
master's pretraining episodes are the navigation kernel's, called from Python
(rvq.engine.fast_runs): a call costs about 0.05 ms, while a kernel calling it would be
compiled with its code again.
"""

from __future__ import annotations

from rvq.fast.bar_trial import eval_trial, learn_trial
from rvq.fast.jit import kernel


@kernel
def team_run(world, eval_world, master, slave, master_rng, slave_rng, env_rng, eval_env_rng, eval_policy_rng, plan,
             record):
    """train_team's trials, and evaluate_team's whenever ``plan.checkpoints`` names the trials done so far."""
    checkpoint = 0
    for trial in range(plan.trials + 1):
        if checkpoint < plan.checkpoints.shape[0] and plan.checkpoints[checkpoint] == trial:
            for e in range(2 + plan.eval_epsilon_episodes):
                if e < 2:  # "greedy" with the deadlock remedy, "greedy_plain" without it
                    epsilon, unstick = -1.0, 1 - e
                else:  # the epsilon policy, each robot with its config's remedy
                    epsilon, unstick = plan.eval_epsilon, -1
                steps, success = eval_trial(eval_world, master, slave, eval_env_rng, eval_policy_rng, epsilon,
                                            unstick, plan.max_cycles)
                record.eval_steps[checkpoint, e] = steps
                record.eval_success[checkpoint, e] = success
            checkpoint += 1
        if trial == plan.trials:
            break
        steps, m_ret, s_ret, success, violations = learn_trial(
            world, master, slave, master_rng, slave_rng, env_rng, plan.max_cycles, plan.shares_violations,
            plan.shares_reward, plan.master_fixed, plan.skip_team_undo)
        record.steps[trial], record.master_return[trial], record.slave_return[trial] = steps, m_ret, s_ret
        record.success[trial], record.violations[trial] = success, violations
