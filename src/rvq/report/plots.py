"""Figures of training runs: greedy paths on the field (Figs. 4-6) and learning curves (Fig. 7).

Reads only an output folder (``summary.json``, ``episodes.csv``, ``config.toml``, the agents),
so a run can be plotted long after it trained. matplotlib is imported lazily, with Agg.
The folders of ``rvq baseline`` have the same layout (their ``summary.json`` adds ``"algo"``):
the learning curves and the table read them as they read rvq's, and nothing here imports
torch or Stable-Baselines3 (a baseline's greedy path needs its model: the caller passes a tracer).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rvq.errors import CheckpointError
from rvq.report.env_steps import SUCCESS_FRACTION, checkpoint_env_steps, from_output_folder
from rvq.report.labels import run_labels
from rvq.report.summary import summary_problem
from rvq.runs.outputs import read_timing


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def two_lines(label: str) -> str:
    """An axis label "what (how)" as "what" over "(how)": on one line the long ones outgrow a panel's height."""
    what, sep, how = label.partition(" (")
    return f"{what}\n({how}" if sep else label


def limits(values: Sequence[float], *, pad: float = 0.06) -> tuple[float, float]:
    """An axis span holding every finite value with ``pad`` of the span to spare each side (a lone value: a
    span around it), so no point, bar end or tick is drawn on the frame."""
    finite = [float(v) for v in values if v is not None and np.isfinite(v)]
    if not finite:
        return 0.0, 1.0
    lo, hi = min(finite), max(finite)
    spare = pad * (hi - lo) if hi > lo else max(abs(lo) * 0.05, 0.05)
    return lo - spare, hi + spare


def read_summary(folder: Path) -> dict:
    path = folder / "summary.json"
    if not path.is_file():
        raise CheckpointError(f"{folder} holds no summary.json: is it the output folder of 'rvq train' or 'rvq baseline'?")
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise CheckpointError(f"{path}: not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except RecursionError:
        raise CheckpointError(f"{path}: not a summary of 'rvq train' or 'rvq baseline' (nested too deeply)") from None
    if not isinstance(summary, dict):
        raise CheckpointError(f"{path}: not a summary (a JSON object) of 'rvq train' or 'rvq baseline'")
    problem = summary_problem(summary)
    if problem:
        raise CheckpointError(f"{path}: not a summary of 'rvq train' or 'rvq baseline' ({problem})")
    return summary


def run_kind(folder: Path, summary: dict | None = None) -> str:
    """``"baseline"`` for an output folder of ``rvq baseline``, ``"rvq"`` for one of ``rvq train``."""
    s = read_summary(folder) if summary is None else summary
    if not {"experiment", "checkpoints", "final"} <= set(s):
        raise CheckpointError(f"{folder}: summary.json is neither rvq train's nor rvq baseline's "
                              "(it lacks experiment, checkpoints or final)")
    if "algo" in s:
        return "baseline"
    if "agent" in s:
        return "rvq"
    raise CheckpointError(f"{folder}: summary.json is neither rvq train's nor rvq baseline's (no agent or algo)")


def run_label(summary: dict) -> str:
    """One run's name on its own; runs drawn together take :func:`labels_of`, which tells them apart."""
    return summary.get("label") or summary.get("agent") or summary.get("algo", "?")


def labels_of(folders: list[Path], labels: list[str] | None = None) -> list[str]:
    """The legend names of ``folders``: ``labels`` when given, else derived (rvq.report.labels)."""
    return run_labels(folders, [read_summary(f) for f in folders], labels)


def budget_text(summary: dict) -> str:
    """What a run trained for: rvq counts episodes (trials), a baseline environment steps."""
    if "algo" in summary:
        return f"{summary['steps']} env steps"
    unit = summary.get("episode_unit", "episode")
    return f"{summary['episodes']} {unit}s"


def read_episode_column(folder: Path, column: str) -> np.ndarray:
    """``column`` of episodes.csv as a (seeds, episodes) array."""
    rows = read_episode_seeds(folder, column)
    if len({len(r) for r in rows}) != 1:
        raise CheckpointError(f"{folder / 'episodes.csv'}: not rvq's episodes.csv (seeds with different numbers "
                              "of episodes)")
    return np.array(rows, dtype=np.float64)


def read_episode_seeds(folder: Path, column: str) -> list[np.ndarray]:
    """``column`` of episodes.csv, one array per seed in seed order: a step-budgeted run's seeds differ in length."""
    path = folder / "episodes.csv"
    if not path.is_file():
        raise CheckpointError(f"{folder} holds no episodes.csv")
    rows: dict[int, list[float]] = {}
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                rows.setdefault(int(row["seed"]), []).append(float(row[column]) if row[column] != "" else np.nan)
        if not rows:
            raise ValueError("no rows")
        seeds = read_summary(folder).get("seeds") if (folder / "summary.json").is_file() else None
        if seeds is not None and sorted(rows) != list(range(seeds)):
            raise ValueError(f"rows for seeds {sorted(rows)[:8]}, but the run has seeds 0 to {seeds - 1}")
        return [np.array(rows[s], dtype=np.float64) for s in sorted(rows)]
    except (KeyError, ValueError, TypeError, UnicodeDecodeError, csv.Error) as exc:
        detail = f"no column {exc}" if isinstance(exc, KeyError) else str(exc)
        raise CheckpointError(f"{path}: not rvq's episodes.csv ({detail})") from None


def _smooth(x: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or x.shape[-1] < window:
        return x
    kernel = np.ones(window) / window
    return np.apply_along_axis(lambda r: np.convolve(r, kernel, mode="valid"), -1, x)


def learning_curves(folders: list[Path], path: Path, *, window: int = 10, marks: list[tuple[float, float, str]] | None = None,
                    x: str = "episode", labels: list[str] | None = None) -> None:
    """Steps per training episode (median over seeds, IQR band) and greedy steps at checkpoints.

    ``x="env_steps"`` draws them against training environment steps instead, with greedy
    success beside them: the one axis on which rvq's runs (evaluated every so many episodes)
    and the baselines (every so many steps) compare. ``marks`` are in episodes: ignored there.
    Marks beyond the runs' last episode are listed in a note, not drawn, so a short run keeps
    the whole width of the axis. ``labels``: the legend's names, one per folder.
    """
    if read_summary(folders[0]).get("experiment") == "gym":
        _return_curves(folders, path, window)
        return
    names = labels_of(folders, labels)
    if x == "env_steps":
        _curves_on_env_steps(folders, path, window, names)
        return
    if x != "episode":
        raise ValueError(f"x must be 'episode' or 'env_steps', got {x!r}")
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2))
    last = 0
    for folder, label in zip(folders, names):
        summary = read_summary(folder)
        raw = read_episode_column(folder, "steps")
        last = max(last, raw.shape[1])
        steps = _smooth(raw, window)
        # a smoothed point sits at the last episode of its window; unsmoothed runs start at episode 1
        x = np.arange(steps.shape[1]) + 1 + (raw.shape[1] - steps.shape[1])
        q25, med, q75 = np.percentile(steps, [25, 50, 75], axis=0)
        (line,) = left.plot(x, med, label=label, lw=1.2)
        left.fill_between(x, q25, q75, color=line.get_color(), alpha=0.2)
        cps = summary["checkpoints"]
        xs = [c["episode"] for c in cps]
        key = "greedy_steps"
        med_g = [c[key]["median"] if c[key]["median"] is not None else np.nan for c in cps]
        lo = [c[key]["q25"] if c[key]["q25"] is not None else np.nan for c in cps]
        hi = [c[key]["q75"] if c[key]["q75"] is not None else np.nan for c in cps]
        right.plot(xs, med_g, marker="o", ms=3, color=line.get_color(), label=label)
        right.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2)
    optimum = read_summary(folders[0]).get("optimal_steps")
    if optimum:
        right.axhline(optimum, color="0.5", ls=":", lw=1, label=f"geometric minimum ({optimum})")
    unit = read_summary(folders[0]).get("episode_unit", "episode")
    beyond = [text for x, _, text in marks or [] if x > last]
    for x, y, text in marks or []:
        if x <= last:
            left.plot([x], [y], marker="x", color="k")
            left.annotate(text, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    if beyond:
        left.text(0.02, 0.02, f"the paper's marks beyond this run's {last} {unit}s:\n" + "\n".join(beyond),
                  transform=left.transAxes, ha="left", va="bottom", fontsize=7, color="0.3")
    for ax in (left, right):  # the runs' own span, even where no seed succeeded (an empty panel)
        ax.set_xlim(0, last * 1.02 + 1)
    left.set(xlabel=unit, ylabel=two_lines(f"steps per {unit} (median, IQR; {window}-{unit} mean)"), yscale="log")
    right.set(xlabel=unit, ylabel=two_lines("greedy steps to goal (median, IQR; successful seeds)"))
    left.set_title(f"training: steps per {unit}", fontsize=9)
    right.set_title("greedy policy as learned, at each evaluation", fontsize=9)
    left.legend(fontsize=8)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _return_curves(folders: list[Path], path: Path, window: int) -> None:
    """Gym runs: steps to a goal mean nothing where the task has none, so returns are drawn instead.

    Against episodes, or against training environment steps when any run had a step budget
    (its seeds complete different numbers of episodes: each seed is interpolated onto one grid).
    """
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2))
    summaries = [read_summary(f) for f in folders]
    on_steps = any(s.get("steps") for s in summaries)
    for folder, summary in zip(folders, summaries):
        label = f"{summary.get('env_id', '')} {run_label(summary)}".strip()
        raw = read_episode_seeds(folder, "return")
        if on_steps:
            ends = [np.cumsum(e) for e in read_episode_seeds(folder, "steps")]
            smooth = [_smooth(r, window) for r in raw]
            ends = [e[len(e) - len(y):] for e, y in zip(ends, smooth)]
            lo, hi = max(e[0] for e in ends), min(e[-1] for e in ends)
            xs = np.linspace(lo, max(lo, hi), 200)
            returns = np.array([np.interp(xs, e, y) for e, y in zip(ends, smooth)])
        else:
            returns = _smooth(np.array(raw), window)
            xs = np.arange(returns.shape[1]) + 1 + (len(raw[0]) - returns.shape[1])
        q25, med, q75 = np.percentile(returns, [25, 50, 75], axis=0)
        (line,) = left.plot(xs, med, label=label, lw=1.2)
        left.fill_between(xs, q25, q75, color=line.get_color(), alpha=0.2)
        cps = summary["checkpoints"]
        q25, med, q75 = _spread(cps, "greedy_return")
        if not on_steps:
            at = [c["episode"] for c in cps]
        else:  # a step-budgeted run's summary has them; another's come from its episodes.csv
            at = [c["env_steps"] for c in cps] if all("env_steps" in c for c in cps) else checkpoint_env_steps(folder)
        right.plot(at, med, marker="o", ms=3, color=line.get_color(), label=label)
        right.fill_between(at, q25, q75, color=line.get_color(), alpha=0.2)
    unit = "training environment steps" if on_steps else "episode"
    left.set(xlabel=unit, ylabel=two_lines(f"training return (median, IQR over seeds; {window}-episode mean)"))
    right.set(xlabel=unit + (" (median over seeds)" if on_steps else ""),
              ylabel=two_lines("greedy return (median, IQR over seeds)"))
    left.legend(fontsize=8)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _spread(entries: list[dict], key: str) -> tuple[list[float], list[float], list[float]]:
    def value(c: dict, q: str) -> float:
        v = (c.get(key) or {}).get(q)
        return np.nan if v is None else v

    return ([value(c, "q25") for c in entries], [value(c, "median") for c in entries],
            [value(c, "q75") for c in entries])


def _curves_on_env_steps(folders: list[Path], path: Path, window: int, names: list[str]) -> None:
    plt = _pyplot()
    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(16, 4.2))
    for folder, label in zip(folders, names):
        summary = read_summary(folder)
        raw = read_episode_column(folder, "steps")
        smooth = _smooth(raw, window)
        # an episode's point sits at the training steps taken by its end; seeds end episodes at
        # different steps, so each seed is interpolated onto one grid before the median
        ends = np.cumsum(raw, axis=1)[:, raw.shape[1] - smooth.shape[1]:]
        lo, hi = float(ends[:, 0].max()), float(ends[:, -1].min())
        grid = np.linspace(lo, max(lo, hi), 200)
        curves = np.array([np.interp(grid, e, y) for e, y in zip(ends, smooth)])
        q25, med, q75 = np.percentile(curves, [25, 50, 75], axis=0)
        (line,) = left.plot(grid, med, label=label, lw=1.2)
        colour = line.get_color()
        left.fill_between(grid, q25, q75, color=colour, alpha=0.2)
        xs = checkpoint_env_steps(folder)
        cps = summary["checkpoints"]
        middle.plot(xs, [c["greedy_success"] for c in cps], marker="o", ms=3, color=colour, label=label)
        q25, med, q75 = _spread(cps, "greedy_steps")
        right.plot(xs, med, marker="o", ms=3, color=colour, label=label)
        right.fill_between(xs, q25, q75, color=colour, alpha=0.2)
    middle.axhline(SUCCESS_FRACTION, color="0.5", ls=":", lw=1, label=f"{SUCCESS_FRACTION:.0%} of seeds")
    optimum = read_summary(folders[0]).get("optimal_steps")
    if optimum:
        right.axhline(optimum, color="0.5", ls=":", lw=1, label=f"geometric minimum ({optimum})")
    unit = read_summary(folders[0]).get("episode_unit", "episode")
    left.set(xlabel="training environment steps",
             ylabel=two_lines(f"steps per {unit} (median, IQR; {window}-{unit} mean)"), yscale="log")
    middle.set(xlabel="training environment steps (median over seeds)",
               ylabel=two_lines("greedy success (fraction of seeds)"), ylim=(-0.03, 1.03))
    right.set(xlabel="training environment steps (median over seeds)",
              ylabel=two_lines("greedy steps to goal (median, IQR; successful seeds)"))
    for ax in (left, middle, right):
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_field(ax, layout: Any) -> None:
    """Field border, obstacles, goal and start of a navigation or bar layout."""
    from matplotlib.patches import Rectangle

    f = layout.field
    ax.add_patch(Rectangle((f.x0, f.y0), f.x1 - f.x0, f.y1 - f.y0, fill=False, lw=1.2, color="0.2"))
    for o in layout.obstacles:
        ax.add_patch(Rectangle((o.x0, o.y0), o.x1 - o.x0, o.y1 - o.y0, color="0.45"))
    g = layout.goal
    ax.add_patch(Rectangle((g.x0, g.y0), g.x1 - g.x0, g.y1 - g.y0, color="#b9e4b9", ec="#2e8b57"))
    ax.set_xlim(f.x0 - 10, f.x1 + 10)
    ax.set_ylim(f.y0 - 10, f.y1 + 10)
    ax.set_aspect("equal")
    ax.set(xlabel="x (field units)", ylabel="y (field units)")


def ratio_key(metrics: dict) -> str:
    """Navigation's path-length ratio, or the bar's step ratio, whichever the run reported."""
    return "greedy_path_ratio" if "greedy_path_ratio" in metrics else "greedy_step_ratio"


def summary_table(folders: list[Path], labels: list[str] | None = None) -> str:
    """A Markdown table of the final checkpoint of each run, rvq's or a baseline's.

    Greedy columns are the policy as learned; rvq's unstick aid stands beside them.
    """
    head = ("| run | seeds | greedy success | with unstick (eval aid) | eps=0.05 success | greedy steps median [IQR] "
            "| path or steps / optimum | first success (median) | training env steps (median) "
            "| env steps to greedy success of 95% of seeds (first / held) | wall clock (s) |"
            "\n|---|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for folder, label in zip(folders, labels_of(folders, labels)):
        s = read_summary(folder)
        f = s["final"]

        def spread(key: str, digits: int = 1) -> str:
            m = f.get(key, {})
            if not m or m.get("median") is None:
                return "-"
            return f"{m['median']:.{digits}f} [{m['q25']:.{digits}f}, {m['q75']:.{digits}f}]"

        def number(value: float | None, missing: str = "-", digits: int = 0) -> str:
            return missing if value is None else f"{value:.{digits}f}"

        steps = from_output_folder(folder)
        # only the robot tasks' rvq runs report the aid: baselines and gym runs have no aided column,
        # a gym run has no epsilon evaluation, and no success at all where the task defines none
        aided = f.get("greedy_aided_success")
        lines.append(f"| {label} | {s['seeds']} | {number(f.get('greedy_success'), digits=2)} | "
                     f"{number(aided, digits=2)} | {number(f.get('epsilon_success'), digits=2)} | "
                     f"{spread('greedy_steps')} | {spread(ratio_key(f), 3)} | "
                     f"{'-' if s.get('first_success_median') is None else s['first_success_median']} | "
                     f"{number(s.get('training_steps_total_median'))} | "
                     f"{number(steps['env_steps_to_greedy_success_095'], 'never')} / "
                     f"{number(steps['env_steps_to_greedy_success_095_held'], 'never')} | "
                     f"{number(read_timing(folder, s).get('wall_clock_s'), digits=1)} |")
    return "\n".join(lines) + "\n"


def return_table(folders: list[Path]) -> str:
    """A Markdown table of gym runs' final greedy returns, with success only where the task defines it."""
    lines = ["| run | seeds | greedy return median [IQR] | per seed | greedy success | success rule |",
             "|---|---|---|---|---|---|"]
    for folder in folders:
        s = read_summary(folder)
        f = s["final"]
        r = f.get("greedy_return") or {}
        med = "-" if r.get("median") is None else f"{r['median']:.1f} [{r['q25']:.1f}, {r['q75']:.1f}]"
        per_seed = ", ".join(f"{v:.1f}" for v in s.get("final_per_seed", {}).get("greedy_return", []))
        success = f.get("greedy_success")
        lines.append(f"| {s.get('env_id', '')} {run_label(s)} | {s['seeds']} | {med} | {per_seed} | "
                     f"{'-' if success is None else f'{success:.2f}'} | {s.get('success_rule') or 'none defined'} |")
    return "\n".join(lines) + "\n"


FIG7_MARKS = [(50, 500, "paper: >500 steps in the first 100 trials"), (150, 200, "paper: ~200 after 100"),
              (475, 10, "paper: ~10 after 450")]
"""The paper's Fig. 7 read-outs, drawn on the bar task's learning curve for comparison."""
