"""Interval plots of the final metrics, after rliable's ``plot_interval_estimates``.

One panel per aggregate (greedy success as a mean over seeds; the path or step ratio as its
median and IQM over the seeds that got there), one row per run: a bar spanning the 95%
percentile-bootstrap interval over seeds and a tick at the point estimate (Agarwal et al.
2021, Fig. 9). All of it from ``summary.json``'s ``final_per_seed``, the policy as learned.
A run of fewer than ``MIN_INTERVAL_SEEDS`` seeds gets its tick and no bar, as the axis label says.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from rvq.report.plots import _pyplot, limits, ratio_key
from rvq.stats import MIN_INTERVAL_SEEDS, bootstrap_ci, iqm


def estimates(values: Sequence[float | None], statistic: Callable, *, seed: int = 0) -> tuple[float, float, float] | None:
    """``(point, low, high)`` of ``statistic`` over the finite values; ``None`` when there are none.
    (The interval of 2 to 4 values is computed, for tables that give it; the plot draws none.)"""
    arr = np.array([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if arr.size == 0:
        return None
    if arr.size == 1:
        return float(arr[0]), float(arr[0]), float(arr[0])
    return bootstrap_ci(arr, statistic, rng=np.random.default_rng(seed), n_resamples=2000)


def final_intervals(summary: dict) -> dict[str, tuple[float, float, float] | None]:
    """The interval plot's aggregates of one run, by panel title; under ``MIN_INTERVAL_SEEDS`` seeds with a
    panel's values, ``low`` and ``high`` are NaN (no interval)."""
    per = summary["final_per_seed"]
    ratio = ratio_key(per)
    what = "path length" if "path" in ratio else "steps"
    out = {}
    for title, values, statistic in (("greedy success (mean over seeds)", per["greedy_success"], np.mean),
                                     (f"{what} / optimum, median", per[ratio], np.median),
                                     (f"{what} / optimum, IQM", per[ratio], iqm)):
        got = estimates(values, statistic)
        n = sum(v is not None and np.isfinite(v) for v in values)
        out[title] = got if got is None or n >= MIN_INTERVAL_SEEDS else (got[0], np.nan, np.nan)
    return out


def interval_plot(summaries: Sequence[dict], labels: Sequence[str], path: Path) -> Path:
    """rliable-style interval estimates of every run's final metrics, one panel per aggregate."""
    rows = [final_intervals(s) for s in summaries]
    titles = list(rows[0])
    plt = _pyplot()
    height = 0.9 + 0.38 * len(labels)
    fig, axes = plt.subplots(1, len(titles), figsize=(4.0 * len(titles) + 1.6, height), squeeze=False, sharey=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    ys = np.arange(len(labels))[::-1]
    for ax, title in zip(axes[0], titles):
        for y, row, i in zip(ys, rows, range(len(rows))):
            colour = colours[i % len(colours)]
            got = row[title]
            if got is None:
                ax.text(0.02, y, "no seed got there", va="center", fontsize=7, color="0.4",
                        transform=ax.get_yaxis_transform())
                continue
            point, low, high = got
            if not np.isnan(low):
                ax.barh(y, max(high - low, 1e-9), left=low, height=0.6, color=colour, alpha=0.75)
            ax.vlines(point, y - 0.35, y + 0.35, color="k", lw=1.6)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(f"value: tick, and 95% bootstrap CI over seeds (bar)\nfor {MIN_INTERVAL_SEEDS} seeds or more; "
                      "a tick alone: fewer", fontsize=8)
        ax.grid(axis="x", alpha=0.3)
        if title.startswith("greedy success"):
            ax.set_xlim(-0.03, 1.03)
        else:  # every tick and bar end inside the frame, also a lone seed's
            ax.set_xlim(*limits([v for row in rows if row[title] for v in row[title]]))
    axes[0][0].set_yticks(ys, labels, fontsize=8)
    axes[0][0].set_ylim(-0.6, len(labels) - 0.4)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
