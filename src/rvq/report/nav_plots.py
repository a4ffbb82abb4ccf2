"""Greedy paths of trained navigation agents on the field: the paper's Figs. 4-5."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from rvq.report.plots import _pyplot, budget_text, draw_field, read_summary, run_label

Tracer = Callable[[Path, int], "tuple[list, bool, int, Any] | str"]
"""``(positions, success, steps, config with .env)`` of one greedy episode, or why there is none."""


def greedy_paths(folders: list[Path], path: Path, replay: Tracer, seed: int = 0,
                 tracers: Mapping[Path, Tracer] | None = None) -> None:
    """One panel per run: the greedy path of seed ``seed``'s agent, with the optimal path.

    ``replay`` replays rvq's folders (rvq.experiments.navigation.greedy_trace); ``tracers``
    the folders whose agents are not rvq's (a baseline's SB3 model).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(5.6 * len(folders), 3.6), squeeze=False)
    for ax, folder in zip(axes[0], folders):
        summary = read_summary(folder)
        traced = (tracers or {}).get(folder, replay)(folder, seed)
        if isinstance(traced, str):
            _no_trace(ax, f"{run_label(summary)}: {traced}")
            continue
        trace, success, steps, cfg = traced
        env = cfg.env.make()
        draw_field(ax, env.layout)
        ox, oy = zip(*env.optimal_path)
        ax.plot(ox, oy, color="0.7", ls="--", lw=1, label=f"shortest path ({env.optimal_steps} steps)")
        xs, ys = zip(*trace)
        ax.plot(xs, ys, "-o", ms=2, lw=1, color="#1f5fbf", label="greedy path")
        outcome = f"{steps} steps" if success else f"no goal in {steps} steps"
        ax.set_title(f"{run_label(summary)}, after {budget_text(summary)}: {outcome}", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _no_trace(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=8, wrap=True, transform=ax.transAxes)
    ax.set_axis_off()
