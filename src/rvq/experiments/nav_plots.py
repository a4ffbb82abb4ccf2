"""Greedy paths of trained navigation agents on the field: the paper's Figs. 4-5."""

from __future__ import annotations

from pathlib import Path

from rvq.agents import load_agent
from rvq.config import from_mapping, load_toml
from rvq.experiments.episodes import run_episode
from rvq.experiments.navigation import NavigationConfig
from rvq.experiments.plots import _pyplot, draw_field, read_summary


def greedy_trace(folder: Path, seed: int = 0) -> tuple[list, bool, int, NavigationConfig]:
    cfg = from_mapping(NavigationConfig, load_toml(folder / "config.toml"))
    env = cfg.env.make()
    agent = load_agent(folder / "agents" / f"seed_{seed:03d}.npz")
    trace: list = []
    env.reset(seed=0)
    stats = run_episode(env, agent, mode="greedy", max_steps=cfg.env.max_episode_steps, trace=trace)
    return trace, stats.success, stats.steps, cfg


def greedy_paths(folders: list[Path], path: Path, seed: int = 0) -> None:
    """One panel per run: the greedy path of seed ``seed``'s agent, with the optimal path."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(5.6 * len(folders), 3.6), squeeze=False)
    for ax, folder in zip(axes[0], folders):
        trace, success, steps, cfg = greedy_trace(folder, seed)
        env = cfg.env.make()
        draw_field(ax, env.layout)
        ox, oy = zip(*env.optimal_path)
        ax.plot(ox, oy, color="0.7", ls="--", lw=1, label=f"shortest path ({env.optimal_steps} steps)")
        xs, ys = zip(*trace)
        ax.plot(xs, ys, "-o", ms=2, lw=1, color="#1f5fbf", label="greedy path")
        summary = read_summary(folder)
        name = summary.get("label") or summary["agent"]
        outcome = f"{steps} steps" if success else f"no goal in {steps} steps"
        ax.set_title(f"{name}, after {summary['episodes']} episodes: {outcome}", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
