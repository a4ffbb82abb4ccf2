"""One job of a sweep: a configuration run with one seed, and how its seed and id are made.

Seeds: job ``i`` of every configuration gets the seed of ``SeedSequence(base_seed,
spawn_key=(i,))`` (the ``i``-th child of ``SeedSequence(base_seed).spawn``), reduced to a
32-bit integer. It depends on nothing but ``base_seed`` and the seed index, so

- every configuration sees the same seeds: configurations are compared on common random
  numbers, and a difference between them is not noise from different seeds;
- the backend, the order jobs run in, the number of seeds or configurations around it do
  not change a job's seed, so a sweep can be resumed or re-run anywhere with the same draws.

32 bits because job functions may hand the seed to libraries that only take 32-bit seeds
(``numpy.random.seed``, stable-baselines3); ``numpy.random.default_rng(seed)`` spreads it
over its full state again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

import numpy as np


def job_seed(base_seed: int, seed_index: int) -> int:
    """The integer seed of every job with this seed index (see the module docstring)."""
    sequence = np.random.SeedSequence(base_seed, spawn_key=(seed_index,))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def canonical_json(data: Any) -> str:
    """``data`` as JSON text that does not depend on the order of dictionary keys."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def job_id(experiment: str, params: dict[str, Any], base_seed: int, seed_index: int) -> str:
    """A stable 16-hex-digit name for one job, the same in every process and on every machine.

    ``base_seed`` is part of it so that jobs of sweeps that differ only in their base seed
    never share a name, e.g. when result folders are merged.
    """
    identity = {"experiment": experiment, "params": params, "base_seed": base_seed, "seed_index": seed_index}
    return hashlib.sha256(canonical_json(identity).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Job:
    id: str
    experiment: str
    params: dict[str, Any]
    seed_index: int
    seed: int
