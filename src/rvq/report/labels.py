"""Names of runs for legends and tables: the one given (``--label``), else what sets a run apart.

Runs of different agent kinds are told apart by the kind; two runs of the same kind by the
configuration values in which they differ (``rvq, rvq.q_features=cell``); an agent's table
of another kind (``srv.*`` for an rvq run) is left out, since it does not act. Folders with
no readable ``config.toml`` (older baselines) fall back to their agent or algorithm, then to
the folder name.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rvq.config import load_toml
from rvq.errors import ConfigError

NOT_SET = "-"
MAX_LABEL_CHARS = 80
"""The longest run label: it names a legend entry and a table row."""


def label_problem(label: str) -> str | None:
    """Why ``label`` cannot name a run (a table's cell, a legend, a terminal line), or None."""
    if not label.strip():
        return "it is empty"
    if len(label) > MAX_LABEL_CHARS:
        return f"it has {len(label)} characters, more than {MAX_LABEL_CHARS} (MAX_LABEL_CHARS)"
    bad = next((c for c in label if c == "|" or unicodedata.category(c).startswith("C")), None)
    if bad is not None:
        return f"it holds {bad!r}, which would break summary.md's table or reach the terminal as a control code"
    return None


def check_label(label: str, flag: str = "--label") -> None:
    problem = label_problem(label)
    if problem:
        raise ConfigError(f"{flag} {label[:MAX_LABEL_CHARS]!r} cannot name a run: {problem}; give a short plain name")


def _flat(data: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat(value, name + "."))
        else:
            out[name] = value
    return out


def _config(folder: Path) -> dict[str, Any]:
    path = folder / "config.toml"
    try:
        return _flat(load_toml(path))
    except ConfigError:  # no readable config: the label is derived from the summary alone
        return {}


def _kind(agent: str) -> str:
    # q4 / q8 act through the q table
    return agent.rstrip("0123456789")


def _acts(key: str, agent: str, tables: set[str]) -> bool:
    head = key.split(".")[0]
    return head not in tables or head == _kind(agent)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def derive_labels(summaries: Sequence[dict], configs: Sequence[dict[str, Any]], names: Sequence[str]) -> list[str]:
    """A label per run: ``summary["label"]`` when given, else its agent and what sets it apart.

    Runs of one agent kind are told apart by the config values in which they differ; runs of
    different kinds already are by the kind. ``configs`` are flattened (dotted keys);
    ``names`` (the folders' names) break remaining ties.
    """
    agents = [str(s.get("agent") or s.get("algo") or "?") for s in summaries]
    tables = {_kind(a) for a in agents} | {"q", "srv", "rvq"}
    labels = []
    for summary, config, agent in zip(summaries, configs, agents):
        if summary.get("label"):
            labels.append(str(summary["label"]))
            continue
        kin = [c for c, a in zip(configs, agents) if a == agent]
        keys = sorted({k for c in kin for k in c} - {"agent", "algo"})
        differing = [k for k in keys if len({_value(c.get(k, NOT_SET)) for c in kin}) > 1 and _acts(k, agent, tables)]
        labels.append(", ".join([agent, *(f"{k}={_value(config.get(k, NOT_SET))}" for k in differing)]))
    return [f"{label} ({name})" if labels.count(label) > 1 else label for label, name in zip(labels, names)]


def run_labels(folders: Sequence[Path], summaries: Sequence[dict], given: Sequence[str] | None = None) -> list[str]:
    """The labels of output folders drawn together; ``given`` (``--label``, one per folder) wins."""
    if given:
        if len(given) != len(folders):
            raise ConfigError(f"--label: give one per folder ({len(folders)}), got {len(given)}")
        for label in given:
            check_label(label)
        summaries = [{**s, "label": g} for s, g in zip(summaries, given)]
    return derive_labels(summaries, [_config(f) for f in folders], [f.name for f in folders])
