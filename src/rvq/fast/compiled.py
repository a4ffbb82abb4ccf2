"""Every kernel of the compiled engine, in one namespace (what rvq.fast.kernels() returns).

``agent_state`` / ``agent_act`` / ``agent_update`` / ``agent_reset`` are the compiled agent
a user calls (rvq.agents), ``run_navigation`` the entry point of a navigation run,
``run_bar_team`` and ``evaluate_bar_team`` a bar run's; the smaller kernels are here for
tests and for engines of other tasks. Importing this module first registers the shared
rules (rvq.fast.rules) and drops any cached compiled code older than the sources
(rvq.fast.cache).
"""

from rvq.fast import rules  # noqa: I001  (first: compiles the shared rules' code before any kernel)
from rvq.fast import agent, bar, bar_run, bar_trial, episodes, fcmac, navigation, numerics, run
from rvq.fast.agent import agent_act, agent_reset, agent_state, agent_update
from rvq.fast.bar import bar_step, bar_world, transition
from rvq.fast.bar_run import BarPlan, BarRecord, evaluate_bar_team, run_bar_team, team_run
from rvq.fast.bar_trial import eval_trial, learn_trial
from rvq.fast.cache import drop_stale_caches
from rvq.fast.episodes import eval_episode, learn_episode
from rvq.fast.navigation import move, observe, step, world_of
from rvq.fast.numerics import hypot, pairwise_sum
from rvq.fast.run import RunRecord, run_navigation, train_run

for _module in (agent, bar, bar_run, bar_trial, episodes, navigation, run):
    rules.bind(_module)
drop_stale_caches([agent, bar, bar_run, bar_trial, episodes, fcmac, navigation, numerics, run])

__all__ = [
    "BarPlan", "BarRecord", "RunRecord", "agent_act", "agent_reset", "agent_state", "agent_update", "bar_step",
    "bar_world", "eval_episode", "eval_trial", "evaluate_bar_team", "hypot", "learn_episode", "learn_trial", "move",
    "observe", "pairwise_sum", "run_bar_team", "run_navigation", "step", "team_run", "train_run", "transition",
    "world_of",
]
