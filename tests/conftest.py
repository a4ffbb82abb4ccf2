"""Shared test helpers: an ``rvq baseline`` output folder written by hand, without torch, and a check
that no test leaves Ctrl-C ignored or blocked in the test process (:func:`ctrl_c_left_as_found`).

The default suite runs where Stable-Baselines3 is not installed, yet ``rvq plot`` and
``rvq reproduce --baselines`` must read baseline folders; this one has the files and keys
that ``rvq.baselines.sb3`` writes (tests/baselines checks those against a real run), with
numbers chosen so the expected figures are known by hand:

- 2 seeds, checkpoints at 1000, 2000 and 3000 training steps;
- greedy success: seed 0 from 2000 on, seed 1 at 3000 only, so both seeds first succeed
  together at 3000 (first and held), and the median first success is 2500;
- final greedy ratios 1.20 and 1.10 (median 1.15); seeds' wall clock 100 s and 140 s (240 s).
"""

import json
import math
import os
import signal

import pytest

from rvq.baselines.config import BarBaselineConfig, NavigationBaselineConfig
from rvq.config import dumps_toml, to_dict

# the suite compiles in its own processes, as engine fast does, and leaves no compiling process behind
# (tests/agents/test_background_compile.py turns the background compile on, its process stubbed)
os.environ.setdefault("RVQ_BACKGROUND_COMPILE", "0")

CHECKPOINTS = [1000, 2000, 3000]
SUCCESS = {0: [False, True, True], 1: [False, False, True]}
GREEDY_STEPS = {0: [None, 50.0, 45.0], 1: [None, None, 41.0]}
RATIOS = {0: [None, 1.30, 1.20], 1: [None, None, 1.10]}
CLOCK = {0: 100.0, 1: 140.0}
EPISODE_STEPS = 300  # 10 training episodes per seed, 3000 steps


def _spread(values):
    finite = sorted(v for v in values if v is not None)
    if not finite:
        return {"median": None, "q25": None, "q75": None, "n": 0}
    lo, hi = finite[0], finite[-1]
    mid = (lo + hi) / 2
    # two values: numpy's percentiles (definition 7) are the quarter points between them
    return {"median": mid, "q25": lo + (hi - lo) / 4, "q75": lo + 3 * (hi - lo) / 4, "n": len(finite)}


def write_fake_baseline(folder, task="navigation", algo="sac", env=None):
    """Write a baseline folder for ``task`` (navigation or bar); ``env`` overrides its env settings."""
    cls = NavigationBaselineConfig if task == "navigation" else BarBaselineConfig
    cfg = cls(algo=algo, seeds=2, steps=3000, eval_every=1000)
    data = to_dict(cfg)
    data["env"] = {**data["env"], **(env or {})}
    ratio = "greedy_path_ratio" if task == "navigation" else "greedy_step_ratio"
    folder.mkdir(parents=True)
    (folder / "config.toml").write_text(dumps_toml(data))
    (folder / "agents").mkdir()
    columns = ["seed", "episode", "env_steps", "wall_clock_s", "greedy_success", "greedy_steps", ratio,
               "epsilon_success", "epsilon_steps"]
    lines = [",".join(columns)]
    for seed in (0, 1):
        for i, steps in enumerate(CHECKPOINTS):
            cell = lambda v: "" if v is None else repr(v)  # noqa: E731
            lines.append(",".join(str(v) for v in [
                seed, steps // EPISODE_STEPS, steps, CLOCK[seed] * (i + 1) / 3, float(SUCCESS[seed][i]),
                cell(GREEDY_STEPS[seed][i]), cell(RATIOS[seed][i]), 0.5, 100.0]))
    (folder / "checkpoints.csv").write_text("\n".join(lines) + "\n")
    extra = ["path_length", "bumps"] if task == "navigation" else ["violations"]
    lines = [",".join(["seed", "episode", "steps", "return", "success", *extra])]
    for seed in (0, 1):
        for episode in range(1, 11):
            lines.append(",".join(str(v) for v in [seed, episode, EPISODE_STEPS, -5.0, 0,
                                                   *([3000.0, 2] if task == "navigation" else [3])]))
    (folder / "episodes.csv").write_text("\n".join(lines) + "\n")
    checkpoints = []
    for i, steps in enumerate(CHECKPOINTS):
        checkpoints.append({
            "episode": steps / EPISODE_STEPS,
            "greedy_success": sum(SUCCESS[s][i] for s in (0, 1)) / 2,
            "epsilon_success": 0.5,
            "greedy_steps": _spread([GREEDY_STEPS[s][i] for s in (0, 1)]),
            ratio: _spread([RATIOS[s][i] for s in (0, 1)]),
            "epsilon_steps": _spread([100.0, 100.0]),
            "env_steps": steps,
            "wall_clock_s": (CLOCK[0] + CLOCK[1]) / 2 * (i + 1) / 3,
        })
    summary = {
        "experiment": task, "rvq_version": "0.1.0", "agent": algo, "seeds": 2, "episodes": 10, "base_seed": 0,
        "optimal_path_length": 773.85 if task == "navigation" else None, "optimal_steps": 39 if task == "navigation" else 33,
        "first_success_median": None, "first_success": [None, None], "never_succeeded": 2,
        "training_steps_total_median": 3000.0, "final": checkpoints[-1],
        "final_per_seed": {"env_steps": [3000, 3000], "greedy_success": [1.0, 1.0],
                           "greedy_steps": [45.0, 41.0], ratio: [1.20, 1.10]},
        "checkpoints": checkpoints, "algo": algo, "label": f"{algo.upper()} (SB3)", "steps": 3000,
        "eval_every_steps": 1000, "episodes_completed": [10, 10],
        "env_steps_to_greedy_success_095": 3000.0, "env_steps_to_greedy_success_095_held": 3000.0,
        "env_steps_to_first_greedy_success": {"median": 2500.0, "per_seed": [2000.0, 3000.0]},
        f"final_{ratio.removeprefix('greedy_')}": 1.15,
        "wall_clock_s": CLOCK[0] + CLOCK[1], "wall_clock_s_per_seed": [CLOCK[0], CLOCK[1]],
        "versions": {"stable_baselines3": "fake", "torch": "fake"}, "determinism": "written by hand",
    }
    if task == "bar":
        summary["episode_unit"] = "trial"
    assert not any(isinstance(v, float) and math.isnan(v) for v in summary.values())
    (folder / "summary.json").write_text(json.dumps(summary, indent=2))
    return folder


@pytest.fixture
def fake_baseline():
    return write_fake_baseline


def ctrl_c_state():
    """SIGINT's handler in this process, and whether this thread blocks it."""
    return signal.getsignal(signal.SIGINT), signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set())


CTRL_C_AT_START = ctrl_c_state()
"""As the test process began: a shell's background job starts with SIGINT ignored, and that is not a test's doing."""


@pytest.fixture(autouse=True)
def ctrl_c_left_as_found():
    """Fails a test that leaves SIGINT ignored, handled otherwise or blocked in this process: every process
    a later test starts inherits an ignored or blocked SIGINT across exec, and is deaf to Ctrl-C."""
    yield
    left = ctrl_c_state()
    if left == CTRL_C_AT_START:
        return
    handler, blocked = CTRL_C_AT_START
    signal.signal(signal.SIGINT, handler)  # so that the tests after it start as the first one did
    signal.pthread_sigmask(signal.SIG_BLOCK if blocked else signal.SIG_UNBLOCK, {signal.SIGINT})
    pytest.fail(f"the test left SIGINT's handler {left[0]!r} (blocked: {left[1]}); it began as {handler!r} "
                f"(blocked: {blocked})")
