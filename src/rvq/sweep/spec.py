"""What a sweep runs: configurations (a grid and / or an explicit list laid over fixed base
parameters), each with the same number of seeds.

A sweep file::

    experiment = "navigation"
    seeds = 10            # seed indices 0..9 for every configuration
    base_seed = 0         # optional

    [base]                # fixed parameters of every configuration
    episodes = 200

    [grid]                # cartesian product of the values
    alpha = [0.1, 0.3]
    gamma = [0.9, 0.99]

    [[list]]              # explicit configurations, laid over [base]
    alpha = 0.5
    gamma = 0.5

Which parameters an experiment takes is not known here: the caller passes ``validate``,
which raises :class:`ConfigError` for an unknown experiment or parameter.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rvq.config import load_toml
from rvq.errors import ConfigError
from rvq.sweep.jobs import Job, canonical_json, job_id, job_seed

Validator = Callable[[str, dict[str, Any]], None]

MAX_SWEEP_JOBS = 100_000
"""The most jobs (configurations x seeds) a sweep may list: each job is a file in the sweep's folder and a
line of its progress, so a mistyped seeds or grid is refused before the first job is listed."""

_FILE_KEYS = ("experiment", "seeds", "base_seed", "base", "grid", "list")


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _plain(value: Any, where: str) -> Any:
    # Parameters travel as JSON (job files, sweep.json, job ids); turning them into JSON
    # data once here means the job function sees exactly what the files record.
    try:
        return json.loads(json.dumps(value))
    except (TypeError, ValueError):
        raise ConfigError(f"{where} must be plain data (numbers, strings, booleans, lists, tables), got {value!r}") from None


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where} must be a table, got {value!r}")
    return {str(k): _plain(v, f"{where}.{k}") for k, v in value.items()}


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A validated sweep: ``configurations`` x ``seeds`` jobs of ``experiment``.

    ``configs`` are the explicit ``[[list]]`` entries. ``configurations`` (derived) holds every
    configuration fully resolved: the grid's product first, then the list, each over ``base``.
    """

    experiment: str
    seeds: int
    """Seeds per configuration; configurations x seeds is at most MAX_SWEEP_JOBS."""
    validate: Validator = field(repr=False, compare=False)
    base_seed: int = 0
    base: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    configs: Sequence[Mapping[str, Any]] = ()
    configurations: tuple[dict[str, Any], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.experiment, str) or not self.experiment:
            raise ConfigError(f"experiment must be a non-empty name, got {self.experiment!r}")
        if not _is_int(self.seeds) or self.seeds < 1:
            raise ConfigError(f"seeds must be a positive integer (the number of seeds), got {self.seeds!r}")
        if not _is_int(self.base_seed) or self.base_seed < 0:
            raise ConfigError(f"base_seed must be a non-negative integer, got {self.base_seed!r}")
        base = _table(self.base, "base")
        grid = self._checked_grid(base)
        if isinstance(self.configs, (str, Mapping)) or not isinstance(self.configs, Sequence):
            raise ConfigError(f"list must be a list of tables ([[list]] entries), got {self.configs!r}")
        configs = tuple(_table(entry, f"list[{i}]") for i, entry in enumerate(self.configs))
        if not grid and not configs:
            raise ConfigError("the sweep has no configurations: give a [grid] table or [[list]] entries")
        count = (math.prod(len(v) for v in grid.values()) if grid else 0) + len(configs)
        if count * self.seeds > MAX_SWEEP_JOBS:
            raise ConfigError(f"the sweep lists {count} configurations x {self.seeds} seeds = {count * self.seeds} jobs, "
                              f"more than {MAX_SWEEP_JOBS} (MAX_SWEEP_JOBS): set fewer seeds or grid values, "
                              "or split it into several sweeps")
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "grid", grid)
        object.__setattr__(self, "configs", configs)
        object.__setattr__(self, "configurations", self._resolve())
        for params in self.configurations:
            self.validate(self.experiment, dict(params))

    def _checked_grid(self, base: dict[str, Any]) -> dict[str, list[Any]]:
        if not isinstance(self.grid, Mapping):
            raise ConfigError(f"grid must be a table of parameter = [values], got {self.grid!r}")
        grid = {}
        for name, values in self.grid.items():
            if isinstance(values, (str, Mapping)) or not isinstance(values, Sequence):
                raise ConfigError(f"grid.{name} must be a list of values, got {values!r}")
            if not values:
                raise ConfigError(f"grid.{name} is an empty list: give at least one value")
            if name in base:
                raise ConfigError(f"'{name}' is set in both [base] and [grid]: keep one")
            grid[str(name)] = [_plain(v, f"grid.{name}") for v in values]
        return grid

    def _resolve(self) -> tuple[dict[str, Any], ...]:
        names = list(self.grid)
        product = [dict(zip(names, values)) for values in itertools.product(*self.grid.values())] if names else []
        resolved, seen = [], set()
        for overrides in product + list(self.configs):
            params = {**self.base, **overrides}
            key = canonical_json(params)
            if key in seen:
                raise ConfigError(f"configuration {key} appears twice in the sweep")
            seen.add(key)
            resolved.append(params)
        return tuple(resolved)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, validate: Validator) -> SweepSpec:
        """A spec from the tables of a sweep file (see the module docstring)."""
        unknown = [k for k in data if k not in _FILE_KEYS]
        if unknown:
            raise ConfigError(f"unknown sweep key '{unknown[0]}' (known keys: {', '.join(_FILE_KEYS)})")
        for required in ("experiment", "seeds"):
            if required not in data:
                raise ConfigError(f"the sweep needs '{required}'")
        return cls(
            experiment=data["experiment"],
            seeds=data["seeds"],
            base_seed=data.get("base_seed", 0),
            base=data.get("base", {}),
            grid=data.get("grid", {}),
            configs=data.get("list", ()),
            validate=validate,
        )

    @classmethod
    def from_toml(cls, path: str | Path, *, validate: Validator) -> SweepSpec:
        """A spec read from a sweep file; any problem is a one-line ConfigError naming the file."""
        data = load_toml(path, "sweep file")
        try:
            return cls.from_mapping(data, validate=validate)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None

    def jobs(self) -> list[Job]:
        """Every configuration with every seed index, seed index by seed index.

        Going through seed 0 of every configuration before seed 1 means a sweep stopped
        half-way already covers all configurations.
        """
        return [
            Job(
                id=job_id(self.experiment, params, self.base_seed, index),
                experiment=self.experiment,
                params=params,
                seed_index=index,
                seed=job_seed(self.base_seed, index),
            )
            for index in range(self.seeds)
            for params in self.configurations
        ]

    def to_dict(self) -> dict[str, Any]:
        """The spec as resolved, as written to ``sweep.json``."""
        return {
            "experiment": self.experiment,
            "seeds": self.seeds,
            "base_seed": self.base_seed,
            "base": dict(self.base),
            "grid": dict(self.grid),
            "list": [dict(c) for c in self.configs],
            "configurations": [dict(c) for c in self.configurations],
        }
