"""The budgets of ``rvq reproduce`` (:class:`ReproduceConfig`, ``--quick``'s :data:`QUICK`) and the report's head
that states them: the title, a smoke run's banner, and the budgets as a table beside the full run's."""

from __future__ import annotations

import dataclasses
import platform
from dataclasses import dataclass

import numpy as np

from rvq import __version__
from rvq.report.verdicts import RULE
from rvq.stats import MIN_INTERVAL_SEEDS


@dataclass(frozen=True)
class ReproduceConfig:
    """Budgets of ``rvq reproduce``; ``--quick`` shrinks them to a smoke run of a couple of minutes."""

    funcmax_seeds: int = 100
    navigation_seeds: int = 20
    navigation_episodes: int = 1000
    fig5_episodes: int = 95
    """The paper's Fig. 5 shows paths 'after 95 times learning cycles'."""
    bar_seeds: int = 20
    bar_trials: int = 600
    bar_pretrain: int = 300
    bar_max_cycles: int = 1000
    bar_checkpoints: int = 12
    """Evaluations per run: every 50 trials, as ``rvq train bar`` does."""
    bar_eval_episodes: int = 10
    """Epsilon-policy trials per checkpoint."""
    literal_bar_seeds: int = 5
    literal_bar_trials: int = 200
    """The paper's simultaneous learning, without rvq's credit remedy (docs/reproduction.md: 5 x 200)."""
    transfer_trials: int = 100
    variant_seeds: int = 20
    """Seeds of each run of the Section V variants (rvq.experiments.variants), on the bar's and navigation's budgets.

    0 leaves them out, as --quick does: they run the compiled agent in a Python loop (the
    fast loops do not move gates or goals), whose first compile alone would double a
    fresh machine's demo, and about 30 s more when compiled."""
    scaling_robots: tuple[int, ...] = (2, 3, 4, 6)
    """Team sizes of the scaling section (rvq.experiments.team_scaling), each a chain of that many robots."""
    scaling_agents: tuple[str, ...] = ("rvq", "srv", "q")
    scaling_seeds: int = 5
    """Below the bar's 20: a chain steps the Python loop, far slower than the compiled trial of two
    (docs/reproduction.md, teams of N robots, gives this budget's table on 20 seeds)."""
    scaling_trials: int = 600
    """The bar's and ``rvq scaling``'s own budget: on ``rvq scaling``'s defaults three-robot rvq teams passed 0.60 of
    the time at 200 trials and 0.90 at 600 (docs/reproduction.md, teams of N robots)."""
    scaling_max_cycles: int = 400
    """A passing team of up to six takes under 90 steps; a failing one runs to this limit in every trial."""
    base_seed: int = 0
    baseline_seeds: int = 3
    baseline_steps: int = 10_000
    """Environment steps per seed of each SB3 baseline that ``--run-baselines`` trains."""
    baseline_eval_every: int = 1_000
    smoke: bool = False
    """A smoke run (``--quick``): the report and the terminal open with a banner that gives its budget
    and says that its verdicts are indicative, not findings."""


QUICK = ReproduceConfig(funcmax_seeds=100, navigation_seeds=6, navigation_episodes=300, fig5_episodes=95,
                        bar_seeds=2, bar_trials=40, bar_pretrain=100, bar_max_cycles=400, bar_checkpoints=2,
                        bar_eval_episodes=2, literal_bar_seeds=1, literal_bar_trials=4, transfer_trials=5,
                        variant_seeds=0, scaling_robots=(2, 3), scaling_agents=("rvq",), scaling_seeds=2,
                        scaling_trials=6, scaling_max_cycles=150, baseline_seeds=1, baseline_steps=2_000, baseline_eval_every=500, smoke=True)


def banner(rc: ReproduceConfig) -> str:
    """The smoke run's notice, on the page and the terminal's first line."""
    full = ReproduceConfig()
    return (f"smoke budget: {rc.navigation_seeds} seeds x {rc.navigation_episodes} episodes; verdicts are "
            f"indicative (the bar: {rc.bar_seeds} seeds x {rc.bar_trials} trials; without --quick, "
            f"{full.navigation_seeds} x {full.navigation_episodes} and {full.bar_seeds} x {full.bar_trials})")


def head(rc: ReproduceConfig) -> list:
    """The report's title, its banner on a smoke run, what it ran on and its budgets as a table."""
    full = dataclasses.asdict(ReproduceConfig())
    rows = [[f"`{name}`", value, full[name]] for name, value in dataclasses.asdict(rc).items() if name != "smoke"]
    blocks: list = [("h1", "rvq reproduces Hwang, Lo and Chen, Real-Valued Q-learning in Multi-agent Cooperation")]
    if rc.smoke:
        blocks.append(("banner", banner(rc)))
    return blocks + [
        ("p", f"rvq {__version__}, Python {platform.python_version()}, numpy {np.__version__}. Every number below "
              "was measured by this run; seeds are SeedSequence(base_seed, spawn_key=(i,)) for i = 0..seeds-1. "
              "Statistics over seeds: median / IQM [95% bootstrap CI of the IQM], the interval only from "
              f"{MIN_INTERVAL_SEEDS} seeds up; failed seeds are left out of step counts and counted in the success "
              f"rates. Each section judges the paper's claims in one table: {RULE}"),
        ("table", ["budget", "this run", "rvq reproduce (the full run)"], rows)]
