"""Choosing an engine: numba stays optional."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from rvq import compiled
from rvq.errors import ConfigError
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig
from rvq.runs import engines

NO_NUMBA = "the fast engine needs numba: pip install -e '.[fast]' from a checkout of rvq"
TINY = NavigationConfig(agent="q4", episodes=2, eval_every=1, eval_epsilon_episodes=1,
                        env=NavigationEnvConfig(max_episode_steps=5))


def test_importing_rvq_and_rvq_compiled_does_not_import_numba():
    code = ("import sys, rvq, rvq.compiled, rvq.runs.engines, rvq.runs.warmup, rvq.experiments.navigation, "
            "rvq.experiments.bar, rvq.experiments.transfer, rvq.report.plots; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_without_numba_auto_runs_the_reference_and_fast_is_an_error(monkeypatch):
    monkeypatch.setattr(compiled, "unavailable", lambda: NO_NUMBA)
    ran = []
    monkeypatch.setattr(engines, "train_seed", lambda cfg, seed, agent_dir, agents="reference": ran.append(seed) or "reference run")
    assert engines.train_navigation_seed(TINY, 7, engine="auto") == "reference run"
    assert ran == [7]
    with pytest.raises(ConfigError, match=r"the fast engine needs numba: pip install -e '\.\[fast\]'"):
        engines.train_navigation_seed(TINY, 7, engine="fast")


def test_without_numba_the_bar_runs_on_the_reference_and_fast_is_an_error(monkeypatch):
    from rvq.runs import bar
    from rvq.experiments.bar import BarConfig

    monkeypatch.setattr(compiled, "unavailable", lambda: NO_NUMBA)
    ran = []
    monkeypatch.setattr(bar, "train_seed", lambda cfg, agent_dir, seed, agents="reference": ran.append(seed) or "reference run")
    assert engines.train_bar_seed(BarConfig(), 7, engine="auto") == "reference run"
    assert ran == [7]
    with pytest.raises(ConfigError, match=r"the fast engine needs numba"):
        engines.train_bar_seed(BarConfig(), 7, engine="fast")


def test_an_unknown_engine_is_a_config_error():
    with pytest.raises(ConfigError, match="engine must be one of auto, reference, fast"):
        engines.train_navigation_seed(TINY, 0, engine="turbo")


def test_auto_is_fast_when_numba_is_there():
    assert engines.resolve_engine("auto") == ("fast" if compiled.available() else "reference")


def test_with_numbas_jit_off_agents_run_the_reference_and_fast_is_one_line():
    # NUMBA_DISABLE_JIT (numba's debugging switch) cannot run the kernels: they build numba
    # structures and call its intrinsics. The agent a user calls falls back; --engine fast says why.
    code = ("import gymnasium as gym, rvq\n"
            "from rvq.agents import make_agent\n"
            "env = gym.make('rvq/Navigation-v0')\n"
            "agent = make_agent('rvq', env.observation_space, env.action_space, seed=0)\n"
            "obs, _ = env.reset(seed=0)\n"
            "action = agent.act(obs)\n"
            "next_obs, reward, terminated, truncated, _ = env.step(action)\n"
            "agent.update(obs, action, reward, next_obs, terminated, truncated)\n"
            "print(agent.engine, env.action_space.contains(action))\n")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["reference", "True"]
    cli = subprocess.run([sys.executable, "-m", "rvq.cli.main", "compile"], capture_output=True, text=True, env=env,
                         timeout=120)
    assert cli.returncode == 2
    assert cli.stderr.strip().splitlines() == [
        "rvq: error: the fast engine needs numba's JIT, and NUMBA_DISABLE_JIT is set: use engine 'reference'"]


def test_on_a_numba_without_a_part_the_kernels_use_auto_runs_the_reference_and_fast_is_one_line():
    # a release that drops a private function the kernels import: the engine says so, it does not crash
    pytest.importorskip("numba")
    drop = ("import numba.np.random.random_methods as m; del m.buffered_bounded_lemire_uint32\n")
    code = drop + ("from rvq import compiled\n"
                   "print(compiled.resolve_engine('auto'))\n"
                   "print(compiled.unavailable())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    engine, reason = out.stdout.strip().splitlines()
    assert engine == "reference"
    assert reason.startswith("the fast engine does not build on numba ") and "buffered_bounded_lemire_uint32" in reason
    assert reason.endswith("use engine 'reference'")
    cli = subprocess.run([sys.executable, "-c", drop + "import sys; from rvq.cli.main import main; "
                          "sys.exit(main(['compile']))"], capture_output=True, text=True, timeout=120)
    assert cli.returncode == 2
    assert cli.stderr.strip().splitlines() == [f"rvq: error: {reason}"]


def test_an_import_error_of_rvqs_own_kernels_is_raised_not_taken_for_numbas():
    pytest.importorskip("numba")
    code = ("import sys; sys.modules['rvq.compiled.episodes'] = None\n"  # importing it now raises ImportError
            "from rvq import compiled\n"
            "compiled.unavailable()\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    assert "rvq.compiled.episodes" in out.stderr.strip().splitlines()[-1]
