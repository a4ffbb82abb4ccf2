"""``rvq config show TASK [--agent A]``: every configuration key of a task, its default and its meaning.

The keys are the config dataclass's fields (nested tables as ``a.b``), exactly what
``--set KEY=VALUE`` and a ``--config`` TOML file take; the meanings are the fields' own
docstrings, so this listing cannot drift from the code.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import typing

from rvq.errors import ConfigError

TASKS = ("navigation", "bar", "gym", "funcmax", "baseline:navigation", "baseline:bar", "presets")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("config", help="every configuration key of a task, with its default and meaning")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    s = actions.add_parser("show", help="print every key of TASK's config (what --set and --config take)")
    s.add_argument("task", help=f"{', '.join(TASKS)}; gym:ENV_ID shows that environment's id as the default; "
                                "presets lists the named agent configs side by side")
    s.add_argument("--agent", help="show this agent's (or baseline algorithm's) tables only, and it as the default")
    s.set_defaults(handler=show)


def config_class(task: str) -> type:
    if task == "navigation":
        from rvq.experiments.navigation import NavigationConfig

        return NavigationConfig
    if task == "bar":
        from rvq.experiments.bar import BarConfig

        return BarConfig
    if task == "gym" or task.startswith("gym:"):
        from rvq.experiments.gym_task import GymTaskConfig

        return GymTaskConfig
    if task == "funcmax":
        from rvq.experiments.funcmax import FuncMaxConfig

        return FuncMaxConfig
    if task in ("baseline:navigation", "baseline:bar"):
        from rvq.baselines.config import BarBaselineConfig, NavigationBaselineConfig

        return NavigationBaselineConfig if task == "baseline:navigation" else BarBaselineConfig
    raise ConfigError(f"unknown task '{task}' (known: {', '.join(TASKS)}, gym:ENV_ID)")


def lines(task: str, agent: str | None = None) -> list[str]:
    """What ``rvq config show`` prints: ``key = default  (type)`` and the key's docstring under it."""
    from rvq.config import describe, from_mapping, toml_value

    if task == "presets":
        from rvq.experiments.presets import preset_lines

        return preset_lines(agent or "rvq")
    cls = config_class(task)
    names = {f.name for f in dataclasses.fields(cls)}
    selector = "agent" if "agent" in names else "algo"
    data = {"env_id": task[len("gym:"):]} if task.startswith("gym:") else {}
    if agent is not None:
        if selector not in names:
            raise ConfigError(f"--agent does not apply to {task}")
        data[selector] = agent
    config = from_mapping(cls, data)
    chosen = getattr(config, selector, None)
    # the tables named after a kind (rvq, srv, q; sac, td3, ppo), at any depth: only the chosen one
    kinds = set(typing.get_args(typing.get_type_hints(cls).get(selector))) & _table_names(config)
    table = chosen.rstrip("0123456789") if isinstance(chosen, str) else None  # q4 / q8 configure table q

    def skip(key: str) -> bool:
        return agent is not None and key.rpartition(".")[2] in kinds - {table}

    out = []
    for doc in describe(config, skip=skip):
        if doc.kind == "table":
            out.append(f"[{doc.key}]")
        else:
            out.append(f"{doc.key} = {toml_value(doc.default)}  ({doc.kind})")
        if doc.doc:
            out.append(f"    {doc.doc}")
    out.append("(set a key with --set KEY=VALUE, or in a --config TOML file, a.b's b under [a])")
    return out


def _table_names(config) -> set[str]:
    names = set()
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            names |= {f.name} | _table_names(value)
    return names


def show(args: argparse.Namespace) -> int:
    sys.stdout.write("\n".join(lines(args.task, args.agent)) + "\n")
    return 0
