"""Writes bar_two_robot_trace.json: the two-robot bar environment over fixed actions, as recorded.

Run from a checkout whose bar environment is the reference (the one before robots could be more
than two), so that test_bar_team.py compares a later environment with it:

    PYTHONPATH=src python tests/envs/bar_two_robot_trace.py

Each case builds ``BarCarryEnv(**kwargs)``, resets with seed 7 and steps uniform actions in
[-1.2, 1.2] from ``numpy.random.default_rng(case index)``, resetting (without a seed) whenever an
episode ends. The file holds the actions, and every observation, reward, termination, truncation
and info, floats written by ``repr`` so they read back exactly.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rvq.envs.bar_carry import BarCarryEnv

CASES = [
    {"start_noise": 10.0, "heading_noise": 0.2, "max_cycles": 40},
    {"slave_observation": "relative", "bar_scale": 1.5, "max_cycles": 30},
    {"gate_y": [150.0, 350.0], "gate_width": [90.0, 130.0], "start_noise": 5.0, "max_cycles": 30},
    {"gate_y": [150.0, 350.0], "gate_frame": False, "heading_noise": 0.1, "max_cycles": 30},
]
STEPS = 120
SEED = 7
HERE = Path(__file__).with_suffix(".json")


def plain(value):
    """JSON's form of an observation, info or reward: lists for arrays and tuples, floats as floats."""
    if isinstance(value, dict):
        return {key: plain(v) for key, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.floating, float)):
        return float(value)
    return value


def record(kwargs: dict, index: int, env_class=BarCarryEnv) -> dict:
    env = env_class(**kwargs)
    agents = list(env.possible_agents)
    actions = np.random.default_rng(index).uniform(-1.2, 1.2, size=(STEPS, len(agents))).astype(np.float32)
    observations, infos = env.reset(seed=SEED)
    events = [{"reset": plain([observations, infos])}]
    for row in actions:
        if not env.agents:
            observations, infos = env.reset()
            events.append({"reset": plain([observations, infos])})
        step = env.step({a: np.array([v], np.float32) for a, v in zip(agents, row)})
        events.append({"step": plain(step)})
    return {"kwargs": kwargs, "actions": plain(actions), "events": events}


def main() -> None:
    cases = [record(kwargs, i) for i, kwargs in enumerate(CASES)]
    HERE.write_text(json.dumps({"seed": SEED, "cases": cases}, indent=None) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
