"""Choosing an engine: numba stays optional."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rvq import fast
from rvq.errors import ConfigError
from rvq.engine import runs as engines
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig

TINY = NavigationConfig(agent="q4", episodes=2, eval_every=1, eval_epsilon_episodes=1,
                        env=NavigationEnvConfig(max_episode_steps=5))


def test_importing_rvq_and_rvq_fast_does_not_import_numba():
    code = ("import sys, rvq, rvq.fast, rvq.engine.runs, rvq.engine.warmup, rvq.experiments.navigation, "
            "rvq.experiments.bar, rvq.experiments.transfer, rvq.report.plots; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_without_numba_auto_runs_the_reference_and_fast_is_an_error(monkeypatch):
    monkeypatch.setattr(fast, "available", lambda: False)
    ran = []
    monkeypatch.setattr(engines, "train_seed", lambda cfg, seed, agent_dir, agents="reference": ran.append(seed) or "reference run")
    assert engines.train_navigation_seed(TINY, 7, engine="auto") == "reference run"
    assert ran == [7]
    with pytest.raises(ConfigError, match=r"the fast engine needs numba: pip install -e '\.\[fast\]'"):
        engines.train_navigation_seed(TINY, 7, engine="fast")


def test_without_numba_the_bar_runs_on_the_reference_and_fast_is_an_error(monkeypatch):
    from rvq.engine import bar
    from rvq.experiments.bar import BarConfig

    monkeypatch.setattr(fast, "available", lambda: False)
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
    assert engines.resolve_engine("auto") == ("fast" if fast.available() else "reference")
