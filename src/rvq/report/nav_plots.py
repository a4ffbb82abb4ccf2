"""Greedy paths of trained navigation agents on the field, all seeds overlaid: the paper's Figs. 4-5."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from rvq.report.plots import _pyplot, budget_text, draw_field, labels_of, read_summary

Tracer = Callable[[Path, int], "tuple[list, bool, int, Any] | str"]
"""``(positions, success, steps, config with .env)`` of one greedy episode, or why there is none."""


def greedy_paths(folders: list[Path], path: Path, replay: Tracer, seed: int = 0,
                 tracers: Mapping[Path, Tracer] | None = None, labels: list[str] | None = None,
                 replay_models: bool = False) -> None:
    """One panel per run: every seed's greedy path, faint, seed ``seed``'s in bold, and the optimal path.

    ``replay`` replays rvq's folders (rvq.experiments.navigation.greedy_trace); ``tracers``
    the folders whose agents are not rvq's (a baseline's SB3 model). ``labels`` name the panels.
    A baseline's tracer is called only with ``replay_models`` (see :func:`model_replay_refused`).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(folders), figsize=(5.6 * len(folders), 4.0), squeeze=False)
    for ax, folder, label in zip(axes[0], folders, labels_of(folders, labels)):
        summary = read_summary(folder)
        tracer = (tracers or {}).get(folder, replay)
        traced = MODEL_REFUSED if model_replay_refused(folder, summary, replay_models) else tracer(folder, seed)
        if isinstance(traced, str):
            _no_trace(ax, f"{label}: {traced}")
            continue
        trace, success, steps, cfg = traced
        env = cfg.env.make()
        draw_field(ax, env.layout)
        ox, oy = zip(*env.optimal_path)
        ax.plot(ox, oy, color="0.55", ls="--", lw=1, label=f"shortest path ({env.optimal_steps} steps)")
        reached = int(success)
        others = [s for s in range(int(summary.get("seeds", 1))) if s != seed]
        for i, other in enumerate(others):
            traced_other = tracer(folder, other)
            if isinstance(traced_other, str):
                continue
            reached += int(traced_other[1])
            xs, ys = zip(*traced_other[0])
            ax.plot(xs, ys, "-", lw=0.8, color="#1f5fbf", alpha=0.22,
                    label="the other seeds" if i == 0 else None)
        xs, ys = zip(*trace)
        ax.plot(xs, ys, "-o", ms=2, lw=1.4, color="#c0392b", label=f"seed {seed}")
        outcome = f"{steps} steps" if success else f"no goal in {steps} steps"
        ax.set_title(f"{label}, after {budget_text(summary)}\nseed {seed}: {outcome}; "
                     f"{reached}/{len(others) + 1} seeds reach the goal", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


MODEL_REFUSED = ("no greedy path: a baseline's SB3 model file holds pickled objects, which can run code when "
                 "loaded, so plots read its CSV and JSON only")
"""What a baseline's panel says instead of its greedy path unless the caller trusts its model files."""


def model_replay_refused(folder: Path, summary: dict, replay_models: bool) -> bool:
    """Whether replaying ``folder``'s greedy episode would load a baseline's model (an SB3 zip, a pickle) that the
    caller did not ask to trust: plotting someone else's folder must never run code from it."""
    return "algo" in summary and not replay_models


def _no_trace(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=8, wrap=True, transform=ax.transAxes)
    ax.set_axis_off()
