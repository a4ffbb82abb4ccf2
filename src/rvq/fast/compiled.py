"""Every kernel of the compiled engine, in one namespace (what rvq.fast.kernels() returns).

``run_navigation`` is the entry point a navigation run uses, ``run_bar_team`` and
``evaluate_bar_team`` a bar run's; the smaller kernels are here
for tests and for engines of other tasks. Importing this module first drops any cached
compiled code older than the engine's sources (rvq.fast.cache).
"""

from rvq.fast import rules  # noqa: F401, I001  (first: registers the shared rules before any kernel compiles)
from rvq.fast import agent, bar, bar_run, bar_trial, episodes, fcmac, navigation, numerics, run, units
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
from rvq.fast.bar import bar_step, bar_world, transition
from rvq.fast.bar_run import BarPlan, BarRecord, bar_plan, evaluate_bar_team, run_bar_team, team_run
from rvq.fast.bar_trial import eval_trial, learn_trial, robot
from rvq.fast.cache import drop_stale_caches
from rvq.fast.episodes import eval_episode, learn_episode, observations
from rvq.fast.fcmac import encode, fcmac_scratch, fcmac_tables
from rvq.fast.navigation import move, observe, step, world_of
from rvq.fast.numerics import hypot, pairwise_sum
from rvq.fast.run import RunRecord, run_navigation, train_run
from rvq.fast.units import explore_offset, learn_units, mean_offset

drop_stale_caches([agent, bar, bar_run, bar_trial, episodes, fcmac, navigation, numerics, run, units])

__all__ = [
    "BarPlan", "BarRecord", "RunRecord", "agent_params", "agent_tables", "bar_plan", "bar_step",
    "bar_world", "behaviour_command", "encode", "eval_episode", "eval_trial", "evaluate_bar_team", "explore_offset",
    "fcmac_scratch", "fcmac_tables", "greedy_command", "hypot", "interpolated_value", "learn_episode",
    "learn_q", "learn_trial", "learn_units", "mean_offset", "move", "observations", "observe", "pairwise_sum", "q_row",
    "robot", "row_value", "run_bar_team", "run_navigation", "step", "team_run", "to_action",
    "train_run", "transition", "workspace", "world_of",
]
