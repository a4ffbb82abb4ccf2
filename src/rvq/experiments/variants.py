"""The Section V variants in ``rvq reproduce``: the bar with a drawn gate, the single robot with a moving goal,
and rvq against srv and q8 on the built-in layouts other than the paper's (item 3).

The paper's Section V names both as open: "the master doesn't know the existence of the
slave ... this cooperation may fail at some other cases", and "tracing the dynamic targets".
Each run here is an ordinary ``rvq train`` configuration (docs/reproduction.md gives the
commands); :func:`section` trains them on a reproduction's budget and writes the report's rows.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rvq.config import from_mapping, merge
from rvq.experiments import bar, navigation
from rvq.report.document import describe, fmt_stat
from rvq.report.verdicts import fewer

GATE_ENV = {"gate_y": [150.0, 350.0], "gate_y_held_out": [225.0, 275.0]}
"""Gate centres drawn from [150, 350] in training, except the band [225, 275] held out for evaluation."""

MOVING_ENV = {"goal_motion": "path", "observation": "cartesian_polar"}
"""The goal travels a vertical path at x = 835 to and fro, 4 units a step; position, then polar goal."""
GRID4 = [9, 5, 5, 5]
MOVING_AGENTS = ("rvq", "srv", "q8")


def gate_run(rc: Any) -> dict:
    """The drawn-gate bar run on ``rc``'s budget (a rvq.experiments.reproduce.ReproduceConfig)."""
    return {"agent": "rvq", "seeds": rc.variant_seeds, "trials": rc.bar_trials, "base_seed": rc.base_seed,
            "eval_every": max(rc.bar_trials // rc.bar_checkpoints, 1), "eval_epsilon_episodes": rc.bar_eval_episodes,
            "eval_held_out": True, "env": {"max_cycles": rc.bar_max_cycles, **GATE_ENV}}


def moving_goal_runs(rc: Any) -> dict[str, dict]:
    """The moving-goal runs by agent, on ``rc``'s navigation budget."""
    base = {"seeds": rc.variant_seeds, "episodes": rc.navigation_episodes, "base_seed": rc.base_seed,
            "eval_every": max(rc.navigation_episodes // 20, 1), "env": MOVING_ENV}
    return {agent: merge(base, {"agent": agent, "rvq": {"grid": GRID4}, "srv": {"grid": GRID4}, "q": {"grid": GRID4}})
            for agent in MOVING_AGENTS}


OTHER_LAYOUTS = ("empty", "cluttered")
"""Does RVQ's refinement beat fixed commands and SRV-Q off the paper's field? These run
the compiled loop (the layout's goal stays), about 4 s per 20 seeds each."""


def layout_runs(rc: Any) -> dict[str, dict]:
    """rvq, srv and q8 with their defaults on each of OTHER_LAYOUTS, by ``LAYOUT/AGENT``, on ``rc``'s navigation budget."""
    base = {"seeds": rc.variant_seeds, "episodes": rc.navigation_episodes, "base_seed": rc.base_seed,
            "eval_every": max(rc.navigation_episodes // 20, 1)}
    return {f"{layout}/{agent}": merge(base, {"agent": agent, "env": {"layout": layout}})
            for layout in OTHER_LAYOUTS for agent in MOVING_AGENTS}


def _row(name: str, s: dict, ratio: str) -> list:
    per = s["final_per_seed"]
    return [name, s["seeds"], f"{s['final']['greedy_success']:.2f}", f"{s['final']['greedy_aided_success']:.2f}",
            f"{s['final']['epsilon_success']:.2f}", fmt_stat(describe(per["greedy_steps"])),
            fmt_stat(describe(per[ratio]), 3)]


LAYOUT_HEADER = ["run", "seeds", "greedy success", "with unstick (eval aid)", "eps=0.05 success", "greedy steps",
                 "path / layout's optimum", "P(rvq fewer steps)"]

HEADER = ["run", "seeds", "greedy success", "with unstick (eval aid)", "eps=0.05 success", "greedy steps",
          "steps (or path) / layout's minimum"]


def section(out: Path, rc: Any, *, workers: int, engine: str, progress: bool) -> list:
    """Train the variants into ``out`` (``bar-gate``, ``moving-goal/AGENT``); the report's blocks.

    With ``rc.variant_seeds = 0`` (``--quick``) nothing is trained and the section says so.
    """
    title = ("h2", "Section V's open problems: a drawn gate, a moving goal")
    if rc.variant_seeds == 0:
        return [title, ("p", "Not run in this reproduction (variant_seeds = 0, as in --quick): rvq reproduce "
                             "without --quick runs them, and docs/reproduction.md gives their rvq train commands."),
                ("summary", "variants: not run (variant_seeds = 0; rvq reproduce without --quick runs them)")]
    runs = {}
    gate = from_mapping(bar.BarConfig, gate_run(rc))
    runs["bar, drawn gate, held-out band"] = (bar.run(gate, out / "bar-gate", workers=workers, engine=engine,
                                                       progress=progress, label="bar drawn gate"),
                                              "greedy_step_ratio")
    for agent, data in moving_goal_runs(rc).items():
        cfg = from_mapping(navigation.NavigationConfig, data)
        s = navigation.run(cfg, out / "moving-goal" / agent, workers=workers, engine=engine, progress=progress,
                           label=f"moving goal {agent}")
        runs[f"moving goal, {agent}"] = (s, "greedy_path_ratio")
    layouts = {}
    for name, data in layout_runs(rc).items():
        cfg = from_mapping(navigation.NavigationConfig, data)
        layouts[name] = navigation.run(cfg, out / "layouts" / name.replace("/", "-"), workers=workers, engine=engine,
                                       progress=progress, label=f"{name.replace('/', ' ')}")
    steps = {name: s["final_per_seed"]["greedy_steps"] for name, s in layouts.items()}
    versus = {name: (None if name.endswith("/rvq") else fewer(steps[name.split("/")[0] + "/rvq"], steps[name]))
              for name in layouts}
    layout_rows = [[*_row(name.replace("/", ", "), s, "greedy_path_ratio"),
                    "-" if versus[name] is None else versus[name].estimate] for name, s in layouts.items()]
    held = runs["bar, drawn gate, held-out band"][0]["final"]["greedy_success"]
    moving = "; ".join(f"{a} {runs[f'moving goal, {a}'][0]['final']['greedy_success']:.2f}" for a in MOVING_AGENTS)
    return [
        title,
        ("p", "Bar: every reset draws the gate's centre from [150, 350] (training skips [225, 275]); each robot also "
              "observes its height from the gate's centre (the gate's frame, env.gate_frame); every evaluation draws from the held-out band [225, "
              "275] only, so the success is on gates never trained on. Navigation: the goal travels x = 835, y from "
              "125 to 375 and back, 4 units a step; the robot observes its position and the goal's distance and "
              "bearing. Ratios are against the layout's fixed gate / goal (a reference, not the moving optimum)."),
        ("table", HEADER, [_row(name, s, ratio) for name, (s, ratio) in runs.items()]),
        ("p", "RVQ's refinement off the paper's field: rvq, srv and q8 with their defaults on the "
              "empty and the cluttered layout. The last column is P(a seed of rvq takes fewer plain greedy steps "
              "than one of the row's agent) with its 95% bootstrap interval; a failed seed counts as the worst, "
              "0.5 is no difference."),
        ("table", LAYOUT_HEADER, layout_rows),
        ("summary", f"variants: drawn gate, greedy success on held-out gates {held:.2f} (plain); moving goal, "
                    f"greedy success {moving}; other layouts, P(rvq fewer steps) against srv / q8: "
                    + ", ".join(f"{layout} {versus[layout + '/srv'].p:.2f} / {versus[layout + '/q8'].p:.2f}"
                                for layout in OTHER_LAYOUTS)),
    ]
