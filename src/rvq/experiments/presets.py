"""The named agent configs, side by side: the class defaults, the paper's robot, the paper's bar, a gym task's.

Each is read from where its task keeps it (a task's config dataclass), so a preset is the
agent ``rvq train TASK`` trains, not a copy of it:

- ``defaults``: the agent config class's own (``RVQConfig()``), what ``make_agent(kind, obs_space,
  act_space)`` builds;
- ``navigation``: ``rvq train navigation``'s agent, the paper's robot (NavigationConfig);
- ``bar.master``, ``bar.slave``: ``rvq train bar``'s two robots (BarConfig);
- ``gym``: ``rvq train gym:``'s agent before the task's derivations (rvq.agents.from_env.EnvSetup);
  with an environment, the derived config ``make_agent(kind, env)`` builds.

``rvq config show presets [--agent KIND]`` prints them as a table.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rvq.agents import config_class
from rvq.agents.from_env import EnvSetup, config_for_env
from rvq.agents.gym_defaults import FIELDS
from rvq.config import toml_value
from rvq.errors import ConfigError
from rvq.experiments.bar import BarConfig
from rvq.experiments.navigation import NavigationConfig

PRESETS = ("defaults", "navigation", "bar.master", "bar.slave", "gym")
KINDS = ("rvq", "srv", "q")


def preset(name: str, kind: str = "rvq", env: Any = None, *, seed: int = 0) -> Any:
    """The agent config of preset ``name`` for agent ``kind``; ``env``: the ``gym`` preset derived for it."""
    if kind not in KINDS:
        raise ConfigError(f"unknown agent '{kind}' (known: {', '.join(KINDS)})")
    if env is not None and name != "gym":
        raise ConfigError(f"preset '{name}' is fixed; only 'gym' is derived from an environment: drop env")
    if name == "defaults":
        return config_class(kind)()
    if name == "navigation":
        return getattr(NavigationConfig(), kind)
    if name in ("bar.master", "bar.slave"):
        return getattr(BarConfig(), name.split(".")[1]).for_kind(kind)
    if name == "gym":
        return config_for_env(kind, env, seed=seed)[0] if env is not None else getattr(EnvSetup(), kind)
    raise ConfigError(f"unknown preset '{name}' (known: {', '.join(PRESETS)})")


def preset_lines(kind: str = "rvq") -> list[str]:
    """``rvq config show presets``: every key of ``kind``'s config, one column per preset."""
    configs = {name: preset(name, kind) for name in PRESETS}
    derived = {f for d in EnvSetup().derive for f in FIELDS[d]}
    rows = [("key", *PRESETS)]
    for f in dataclasses.fields(configs["defaults"]):
        cells = [toml_value(getattr(c, f.name)) for c in configs.values()]
        key = f.name if len(set(cells)) == 1 else f"{f.name} *"
        if f.name in derived:
            cells[-1] += " (derived)"
        rows.append((key, *cells))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    out = [f"{kind} agent presets (* marks a key on which they differ):"]
    out += ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in rows]
    setup = EnvSetup()
    out.append(f"gym also anneals alpha and epsilon to alpha_end = {setup.alpha_end:g} and epsilon_end = "
               f"{setup.epsilon_end:g} of these by the end of training (learn: of each call's total_timesteps)")
    out.append("(defaults: make_agent(kind, obs_space, act_space); navigation, bar.*: rvq train navigation / bar; "
               "gym: rvq train gym: and make_agent(kind, env), the derived keys set from the task; "
               "in Python: rvq.experiments.presets.preset(name, kind))")
    return out
