"""Every kernel of the compiled engine, in one namespace (what rvq.fast.kernels() returns).

``run_navigation`` is the entry point a navigation run uses, ``run_bar_team`` and
``evaluate_bar_team`` a bar run's; the smaller kernels are here
for tests and for engines of other tasks. Importing this module first drops any cached
compiled code older than the engine's sources (rvq.fast.cache).
"""

from rvq.fast import rules  # noqa: F401, I001  (first: registers the shared rules before any kernel compiles)
from rvq.fast import agent, bar_run, bar_trial, envs, episodes, fcmac, numerics, run, units
from rvq.fast.agent import (
    agent_params,
    agent_tables,
    behaviour_command,
    greedy_command,
    interpolated_value,
    learn_q,
    q_row,
    row_value,
    to_action,
    workspace,
)
from rvq.fast.bar_run import BarPlan, BarRecord, bar_plan, evaluate_bar_team, run_bar_team, team_run
from rvq.fast.bar_trial import eval_trial, learn_trial, robot
from rvq.fast.cache import drop_stale_caches
from rvq.fast.envs import (bar_joint_steps, bar_observe, bar_start, bar_team_step, navigation_move, navigation_observe,
                           navigation_step, navigation_steps, transition)
from rvq.fast.episodes import eval_episode, learn_episode, observations
from rvq.fast.fcmac import encode, fcmac_scratch, fcmac_tables
from rvq.fast.numerics import generator_table, hypot, pairwise_sum
from rvq.fast.run import RunRecord, run_navigation, train_run
from rvq.fast.units import explore_offset, learn_units, mean_offset

drop_stale_caches([agent, bar_run, bar_trial, envs, episodes, fcmac, numerics, run, units])

__all__ = [
    "BarPlan", "BarRecord", "RunRecord", "agent_params", "agent_tables", "bar_joint_steps", "bar_observe", "bar_plan",
    "bar_start", "bar_team_step", "behaviour_command", "encode", "eval_episode", "eval_trial", "evaluate_bar_team",
    "explore_offset", "fcmac_scratch", "fcmac_tables", "generator_table", "greedy_command", "hypot",
    "interpolated_value", "learn_episode", "learn_q", "learn_trial", "learn_units", "mean_offset", "navigation_move",
    "navigation_observe", "navigation_step", "navigation_steps", "observations", "pairwise_sum", "q_row", "robot",
    "row_value", "run_bar_team", "run_navigation", "team_run", "to_action", "train_run", "transition", "workspace",
]
