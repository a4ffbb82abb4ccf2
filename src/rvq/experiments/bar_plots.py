"""Traces of trained teams: both robots and the bar at every step of a greedy trial (Fig. 6)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from rvq.agents import load_agent
from rvq.config import from_mapping, load_toml
from rvq.experiments.bar import BarConfig, run_trial
from rvq.experiments.nav_plots import _no_trace
from rvq.experiments.plots import _pyplot, budget_text, draw_field, read_summary, run_label

TeamTracer = Callable[[Path, int], "tuple[list, object, object] | str"]
"""``(per-step (master, slave) positions, EpisodeStats-like, env with .layout)``, or why there is none."""


def greedy_team_trace(folder: Path, seed: int = 0, bar_scale: float | None = None):
    cfg = from_mapping(BarConfig, load_toml(folder / "config.toml"))
    overrides = {} if bar_scale is None else {"bar_scale": bar_scale}
    env = cfg.env.make(**overrides)
    master = load_agent(folder / "agents" / f"seed_{seed:03d}_master.npz")
    slave = load_agent(folder / "agents" / f"seed_{seed:03d}_slave.npz")
    env.reset(seed=0)
    trace: list = []
    stats = run_trial(env, master, slave, mode="greedy", max_cycles=cfg.env.max_cycles, trace=trace)
    return trace, stats, env


def bar_traces(folders: list[Path], path: Path, seed: int = 0, tracers: Mapping[Path, TeamTracer] | None = None) -> None:
    """One panel per run: master (solid squares), slave (dashed squares) and the bar, numbered by step.

    ``tracers`` replays the folders whose teams are not rvq's (a baseline's joint policy).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(5.8 * len(folders), 3.8), squeeze=False)
    for ax, folder in zip(axes[0], folders):
        summary = read_summary(folder)
        traced = (tracers or {}).get(folder, greedy_team_trace)(folder, seed)
        if isinstance(traced, str):
            _no_trace(ax, f"{run_label(summary)}: {traced}")
            continue
        trace, stats, env = traced
        draw_field(ax, env.layout)
        every = max(1, len(trace) // 25)
        for i, (m, s) in enumerate(trace):
            if i % every and i != len(trace) - 1:
                continue
            ax.plot([m[0], s[0]], [m[1], s[1]], color="#888888", lw=0.8)
            ax.plot(*m, marker="s", ms=5, mfc="none", mec="#1f5fbf")
            ax.plot(*s, marker="s", ms=5, mfc="none", mec="#d2691e", ls="--")
            ax.annotate(str(i), m, fontsize=5, ha="center", va="center")
        outcome = f"through in {stats.steps} steps" if stats.success else f"not through in {stats.steps} steps"
        ax.set_title(f"{run_label(summary)}, after {budget_text(summary)}: {outcome}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
