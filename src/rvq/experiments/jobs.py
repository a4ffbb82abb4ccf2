"""Experiments as sweep jobs: ``job(experiment, params, seed) -> metrics`` for ``rvq sweep``.

A sweep's parameters are the experiment config's keys, dotted for nested tables
(``rvq.srrv_alpha``, ``env.step_length``). Each job is one seed: the experiment runs with
``seeds = 1`` and the job's seed as its base seed, so every job is independent.
"""

from __future__ import annotations

from typing import Any

from rvq.config import from_mapping, merge
from rvq.errors import ConfigError
from rvq.experiments import bar, funcmax, navigation

EXPERIMENTS = ("funcmax", "navigation", "bar")


def nested(params: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in params.items():
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"parameter '{key}' conflicts with another parameter")
        node[leaf] = value
    return out


def _config(experiment: str, params: dict[str, Any], seed: int):
    if experiment == "funcmax":
        cls = funcmax.FuncMaxConfig
    elif experiment == "navigation":
        cls = navigation.NavigationConfig
    elif experiment == "bar":
        cls = bar.BarConfig
    else:
        raise ConfigError(f"unknown experiment '{experiment}' (known: {', '.join(EXPERIMENTS)})")
    data = nested(params)
    for reserved in ("seeds", "base_seed"):
        if reserved in data:
            raise ConfigError(f"'{reserved}' is set by the sweep itself (its seeds and base_seed), not a parameter")
    return from_mapping(cls, merge(data, {"seeds": 1, "base_seed": seed}))


def validate(experiment: str, params: dict[str, Any]) -> None:
    """Raise ConfigError when ``params`` do not make a valid config of ``experiment``."""
    _config(experiment, params, 0)


def _final_metrics(summary: dict) -> dict[str, Any]:
    final = summary["final"]
    out = {k: v for k, v in final.items() if not isinstance(v, dict)}
    out.update({k: v["median"] for k, v in final.items() if isinstance(v, dict)})
    out["first_success"] = summary["first_success_median"]
    return out


def run_job(experiment: str, params: dict[str, Any], seed: int) -> dict[str, Any]:
    cfg = _config(experiment, params, seed)
    if experiment == "funcmax":
        res = funcmax.run(cfg)
        return {"success": res.summary()["success_rate"], "final_error": res.summary()["final_error_median"]}
    if experiment == "navigation":
        return _final_metrics(navigation.run(cfg, workers=1, progress=False))
    return _final_metrics(bar.run(cfg, workers=1, progress=False))


def funcmax_job(params: dict[str, Any], seed: int) -> dict[str, Any]:
    return run_job("funcmax", params, seed)


def navigation_job(params: dict[str, Any], seed: int) -> dict[str, Any]:
    return run_job("navigation", params, seed)


def bar_job(params: dict[str, Any], seed: int) -> dict[str, Any]:
    return run_job("bar", params, seed)


JOB_FUNCTIONS = {"funcmax": funcmax_job, "navigation": navigation_job, "bar": bar_job}
