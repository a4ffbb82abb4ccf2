"""Traces of trained teams: both robots and the bar at every step of a greedy trial (Fig. 6)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from rvq.report.nav_plots import _no_trace
from rvq.report.plots import _pyplot, budget_text, draw_field, read_summary, run_label

TeamTracer = Callable[[Path, int], "tuple[list, object, object] | str"]
"""``(per-step (master, slave) positions, EpisodeStats-like, env with .layout)``, or why there is none."""


def bar_traces(folders: list[Path], path: Path, replay: TeamTracer, seed: int = 0,
               tracers: Mapping[Path, TeamTracer] | None = None) -> None:
    """One panel per run: master (solid squares), slave (dashed squares) and the bar, numbered by step.

    ``replay`` replays rvq's folders (rvq.experiments.bar.greedy_team_trace); ``tracers`` the
    folders whose teams are not rvq's (a baseline's joint policy).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(5.8 * len(folders), 3.8), squeeze=False)
    for ax, folder in zip(axes[0], folders):
        summary = read_summary(folder)
        traced = (tracers or {}).get(folder, replay)(folder, seed)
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
