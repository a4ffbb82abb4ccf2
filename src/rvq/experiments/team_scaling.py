"""How far the bar's team scales: greedy success and steps against the number of robots.

Each cell is an ordinary ``rvq train bar`` run (``env.n_robots = N``, the chain of
rvq.envs.bar_chain) of one agent kind under one learning scheme (rvq.experiments.bar.BarConfig.scheme),
with the bar's defaults and the same budget for every N. The table reports, per cell, the share
of seeds whose greedy policy (plain, then with the evaluation-time unstick aid) takes the whole
team through the gate, its 95% Wilson interval, and the greedy steps against the master's
geometric minimum; :data:`TARGETS` are the success rates a team of that size is held to.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from rvq.config import check_budget, check_non_negative, check_seed, from_mapping, load_toml
from rvq.errors import ConfigError, RvqError
from rvq.experiments import bar
from rvq.files import finite_json
from rvq.stats import MIN_INTERVAL_SEEDS
from rvq.stats.proportions import wilson_interval

TARGETS = {3: (0.90, 1.5), 4: (0.80, None)}
"""N -> (the greedy success rate a scheme should reach, the step ratio it should stay under, if any)."""


@dataclass(frozen=True)
class ScalingConfig:
    """``rvq scaling``: the team sizes, agent kinds and schemes to cross, and one budget for all (the command's
    defaults, rvq.cli.scaling, repeat these; a test keeps them equal)."""

    robots: tuple[int, ...] = (2, 3, 4, 6)
    """Team sizes: each a chain of that many robots (2 is the paper's bar)."""
    agents: tuple[Literal["rvq", "srv", "q"], ...] = ("rvq", "srv", "q")
    """Agent kinds, each for every robot of the team (rvq.experiments.bar.BarConfig.agent)."""
    schemes: tuple[Literal["master-slave", "team-reward", "neighbours"], ...] = ("master-slave",)
    """Learning schemes (rvq.experiments.bar.BarConfig.scheme)."""
    seeds: int = 20
    """Independent teams per cell (run i seeded from SeedSequence(base_seed, spawn_key=(i,)))."""
    trials: int = 600
    """Training trials per seed, the same for every N."""
    pretrain_master: int = 0
    """Trials of the master alone first (the paper's schedule: the master, then the team)."""
    eval_every: int = 100
    """Trials between checkpoints; the table reads the last one."""
    eval_epsilon_episodes: int = 10
    """Epsilon-policy trials at each checkpoint."""
    base_seed: int = 0
    """The seed every cell's runs descend from."""
    max_cycles: int = 400
    """Truncation of a trial (env.max_cycles): a passing team of up to six takes under 90 steps (six robots' minimum
    is 73), and a failing one runs to the limit in every trial, so a longer one costs time and teaches nothing."""
    follower_reward: Literal["link", "aligned", "aligned-to-wall", "close"] = "link"
    """What a chain's followers are paid for (env.follower_reward), for every N >= 3; two robots keep the paper's."""
    freeze_master: bool = False
    """Whether the master stops learning after its pretraining (rvq.experiments.bar.BarConfig.freeze_master)."""
    far_side: Literal["layout", "chain"] = "chain"
    """``chain``: a chain's far side lengthened so that it fits there straight (env.far_side), the default, since on
    the paper's field a straight chain of three fits past the wall with its master in the goal only closed up to its
    shortest links, and one of four not at all; ``layout``: the paper's field for every N. Two robots keep the
    paper's field either way."""

    def __post_init__(self) -> None:
        for name in ("robots", "agents", "schemes"):
            if not getattr(self, name):
                raise ConfigError(f"{name} must name at least one, got an empty list")
        for n in self.robots:
            if isinstance(n, bool) or not isinstance(n, int) or n < 2:
                raise ConfigError(f"robots must be integers of at least 2, got {n!r}")
        for name in ("seeds", "trials", "eval_every", "eval_epsilon_episodes", "max_cycles"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        check_non_negative("pretrain_master", self.pretrain_master)
        if self.freeze_master and not self.pretrain_master:  # it would never learn at all
            raise ConfigError("freeze_master fixes the master after its pretraining: give pretrain_master > 0 too")
        check_seed("base_seed", self.base_seed)
        check_budget(self.seeds, self.trials)
        for n in self.robots:  # a bad cell fails before the first one trains
            for agent in self.agents:
                for scheme in self.schemes:
                    self.bar_config(n, agent, scheme).env.make()

    def bar_config(self, n: int, agent: str, scheme: str) -> bar.BarConfig:
        """The cell's ``rvq train bar`` configuration."""
        return from_mapping(bar.BarConfig, {
            "agent": agent, "scheme": scheme, "seeds": self.seeds, "trials": self.trials,
            "pretrain_master": self.pretrain_master,
            "eval_every": self.eval_every, "eval_epsilon_episodes": self.eval_epsilon_episodes,
            "base_seed": self.base_seed, "freeze_master": self.freeze_master,
            "env": {"n_robots": n, "max_cycles": self.max_cycles,
                    "follower_reward": self.follower_reward if n >= 3 else "link",
                    "far_side": self.far_side if n >= 3 else "layout"}})


def cell_name(n: int, agent: str, scheme: str) -> str:
    return f"n{n}-{scheme}-{agent}"


def run(cfg: ScalingConfig, out: Path, *, workers: int = 1, engine: str = "auto", progress: bool = False,
        overwrite: bool = False) -> list[dict]:
    """Train every cell into ``out/CELL`` (an rvq train bar folder each), then write ``scaling.json`` and
    ``scaling.md``; returns the table's rows. A cell already complete in ``out`` with the same configuration
    is read, not retrained, unless ``overwrite``, so a long sweep resumes where it stopped."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in cfg.robots:
        for scheme in cfg.schemes:
            for agent in cfg.agents:
                folder, cell = out / cell_name(n, agent, scheme), cfg.bar_config(n, agent, scheme)
                if not overwrite and trained(folder, cell):
                    summary = json.loads((folder / "summary.json").read_text())
                else:  # a cell of another budget is this sweep's own folder: it is replaced
                    summary = bar.run(cell, folder, workers=workers, engine=engine, progress=progress,
                                      overwrite=True)
                row = cell_row(n, agent, scheme, summary)
                row["follower_reward"], row["freeze_master"] = cell.env.follower_reward, cell.freeze_master
                row["far_side"] = cell.env.far_side
                rows.append(row)
    (out / "scaling.json").write_text(json.dumps(finite_json(rows), indent=2, allow_nan=False) + "\n")
    (out / "scaling.md").write_text("\n".join(table(rows)) + "\n")
    return rows


def trained(folder: Path, cell: bar.BarConfig) -> bool:
    """Whether ``folder`` holds a complete run of exactly ``cell``."""
    try:
        return (folder / "summary.json").is_file() and from_mapping(bar.BarConfig, load_toml(folder / "config.toml")) == cell
    except RvqError:  # an unreadable config.toml is no run of this cell
        return False


def cell_row(n: int, agent: str, scheme: str, summary: dict) -> dict:
    """One cell's figures from its run's summary: success rates with their intervals, steps and ratios."""
    per, seeds = summary["final_per_seed"], summary["seeds"]
    row = {"n_robots": n, "agent": agent, "scheme": scheme, "seeds": seeds, "trials": summary["episodes"],
           "optimal_steps": summary["optimal_steps"], "pretrain_master": summary.get("pretrain_master", 0)}
    for key in ("greedy", "greedy_aided"):
        wins = int(round(sum(per[f"{key}_success"])))
        row[f"{key}_success"] = wins / seeds
        row[f"{key}_ci"] = list(wilson_interval(wins, seeds))
    steps = [s for s in per["greedy_steps"] if s is not None and math.isfinite(s)]
    ratios = [r for r in per["greedy_step_ratio"] if r is not None and math.isfinite(r)]
    row["greedy_steps_median"] = _median(steps)
    row["greedy_step_ratio_median"] = _median(ratios)
    row["verdict"] = verdict(n, row)
    return row


def verdict(n: int, row: dict) -> str:
    """Against :data:`TARGETS`: ``met`` when the seeds' greedy success rate reaches the target (and the
    median step ratio stays under its bound), ``missed`` when the rate's 95% interval lies below the
    target or the team is too slow, else ``short`` (below, yet within the interval); ``no target``
    for the sizes without one. Twenty seeds cannot put a Wilson interval's low end above 0.84, so
    the target is read off the rate, with the interval beside it."""
    if n not in TARGETS:
        return "no target"
    rate, ratio = TARGETS[n]
    too_slow = ratio is not None and row["greedy_success"] > 0 and (row["greedy_step_ratio_median"] or math.inf) > ratio
    if row["greedy_ci"][1] < rate or too_slow:
        return "missed"
    return "met" if row["greedy_success"] >= rate else "short"


def _median(values: list[float]) -> float | None:
    if not values:
        return None
    values = sorted(values)
    mid = len(values) // 2
    return values[mid] if len(values) % 2 else 0.5 * (values[mid - 1] + values[mid])


HEADER = ["N", "scheme", "agent", "seeds", "greedy success [95% CI]", "aided success [95% CI]",
          "greedy steps (median)", "x minimum (median)", "target", "verdict"]


def table_rows(rows: list[dict]) -> list[list[str]]:
    """The rows' cells under :data:`HEADER`."""
    cells = []
    for r in rows:
        rate, ratio = TARGETS.get(r["n_robots"], (None, None))
        target = "-" if rate is None else f">= {rate:.2f}" + (f", <= {ratio}x" if ratio else "")
        scheme = r["scheme"] + (f", master first ({r['pretrain_master']})" if r.get("pretrain_master") else "")
        scheme += ", then frozen" if r.get("freeze_master") else ""
        scheme += f", {r['follower_reward']} followers" if r.get("follower_reward", "link") != "link" else ""
        scheme += ", far side for the chain" if r.get("far_side", "layout") != "layout" else ""
        cells.append([str(r["n_robots"]), scheme, r["agent"], str(r["seeds"]), _rate(r, "greedy"),
                      _rate(r, "greedy_aided"), _num(r["greedy_steps_median"], 1),
                      _num(r["greedy_step_ratio_median"], 2), target, r["verdict"]])
    return cells


def table(rows: list[dict]) -> list[str]:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + " --- |" * len(HEADER)]
    return lines + ["| " + " | ".join(cells) + " |" for cells in table_rows(rows)]


def section(out: Path, rc: Any, *, workers: int, engine: str, progress: bool, figures: Path) -> list:
    """``rvq reproduce``'s section: the scaling cells on ``rc``'s budget (a
    rvq.experiments.reproduce_budgets.ReproduceConfig), trained into ``out``; the report's blocks.
    ``figures`` (the report's ``figures`` folder) receives the traces of the first agent
    kind's teams, one panel per N, and a GIF of each one's seed 0.

    A smoke run's chains step interpreted agents: compiling the agent's steps for the Python loop
    would cost a fresh machine more than its whole tiny budget."""
    title = ("h2", "Teams of N robots: how the bar's cooperation scales")
    cfg = ScalingConfig(robots=tuple(rc.scaling_robots), agents=tuple(rc.scaling_agents), seeds=rc.scaling_seeds,
                        trials=rc.scaling_trials, eval_every=max(rc.scaling_trials // 2, 1),
                        eval_epsilon_episodes=rc.bar_eval_episodes, base_seed=rc.base_seed,
                        max_cycles=rc.scaling_max_cycles)
    rows = run(cfg, out, workers=workers, engine="reference" if rc.smoke else engine, progress=progress)
    best = {}
    for r in rows:
        best[r["n_robots"]] = max(best.get(r["n_robots"], 0.0), r["greedy_success"])
    return [
        title,
        ("p", f"Each robot past the first is the slave of the one ahead of it, and learns from its own link "
              f"(the master-slave scheme, extended); every cell is rvq train bar --robots N --agent A on "
              f"{cfg.seeds} seeds x {cfg.trials} trials (max_cycles {cfg.max_cycles}), the same for every N. "
              "Success is the share of seeds whose plain greedy policy takes the whole team through the gate, "
              "with its 95% Wilson interval; steps are against the master's geometric minimum."),
        ("table", HEADER, table_rows(rows)),
        ("summary", "scaling: best greedy success by team size " + ", ".join(
            f"N={n} {rate:.2f}" for n, rate in best.items())),
        *team_figures(out, cfg, figures),
    ]


def team_figures(out: Path, cfg: ScalingConfig, figures: Path) -> list:
    """The traces of the first agent kind's teams under the first scheme, one panel per N, and a GIF of each
    one's seed 0 (the plain greedy policy, as the table counts it); the report's image blocks."""
    from rvq.report.animation import REPORT_GIF, write_gif
    from rvq.report.bar_plots import bar_traces

    agent, scheme = cfg.agents[0], cfg.schemes[0]
    folders = [out / cell_name(n, agent, scheme) for n in cfg.robots]
    figures.mkdir(parents=True, exist_ok=True)
    bar_traces(folders, figures / "scaling_traces.png", bar.greedy_team_trace,
               labels=[f"N = {n}, {agent}" for n in cfg.robots])
    blocks = [("img", "figures/scaling_traces.png", f"A greedy trial of each team size ({agent}, {scheme}): every "
                                                    "robot's track and the links at sampled steps")]
    for n, folder in zip(cfg.robots, folders):
        trace, stats, _ = bar.greedy_team_trace(folder, 0, film=True)
        write_gif(trace.frames, figures / f"scaling_n{n}.gif", **REPORT_GIF)
        outcome = f"through in {stats.steps} steps" if stats.success else f"not through in {stats.steps} steps"
        blocks.append(("img", f"figures/scaling_n{n}.gif", f"N = {n}: the {agent} team of seed 0, greedy: {outcome}"))
    return blocks


def _rate(row: dict, key: str) -> str:
    if row["seeds"] < MIN_INTERVAL_SEEDS:  # as everywhere in the report: too few seeds for an interval
        return f"{row[f'{key}_success']:.2f} (no interval under {MIN_INTERVAL_SEEDS} seeds)"
    low, high = row[f"{key}_ci"]
    return f"{row[f'{key}_success']:.2f} [{low:.2f}, {high:.2f}]"


def _num(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
