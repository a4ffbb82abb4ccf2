"""Every kernel of the compiled engine, in one namespace (what rvq.fast.kernels() returns).

``agent_state`` / ``agent_act`` / ``agent_update`` / ``agent_reset`` are the compiled agent
a user calls (rvq.agents), ``run_navigation`` the entry point of a navigation run,
``run_bar_team`` and ``evaluate_bar_team`` a bar run's, ``navigation_steps`` and
``bar_joint_steps`` the native vector environments' (rvq.vector); the smaller kernels are
here for tests and benchmarks. Importing this module first compiles the shared rules'
code (rvq.fast.rules) and drops any cached compiled code older than the sources
(rvq.fast.cache).
"""

from rvq.fast import rules  # noqa: I001  (first: compiles the shared rules' code before any kernel)
from rvq.fast import agent, bar_run, bar_trial, envs, episodes, fcmac, numerics, run
from rvq.fast.agent import (agent_act, agent_act_batch, agent_reset, agent_reset_batch, agent_state, agent_update,
                            agent_update_batch, entries, new_state)
from rvq.fast.bar_run import BarPlan, BarRecord, evaluate_bar_team, run_bar_team, team_run
from rvq.fast.bar_trial import eval_trial, learn_trial
from rvq.fast.cache import drop_stale_caches
from rvq.fast.envs import bar_joint_steps, navigation_steps
from rvq.fast.episodes import eval_episode, learn_episode
from rvq.fast.numerics import generator_table, hypot, pairwise_sum
from rvq.fast.run import RunRecord, run_navigation, train_run

for _module in (agent, bar_run, bar_trial, envs, episodes, run):
    rules.bind(_module)
drop_stale_caches([agent, bar_run, bar_trial, envs, episodes, fcmac, numerics, run])

__all__ = [
    "BarPlan", "BarRecord", "RunRecord", "agent_act", "agent_act_batch", "agent_reset", "agent_reset_batch",
    "agent_state", "agent_update", "agent_update_batch", "entries", "new_state",
    "bar_joint_steps", "eval_episode", "eval_trial", "evaluate_bar_team", "generator_table", "hypot",
    "learn_episode", "learn_trial", "navigation_steps", "pairwise_sum", "run_bar_team", "run_navigation", "team_run",
    "train_run",
]
