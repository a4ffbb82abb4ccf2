"""Seeds for runs: every random stream of a run descends from its base seed.

Run ``i`` of a base seed gets ``SeedSequence(base_seed, spawn_key=(i,))``; its children
seed the environment and the agent. The same run index gets the same streams whatever
the order, the process or the number of cores that runs it.
"""

from __future__ import annotations

import numpy as np


def run_seed_sequence(base_seed: int, run: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(base_seed, spawn_key=(run,))


def run_generator(base_seed: int, run: int) -> np.random.Generator:
    return np.random.default_rng(run_seed_sequence(base_seed, run))


def run_seeds(base_seed: int, run: int, n: int) -> list[int]:
    """``n`` independent 32-bit integer seeds for run ``run`` (for APIs that take ints, like env.reset)."""
    return [int(s.generate_state(1)[0]) for s in run_seed_sequence(base_seed, run).spawn(n)]


def evaluation_resets(eval_seed: int, mark: int, n: int) -> list[int]:
    """The ``env.reset`` seeds of the ``n`` evaluation episodes at checkpoint ``mark`` (an episode count or an
    environment step), from the run's evaluation seed and the mark alone.

    A checkpoint's score then depends on the agent and the mark, not on how many evaluations came
    before it: the last checkpoint of a run plays the same episodes whatever ``eval_every`` is.
    """
    return [int(s) for s in np.random.SeedSequence(eval_seed, spawn_key=(mark,)).generate_state(n)]
