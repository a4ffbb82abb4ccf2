"""Every kernel of the compiled engine, in one namespace (what rvq.compiled.kernels() returns).

``new_state``, ``entries`` and ``batch_entries`` give the compiled agent a user calls
(rvq.agents), ``train_run`` runs a navigation run, ``team`` a bar team's trials and
evaluations (both called by rvq.runs.fast_runs), ``navigation_steps`` and ``bar_joint_steps``
step the native vector environments (rvq.vector); the smaller kernels are here for tests
and benchmarks. Importing this module first compiles the shared rules'
code (rvq.compiled.rules); the kernels cache their machine code in the directory of their
sources' fingerprint (rvq.compiled.cache).
"""

from rvq.compiled import rules  # noqa: I001  (first: compiles the shared rules' code before any kernel)
from rvq.compiled import agent, bar_trial, envs, episodes, numerics
from rvq.compiled.agent import (agent_act, agent_act_batch, agent_reset, agent_reset_batch, agent_state,  # noqa: F401
                            agent_update, agent_update_batch, batch_entries, entries, new_state)
from rvq.compiled.bar_trial import eval_trial, learn_trial, team, team_state  # noqa: F401
from rvq.compiled.envs import bar_joint_steps, entry, navigation_steps  # noqa: F401
from rvq.compiled.episodes import train_run  # noqa: F401
from rvq.compiled.numerics import generator_table, hypot  # noqa: F401

for _module in (agent, bar_trial, envs, episodes):
    rules.bind(_module)
