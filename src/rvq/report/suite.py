"""The report of ``rvq suite``: one table (Markdown, JSON, CSV) and two figures, all read from the runs' folders.

Every number is a run's own ``summary.json`` (``final_per_seed``: each seed's mean greedy return
over its last evaluation's episodes) or ``checkpoints``; nothing is re-measured here. Per task
and agent: the median and the IQM (rliable's, rvq.stats.iqm) of the seeds' final greedy
returns, with the IQM's 95% percentile-bootstrap interval (rvq.report.intervals.estimates), the
worst seed, greedy success where the task defines one, how many seeds reach the task's
``reward_threshold`` where it has one, and the environment steps of training.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rvq.files import write_json_atomic, write_text_atomic
from rvq.report.intervals import estimates
from rvq.report.plots import _pyplot, limits, read_summary, run_label, two_lines
from rvq.report.verdicts import INCONCLUSIVE, NOT_REPRODUCED, REPRODUCED, TOO_FEW, higher
from rvq.runs.outputs import read_timing
from rvq.stats import MIN_INTERVAL_SEEDS, iqm

COLUMNS = ("task", "held_out", "agent", "seeds", "env_steps", "training_env_steps_median", "return_median", "return_iqm",
           "return_iqm_ci_low", "return_iqm_ci_high", "return_worst", "greedy_success", "seeds_at_threshold",
           "reward_threshold", "random_return", "normalised_iqm", "normalised_ci_low", "normalised_ci_high",
           "wall_clock_s", "folder")
"""The columns of suite.csv and the keys of each row of suite.json."""


def final_returns(folder: Path) -> list[float]:
    """Each seed's final greedy return (its mean over the last evaluation's episodes)."""
    return [float(v) for v in read_summary(folder)["final_per_seed"]["greedy_return"]]


def row(task: str, folder: Path, threshold: float | None, *, held_out: bool = False,
        random_return: float | None = None, seed: int = 0) -> dict[str, Any]:
    """One table row from one run's folder; ``random_return``: the task's random policy on the same episodes."""
    summary = read_summary(folder)
    returns = final_returns(folder)
    got = estimates(returns, iqm, seed=seed)
    success = summary["final"].get("greedy_success")
    return {
        "task": task,
        "held_out": held_out,
        "agent": run_label(summary),
        "seeds": summary["seeds"],
        "env_steps": summary.get("steps"),
        "training_env_steps_median": summary.get("training_steps_total_median"),
        "return_median": summary["final"]["greedy_return"]["median"],
        "return_iqm": float(iqm(np.array(returns))),
        "return_iqm_ci_low": None if got is None else got[1],
        "return_iqm_ci_high": None if got is None else got[2],
        "return_worst": min(returns),
        "greedy_success": success,
        "seeds_at_threshold": None if threshold is None else int(sum(r >= threshold for r in returns)),
        "reward_threshold": threshold,
        "random_return": random_return,
        "normalised_iqm": None, "normalised_ci_low": None, "normalised_ci_high": None,
        "wall_clock_s": read_timing(folder, summary).get("wall_clock_s"),
        "folder": str(folder),
    }


def normalise(rows: Sequence[dict], by: str = "sac", *, seed: int = 0) -> None:
    """Fill each row's normalised score: every seed's return mapped so that the random policy is 0 and ``by``'s
    IQM is 1, then the IQM over seeds with its 95% bootstrap interval. Tasks without a ``by`` row are left empty."""
    for r in rows:
        top = next((o for o in rows if o["task"] == r["task"] and o["agent"] == by), None)
        if top is None or r["random_return"] is None or top["return_iqm"] == r["random_return"]:
            continue
        zero, span = r["random_return"], top["return_iqm"] - r["random_return"]
        got = estimates([(v - zero) / span for v in final_returns(Path(r["folder"]))], iqm, seed=seed)
        if got is not None:
            r["normalised_iqm"], r["normalised_ci_low"], r["normalised_ci_high"] = got


COMPARED = ("q", "srv")
"""The agents that rvq's own is judged against on each task: the refinement's claim is that it does at least
as well as Q-learning over the same commands (q) and as SRV-Q's units (srv) on the same budget."""
OUTCOMES = {REPRODUCED: "rvq higher", NOT_REPRODUCED: "rvq lower", INCONCLUSIVE: "no difference shown",
            TOO_FEW: "too few seeds to judge"}
"""rvq.report.verdicts' outcomes as a comparison of two agents reads them."""


def comparisons(rows: Sequence[dict], *, seed: int = 0) -> list[dict[str, Any]]:
    """Per task, rvq against each agent of ``COMPARED`` that ran beside it: P(a seed of rvq scores higher than a
    seed of the other) over the seeds' final greedy returns, its 95% bootstrap interval, and the verdict of
    rvq.report.verdicts' rule (decisive only when the interval lies wholly above or below 0.5)."""
    out = []
    for r in rows:
        if r["agent"] != "rvq":
            continue
        for other in COMPARED:
            o = next((x for x in rows if x["task"] == r["task"] and x["agent"] == other), None)
            if o is None:
                continue
            v = higher(final_returns(Path(r["folder"])), final_returns(Path(o["folder"])), seed=seed)
            out.append({"task": r["task"], "held_out": r["held_out"], "against": other,
                        "rvq_iqm": r["return_iqm"], "other_iqm": o["return_iqm"],
                        "p_improvement": v.p, "ci_low": None if v.verdict == TOO_FEW else v.low,
                        "ci_high": None if v.verdict == TOO_FEW else v.high, "verdict": OUTCOMES[v.verdict]})
    return out


def _comparison_table(found: Sequence[dict]) -> list[str]:
    lines = ["| task | rvq against | IQM: rvq / other | P(rvq higher) [95% CI] | verdict |", "|---|---|---|---|---|"]
    for c in found:
        p = _num(c["p_improvement"], 2) if c["ci_low"] is None else \
            f"{_num(c['p_improvement'], 2)} [{_num(c['ci_low'], 2)}, {_num(c['ci_high'], 2)}]"
        task = f"{c['task']} (held out)" if c["held_out"] else c["task"]
        lines.append(f"| {task} | {c['against']} | {_num(c['rvq_iqm'])} / {_num(c['other_iqm'])} | {p} | {c['verdict']} |")
    return lines


def _num(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _table(rows: Sequence[dict]) -> list[str]:
    lines = ["| task | agent | seeds | env steps per seed | final greedy return: median | IQM [95% CI] | worst seed "
             "| greedy success | seeds >= threshold | random policy | normalised IQM (random 0, SAC 1) [95% CI] "
             "| wall clock (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        shown = r["seeds"] >= MIN_INTERVAL_SEEDS  # suite.json keeps the interval of fewer; the table does not print it
        ci = f"{_num(r['return_iqm'])} [{_num(r['return_iqm_ci_low'])}, {_num(r['return_iqm_ci_high'])}]" if shown \
            else _num(r["return_iqm"])
        at = "-" if r["seeds_at_threshold"] is None else f"{r['seeds_at_threshold']}/{r['seeds']} (>= {r['reward_threshold']:g})"
        normalised = ("-" if r["normalised_iqm"] is None else _num(r["normalised_iqm"], 2) if not shown else
                      f"{_num(r['normalised_iqm'], 2)} [{_num(r['normalised_ci_low'], 2)}, {_num(r['normalised_ci_high'], 2)}]")
        lines.append(f"| {r['task']} | {r['agent']} | {r['seeds']} | {_num(r['env_steps'], 0)} | "
                     f"{_num(r['return_median'])} | {ci} | {_num(r['return_worst'])} | {_num(r['greedy_success'], 2)} | "
                     f"{at} | {_num(r['random_return'])} | {normalised} | {_num(r['wall_clock_s'], 0)} |")
    return lines


def markdown(rows: Sequence[dict], commands: Sequence[str] = (), head: str = "",
             found: Sequence[dict] | None = None) -> str:
    """The table as Markdown, held-out tasks apart; ``commands``: the ones that trained each row on its own."""
    lines = [head] if head else []
    lines += _table([r for r in rows if not r["held_out"]])
    held = [r for r in rows if r["held_out"]]
    if held:
        lines += ["", "Held-out tasks, kept out of every choice of rvq's defaults:", "", *_table(held)]
    lines += ["", "Final greedy return: each seed's mean return over its last evaluation's greedy episodes (the "
                  "policy as learned, with no evaluation aid); median, IQM and worst over seeds; the CI is a 95% "
                  f"percentile bootstrap of the IQM over seeds, printed from {MIN_INTERVAL_SEEDS} seeds up. Greedy success: the mean over seeds of the fraction "
                  "of those episodes that succeed, where the task defines success (`-`: it does not). Random "
                  "policy: uniform random actions on the same evaluation episodes, mean over seeds. Normalised: "
                  "each seed's return with the random policy at 0 and SAC's IQM at 1, where SAC ran."]
    found = comparisons(rows) if found is None else found
    if found:
        lines += ["", "rvq against the agents beside it, task by task:", "", *_comparison_table(found), "",
                  "P(rvq higher) is the chance that a seed of rvq ends with a higher final greedy return than a seed of "
                  "the other (ties half), with its 95% bootstrap interval over seeds: rvq higher only when the interval "
                  "lies wholly above 0.5 (no effect), rvq lower only when it lies wholly below; an interval that holds "
                  f"or touches 0.5 shows no difference at this budget; under {MIN_INTERVAL_SEEDS} seeds a side there is "
                  "no interval and no verdict."]
    if commands:
        lines += ["", "Each row on its own:", "", "```sh", *commands, "```"]
    return "\n".join(lines) + "\n"


def write_table(out: Path, rows: Sequence[dict], commands: Sequence[str] = (), head: str = "") -> str:
    """``suite.md``, ``suite.json`` and ``suite.csv`` in ``out``; the Markdown table is returned."""
    found = comparisons(rows)
    text = markdown(rows, commands, head, found)
    write_text_atomic(out / "suite.md", text)
    write_json_atomic(out / "suite.json", {"rows": list(rows), "comparisons": found, "commands": list(commands)})
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: "" if r[k] is None else r[k] for k in COLUMNS})
    write_text_atomic(out / "suite.csv", buffer.getvalue())
    return text


def figures(out: Path, tasks: dict[str, list[Path]], thresholds: dict[str, float | None]) -> list[Path]:
    """``returns.png`` (greedy return against env steps, median and IQR over seeds) and ``final_returns.png``."""
    plt = _pyplot()
    names = list(tasks)
    fig, axes = plt.subplots(1, len(names), figsize=(6.0 * len(names), 4.2), squeeze=False)
    for ax, task in zip(axes[0], names):
        for folder in tasks[task]:
            summary = read_summary(folder)
            cps = summary["checkpoints"]
            xs = [c["env_steps"] for c in cps]
            spread = [c["greedy_return"] for c in cps]
            (line,) = ax.plot(xs, [s["median"] for s in spread], marker="o", ms=3, lw=1.2, label=run_label(summary))
            ax.fill_between(xs, [s["q25"] for s in spread], [s["q75"] for s in spread], color=line.get_color(), alpha=0.2)
        if thresholds.get(task) is not None:
            ax.axhline(thresholds[task], color="0.5", ls=":", lw=1, label=f"reward_threshold {thresholds[task]:g}")
        ax.set(title=task, xlabel="training environment steps (median over seeds)",
               ylabel=two_lines("greedy return (median, IQR over seeds)"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "returns.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(names), figsize=(6.0 * len(names), 0.9 + 0.45 * max(map(len, tasks.values()))),
                             squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, task in zip(axes[0], names):
        labels, drawn = [], []
        for i, folder in enumerate(tasks[task]):
            summary = read_summary(folder)
            returns = [float(v) for v in summary["final_per_seed"]["greedy_return"]]
            y = len(tasks[task]) - 1 - i
            point, low, high = estimates(returns, iqm)
            if len(returns) >= MIN_INTERVAL_SEEDS:
                ax.barh(y, max(high - low, 1e-9), left=low, height=0.6, color=colours[i % len(colours)], alpha=0.6)
            else:
                low = high = point
            ax.vlines(point, y - 0.35, y + 0.35, color="k", lw=1.6)
            ax.plot(returns, [y] * len(returns), "k.", ms=4, alpha=0.7)
            labels.append(run_label(summary))
            drawn += [point, low, high, *returns]
        ax.set_yticks(range(len(labels))[::-1], labels, fontsize=8)
        ax.set(title=task, xlabel=f"final greedy return: IQM (tick), seeds (dots),\n"
                                  f"95% bootstrap CI (bar, from {MIN_INTERVAL_SEEDS} seeds)")
        # every dot, tick and bar end inside the frame, with room for the dots' radius
        ax.set_xlim(*limits(drawn))
        ax.set_ylim(-0.6, len(labels) - 0.4)
        ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "final_returns.png", dpi=120)
    plt.close(fig)
    return [out / "returns.png", out / "final_returns.png"]
