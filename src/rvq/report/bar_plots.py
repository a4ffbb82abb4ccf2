"""Traces of trained teams: every robot and the bar (a chain's links) at every step of a greedy trial (Fig. 6)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from rvq.report.nav_plots import MODEL_REFUSED, _no_trace, model_replay_refused
from rvq.report.plots import _pyplot, budget_text, draw_field, labels_of, read_summary

TeamTracer = Callable[[Path, int], "tuple[list, object, object] | str"]
"""``(per-step (master, slave, ...) positions, EpisodeStats-like, env with .layout)``, or why there is none."""


MASTER, SLAVE, BAR = "#1f5fbf", "#d2691e", "#888888"


def bar_traces(folders: list[Path], path: Path, replay: TeamTracer, seed: int = 0,
               tracers: Mapping[Path, TeamTracer] | None = None, labels: list[str] | None = None,
               replay_models: bool = False) -> None:
    """One panel per run: master (solid), slaves (dashed) and the bar or links at sampled steps, numbered.

    Seed ``seed``'s team is drawn in full; the other seeds' master tracks lie under it, faint.
    ``replay`` replays rvq's folders (rvq.experiments.bar.greedy_team_trace); ``tracers`` the
    folders whose teams are not rvq's (a baseline's joint policy). ``labels`` name the panels.
    A baseline's tracer is called only with ``replay_models`` (rvq.report.nav_plots.model_replay_refused).
    """
    from matplotlib.lines import Line2D

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(6.2 * len(folders), 4.6), squeeze=False)
    for ax, folder, label in zip(axes[0], folders, labels_of(folders, labels)):
        summary = read_summary(folder)
        tracer = (tracers or {}).get(folder, replay)
        traced = MODEL_REFUSED if model_replay_refused(folder, summary, replay_models) else tracer(folder, seed)
        if isinstance(traced, str):
            _no_trace(ax, f"{label}: {traced}")
            continue
        trace, stats, env = traced
        draw_field(ax, env.layout)
        through = int(stats.success)
        others = [s for s in range(int(summary.get("seeds", 1))) if s != seed]
        for other in others:
            traced_other = tracer(folder, other)
            if isinstance(traced_other, str):
                continue
            through += int(traced_other[1].success)
            ax.plot(*zip(*(points[0] for points in traced_other[0])), lw=0.8, color=MASTER, alpha=0.2)
        ax.plot(*zip(*(points[0] for points in trace)), lw=1.0, color=MASTER)
        for k in range(1, len(trace[0])):
            ax.plot(*zip(*(points[k] for points in trace)), lw=1.0, color=SLAVE, ls="--")
        every = max(1, len(trace) // 20)
        numbered = max(1, len(trace) // 6)
        for i, points in enumerate(trace):
            last = i == len(trace) - 1
            if i % every and not last:
                continue
            m = points[0]
            for a, b in zip(points, points[1:]):
                ax.plot([a[0], b[0]], [a[1], b[1]], color=BAR, lw=0.8)
            ax.plot(*m, marker="s", ms=5, mfc="none", mec=MASTER)
            for point in points[1:]:
                ax.plot(*point, marker="s", ms=5, mfc="none", mec=SLAVE)
            if i % numbered == 0 or last:
                ax.annotate(str(i), m, textcoords="offset points", xytext=(0, 7), fontsize=7, ha="center",
                            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
        outcome = f"through in {stats.steps} steps" if stats.success else f"not through in {stats.steps} steps"
        ax.set_title(f"{label}, after {budget_text(summary)}\nseed {seed}: {outcome}; "
                     f"{through}/{len(others) + 1} seeds through", fontsize=9)
        ax.legend(handles=[Line2D([], [], color=MASTER, marker="s", mfc="none", label="master"),
                           Line2D([], [], color=SLAVE, marker="s", mfc="none", ls="--", label="slave"),
                           Line2D([], [], color=BAR, label="bar"),
                           Line2D([], [], color=MASTER, alpha=0.3, label="other seeds' master"),
                           Line2D([], [], ls="none", marker="$7$", color="k", label="step number")],
                  fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
