"""``rvq reproduce``: every experiment of the paper with the documented defaults, one report.

Runs function maximisation (Sec. III), the single robot (Figs. 4-5), the paper's remedies,
the bar (Figs. 6-7) and the 1.5x bar, each over many seeds, and writes ``report.md`` and
``report.html`` with figures, medians, IQMs and 95% bootstrap confidence intervals, and in
each section a table of the paper's claims (rvq.report.claims) beside rvq's numbers, each
with its verdict or the reason it has none. Each run's folder is an ordinary ``rvq train``
output (``rvq plot`` works on it).
A last section sets rvq beside the deep RL baselines of ``rvq baseline`` folders given with
``baselines`` (:mod:`rvq.report.baselines`); without them it says none was run.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import time
from pathlib import Path

import numpy as np

from rvq.compiled import resolve_engine
from rvq.config import from_mapping, merge
from rvq.errors import ConfigError
from rvq.experiments import bar, funcmax, navigation, team_scaling, transfer, variants
from rvq.experiments.reproduce_budgets import QUICK, ReproduceConfig, banner, head  # noqa: F401 - QUICK, banner: callers' names
from rvq.files import write_text_atomic
from rvq.report import baselines as baselines_report
from rvq.report.animation import REPORT_GIF, write_gif
from rvq.report.bar_plots import bar_traces
from rvq.report.claims import (FIG7_WINDOWS, bar_claims, claims_blocks, funcmax_claims, navigation_claims,
                               transfer_claims, trial_steps, window_medians)
from rvq.report.document import describe, fmt_stat, summary_lines, write_report
from rvq.report.intervals import interval_plot
from rvq.report.nav_plots import greedy_paths
from rvq.report.plots import FIG7_MARKS, learning_curves, ratio_key
from rvq.report.verdicts import fewer
from rvq.runs.folders import OutputFolder, check_out, holds_files, lock_for, made_for
from rvq.runs.warmup import ensure_compiled, to_stderr
from rvq.stats import MIN_INTERVAL_SEEDS


PAPER_LITERAL = {"q_features": "cell", "reinforcement": "paper", "r_max_refresh": 0.0, "commands": 4,
                 "grid": [9, 5], "record_step": 1.0}
"""The RVQ agent as the paper writes it: Q on the 9 x 5 table, r_s by eq. (21), 4 sectors, no remedies,
eq. (22)'s record that jumps to a better trial."""

NAVIGATION_RUNS: dict[str, dict] = {
    "rvq": {"agent": "rvq"},
    "rvq (4 sectors)": {"agent": "rvq", "rvq": {"commands": 4}},
    "rvq-paper": {"agent": "rvq", "rvq": PAPER_LITERAL},
    "srv": {"agent": "srv"},
    "srv-paper": {"agent": "srv", "srv": {"q_features": "cell", "reinforcement": "paper", "srv_alpha": 0.1}},
    "q4": {"agent": "q4"},
    "q4-paper": {"agent": "q4", "q": {"q_features": "cell"}},
    "q8": {"agent": "q8"},
}
"""The agents of the navigation table: rvq's defaults and the paper's literal methods."""

NAVIGATION_REMEDIES: dict[str, dict] = {
    "rvq, reinforcement paper": {"agent": "rvq", "rvq": {"reinforcement": "paper"}},
    "rvq, reinforcement td": {"agent": "rvq", "rvq": {"reinforcement": "td"}},
    "rvq, no r_max refresh": {"agent": "rvq", "rvq": {"r_max_refresh": 0.0}},
    "rvq, r_max decay 0.05 (no refresh)": {"agent": "rvq", "rvq": {"r_max_refresh": 0.0, "r_max_decay": 0.05}},
    "rvq, Q only if moved": {"agent": "rvq", "rvq": {"q_update": "moved"}},
    "rvq, Q first": {"agent": "rvq", "q_first_episodes": "quarter"},
    "rvq-paper, Q only if moved": {"agent": "rvq", "rvq": {**PAPER_LITERAL, "q_update": "moved"}},
    "rvq-paper, Q first": {"agent": "rvq", "rvq": PAPER_LITERAL, "q_first_episodes": "quarter"},
}
"""The paper's remedies (Section V) and rvq's, each one change away from a table row.
``"quarter"`` stands for a quarter of the training budget."""


def navigation_runs(rc: ReproduceConfig) -> dict[str, dict]:
    """The report's navigation runs by row name, each a NavigationConfig mapping on ``rc``'s budget."""
    base = {"seeds": rc.navigation_seeds, "episodes": rc.navigation_episodes, "base_seed": rc.base_seed,
            "eval_every": max(rc.navigation_episodes // 20, 1)}
    runs = {}
    for name, data in {**NAVIGATION_RUNS, **NAVIGATION_REMEDIES}.items():
        data = dict(data)
        if data.get("q_first_episodes") == "quarter":
            data["q_first_episodes"] = rc.navigation_episodes // 4
        runs[name] = merge(base, data)
    return runs


def bar_runs(rc: ReproduceConfig) -> dict[str, dict]:
    """The report's bar runs by row name, each a BarConfig mapping on ``rc``'s budget."""
    base = {"seeds": rc.bar_seeds, "trials": rc.bar_trials, "base_seed": rc.base_seed,
            "eval_every": max(rc.bar_trials // rc.bar_checkpoints, 1), "eval_epsilon_episodes": rc.bar_eval_episodes,
            "env": {"max_cycles": rc.bar_max_cycles}}
    first = {**base, "pretrain_master": rc.bar_pretrain}
    literal = {**base, "seeds": rc.literal_bar_seeds, "trials": rc.literal_bar_trials,
               "eval_every": max(rc.literal_bar_trials // 2, 1), "master_skips_team_undo": False}
    return {
        "rvq master first": {**first, "agent": "rvq"},
        "srv master first": {**first, "agent": "srv"},
        "q master first": {**first, "agent": "q"},
        "rvq master first, frozen": {**first, "agent": "rvq", "freeze_master": True},
        "rvq from scratch": {**base, "agent": "rvq"},
        "rvq from scratch, paper (no credit remedy)": literal | {"agent": "rvq"},
        # the bar's earlier defaults, whose teams passed greedily only with the unstick aid
        "rvq master first, earlier bar defaults": {**first, "agent": "rvq", **EARLIER_BAR_DEFAULTS,
                                             "env": {**first["env"], **EARLIER_BAR_DEFAULTS["env"]}},
    }


EARLIER_BAR_DEFAULTS = {"env": {"slave_observation": "relative"},
                   "slave": {"rvq": {"grid": [9, 5, 5, 5], "stuck_target": "bellman"}},
                   "master": {"rvq": {"v_init": 0.0, "srrv_beta": 3.0}}}
"""The paper's slave state without the bar length, eq. (20) for the slave's undone moves, the master's
units wide (docs/reproduction.md, the bar's defaults)."""


def folder_name(name: str) -> str:
    """The folder of a run under its section's folder: the row name with its punctuation dropped."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name).strip("_").replace("__", "_")


BASELINE_ROWS = {"navigation": ("rvq", "srv", "q4"), "bar": ("rvq master first", "rvq from scratch")}
"""This report's rvq runs that stand beside the baselines."""


REPRODUCTION_FILES = frozenset({"funcmax", "navigation", "navigation-fig5", "bar", "transfer", "variants", "scaling",
                                "figures", "baselines", "report.md", "report.html", "summary.txt"})
"""What ``run`` writes into its folder: ``overwrite`` clears a folder made of these only."""


@contextlib.contextmanager
def claim(out: Path, *, overwrite: bool = False):
    """Hold ``out`` for one reproduction: refused while another runs, or when it holds files, unless ``overwrite``.

    Each run inside is written whole (rvq.runs.folders) and the report last, so a killed
    reproduction leaves complete runs and no report; ``overwrite`` clears it first.
    """
    out = check_out(out)
    with made_for(out):  # a reproduction that fails before its first run leaves no folder
        out.absolute().parent.mkdir(parents=True, exist_ok=True)
        with lock_for(out, f"another rvq reproduce is writing into {out}; wait for it or stop it"):
            if holds_files(out):
                names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
                if not overwrite:
                    raise ConfigError(f"--out {out} already holds files (a previous reproduction?); pass --overwrite "
                                      "to clear it first or choose another folder")
                foreign = [n for n in names if n not in REPRODUCTION_FILES]
                if foreign:
                    raise ConfigError(f"--out {out} holds '{foreign[0]}', which rvq reproduce does not write; "
                                      "--overwrite clears reproduction folders only: choose another folder")
                for entry in out.iterdir():
                    if entry.is_dir() and not entry.is_symlink():
                        shutil.rmtree(entry)
                    else:
                        entry.unlink()
            yield out


def run(out: Path, rc: ReproduceConfig, *, workers: int = 0, engine: str = "auto", progress: bool = True,
        baselines: Path | None = None, command: str = "rvq reproduce") -> Path:
    """Every experiment, then the report; ``baselines``: a folder of ``rvq baseline`` outputs to compare with."""
    if baselines is not None:
        baselines_report.find_baselines(baselines)  # a wrong folder fails now, not after an hour of training
    out.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    if resolve_engine(engine) == "fast":  # both tasks' kernels side by side, not one after the other
        ensure_compiled(("navigation", "bar"), samples={"navigation": navigation.NavigationConfig(),
                                                        "bar": bar.BarConfig()},
                        workers=workers, note=to_stderr if progress else None)
    blocks = head(rc)
    blocks += _funcmax_section(out / "funcmax", rc)
    nav = {name: _train(navigation, navigation.NavigationConfig, cfg, out / "navigation" / folder_name(name), workers,
                        engine, progress, name) for name, cfg in navigation_runs(rc).items()}
    fig5 = {name: _train(navigation, navigation.NavigationConfig,
                         {**navigation_runs(rc)[name], "episodes": rc.fig5_episodes, "eval_every": rc.fig5_episodes},
                         out / "navigation-fig5" / name, workers, engine, progress, name) for name in ("srv", "rvq")}
    blocks += _navigation_section(out, nav, fig5)
    bars = {name: _train(bar, bar.BarConfig, cfg, out / "bar" / folder_name(name), workers, engine, progress, name)
            for name, cfg in bar_runs(rc).items()}
    blocks += _bar_section(out, bars)
    blocks += _transfer_section(out, rc, workers, engine, progress)
    blocks += variants.section(out / "variants", rc, workers=workers, engine=engine, progress=progress)
    blocks += team_scaling.section(out / "scaling", rc, workers=workers, engine=engine, progress=progress,
                                   figures=out / "figures")
    mine = {"navigation": {k: nav[k] for k in BASELINE_ROWS["navigation"]},
            "bar": {k: bars[k] for k in BASELINE_ROWS["bar"]}}
    blocks += baselines_report.section(out, mine, baselines, command)
    blocks.append(("p", f"Total time {time.monotonic() - started:.0f} s on {workers or 'all'} worker(s)."))
    md, page = write_report(out, blocks, "rvq reproduction report")
    write_text_atomic(out / "summary.txt", "\n".join(summary_lines(blocks)) + "\n")
    return page


def _train(module, cls, data: dict, folder: Path, workers: int, engine: str, progress: bool, label: str) -> dict:
    cfg = from_mapping(cls, data)
    summary = module.run(cfg, folder, workers=workers, engine=engine, progress=progress, label=label)
    summary["folder"] = folder
    return summary


# --- sections -----------------------------------------------------------------------------


def _funcmax_section(out: Path, rc: ReproduceConfig) -> list:
    rows = []
    blocks: list = [("h2", "Function maximisation (Section III)"),
                    ("p", "y(x) = x sin(1/(eta x)) on [0.1, 1]; success: the final mean within 1e-3 of the global "
                          "maximiser (found numerically). The paper claims the SRRV unit, by recording the best "
                          "solution, escapes the local maxima the LMS-based SRV unit is trapped in.")]
    successes = {}
    for eta in (0.2, 0.1):
        results = [funcmax.run(funcmax.FuncMaxConfig(agent=a, eta=eta, seeds=rc.funcmax_seeds, base_seed=rc.base_seed))
                   for a in ("srrv", "srv", "random")]
        with OutputFolder(out / f"eta_{eta:g}") as stage:  # whole, as every run of the reproduction is
            funcmax.write(results, stage)
        for r in results:
            s = r.summary()
            rows.append([f"{eta:g}", r.config.agent, f"{s['successes']}/{r.config.seeds}",
                         s["success_rate_at"].get("100", "-"), s["success_rate_at"].get("200", "-"),
                         f"{s['final_error_median']:.2e}"])
        blocks.append(("img", f"funcmax/eta_{eta:g}/funcmax.png", f"eta = {eta:g}: final means and success rate"))
        successes[f"{eta:g}"] = (_seed_successes(results[0]), _seed_successes(results[1]))
    blocks.insert(2, ("table", ["eta", "agent", "successes (500 evals)", "rate at 100", "rate at 200",
                                "median final error"], rows))
    return blocks + claims_blocks("function maximisation", funcmax_claims(successes))


def _seed_successes(result) -> list[float]:
    final = result.means[:, -1]
    return [float(ok) for ok in np.abs(final - result.maximiser) <= result.config.tolerance]


def _stat_row(name: str, s: dict, extra: list | None = None) -> list:
    # the headline is the policy as learned (plain greedy); the unstick aid stands beside it
    per = s["final_per_seed"]
    return [name, s["seeds"], f"{s['final']['greedy_success']:.2f}", f"{s['final']['greedy_aided_success']:.2f}",
            f"{s['final']['epsilon_success']:.2f}", fmt_stat(describe(per["greedy_steps"])),
            fmt_stat(describe(per[ratio_key(per)]), 3), "-" if s["first_success_median"] is None else s["first_success_median"], *(extra or [])]


HEADER = ["run", "seeds", "greedy success", "with unstick (eval aid)", "eps=0.05 success", "greedy steps",
          "path (or steps) / optimum", "first success (median)"]


def _navigation_section(out: Path, nav: dict, fig5: dict) -> list:
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    replay = navigation.greedy_trace
    greedy_paths([nav["srv"]["folder"], nav["rvq"]["folder"]], figs / "fig4_paths.png", replay)
    greedy_paths([fig5["srv"]["folder"], fig5["rvq"]["folder"]], figs / "fig5_paths.png", replay)
    greedy_paths([nav["q4"]["folder"], nav["rvq-paper"]["folder"]], figs / "paths_q4_paper.png", replay)
    learning_curves([nav[k]["folder"] for k in ("rvq", "rvq-paper", "srv", "q4", "q8")], figs / "nav_curves.png")
    rvq, srv, q4 = nav["rvq"], nav["srv"], nav["q4"]
    main = list(NAVIGATION_RUNS)
    interval_plot([nav[k] for k in main], main, figs / "nav_intervals.png")
    film = navigation.greedy_trace(rvq["folder"], 0, film=True)
    write_gif(film[0].frames, figs / "nav_rvq.gif", **REPORT_GIF)
    film_text = f"{film[2]} steps, goal reached" if film[1] else f"no goal in {film[2]} steps"
    remedies = list(NAVIGATION_REMEDIES)
    judged = navigation_claims(rvq, srv, q4, fig5["rvq"], fig5["srv"])
    aided = {k: nav[k]["final_per_seed"]["greedy_aided_steps"] for k in ("rvq", "srv", "q4")}
    aided_text = (f"with the unstick aid, P(RVQ shorter than SRV) {fewer(aided['rvq'], aided['srv']).estimate}, "
                  f"than q4 {fewer(aided['rvq'], aided['q4']).estimate}")
    return [
        ("h2", "The single robot (Section IV.A-B, Figs. 4-5)"),
        ("p", f"`rvq/Navigation-v0`, default layout, {rvq['episodes']} episodes per seed. `-paper` runs take the paper's "
              "literal method (Q on the 9 x 5 table of home cells, r_s by eq. 21); the others use rvq's defaults "
              "(Q over the FCMAC memberships). Greedy steps and path ratios are over the seeds that reached the goal."),
        ("table", HEADER, [_stat_row(k, nav[k]) for k in main]),
        *claims_blocks("navigation", judged),
        ("p", "Steps are the plain greedy policy's, as learned (a seed that never reached the goal counts as the "
              f"worst); {aided_text}."),
        ("img", "figures/fig4_paths.png", f"Fig. 4 counterpart: greedy paths of every seed (faint; seed 0 bold) after {rvq['episodes']} episodes, SRV beside RVQ"),
        ("img", "figures/fig5_paths.png", "Fig. 5 counterpart: greedy paths after 95 episodes, SRV beside RVQ"),
        ("img", "figures/paths_q4_paper.png", "q4 and the paper's literal RVQ"),
        ("img", "figures/nav_curves.png", "Learning curves: steps per training episode and greedy steps (median, IQR)"),
        ("img", "figures/nav_intervals.png", "Final greedy success and path ratio of every run: point estimate (tick) "
                                             f"and 95% bootstrap interval over seeds (bar, from {MIN_INTERVAL_SEEDS} "
                                             "seeds up), as rliable draws them"),
        ("img", "figures/nav_rvq.gif", f"The rvq robot of seed 0, greedy after {rvq['episodes']} episodes: {film_text}"),
        ("h3", "The paper's remedies and rvq's (Section V)"),
        ("p", "Q-if-moved: Q updates only when the move changed the state (the paper: update Q when the state "
              "maps to the action Q chose). Q-first: the SRRV units stay off (commands at their centres) for the "
              "first quarter of training (the paper: train Q first, then the RVQ unit). r_max decay / refresh: "
              "rvq's remedies for a record measured against values that have since moved. The greedy-deadlock "
              "remedy is an evaluation-time aid: 'greedy success' and the step columns are without it, 'with unstick' "
              "uses it."),
        ("table", HEADER, [_stat_row(k, nav[k]) for k in ["rvq", "rvq-paper", *remedies]]),
        ("p", "Q-first runs keep the units off for the first quarter of training."),
    ]


def _bar_section(out: Path, bars: dict) -> list:
    figs = out / "figures"
    bar_traces([bars["srv master first"]["folder"], bars["rvq master first"]["folder"]], figs / "fig6_traces.png",
               bar.greedy_team_trace)
    learning_curves([b["folder"] for b in bars.values()], figs / "fig7_steps.png", marks=FIG7_MARKS)
    interval_plot(list(bars.values()), list(bars), figs / "bar_intervals.png")
    trace, stats, _ = bar.greedy_team_trace(bars["rvq master first"]["folder"], 0, film=True)
    write_gif(trace.frames, figs / "bar_rvq.gif", **REPORT_GIF)
    film_text = f"through in {stats.steps} steps" if stats.success else f"not through in {stats.steps} steps"
    rows, fig7, windows = [], [], {}
    for name, s in bars.items():
        rows.append(_stat_row(name, s))
        runs = trial_steps(s["folder"])
        windows[name] = [window_medians(runs, lo, hi) for lo, hi in FIG7_WINDOWS]
        fig7.append([name, *("-" if not w else f"{np.median(w):.0f}" for w in windows[name])])
    best = bars["rvq master first"]
    judged = bar_claims(best, bars["srv master first"], bars["rvq from scratch"], windows["rvq master first"])
    ratio = describe(best["final_per_seed"]["greedy_step_ratio"])
    passed, aided = best["final"]["greedy_success"], best["final"]["greedy_aided_success"]
    scratch = bars["rvq from scratch"]["final"]["greedy_success"]
    literal = bars["rvq from scratch, paper (no credit remedy)"]["final"]["greedy_success"]
    return [
        ("h2", "Two robots and a bar (Section IV, Figs. 6-7)"),
        ("p", f"`rvq.envs.bar_carry_v0`, default gate layout; geometric minimum {best['optimal_steps']} master steps. "
              "'master first': the master trains alone on the same field first (Section V's schedule); 'frozen': it "
              "then stops learning while the slave learns. The ratio column here is greedy steps / geometric "
              "minimum steps."),
        ("table", HEADER, rows),
        ("table", ["run", "steps per training trial (median over seeds of each seed's median), trials 1-100",
                   "trials 101-450", "after 450"], fig7),
        *claims_blocks("bar", judged),
        ("p", "Fig. 6 is drawn after 100 trials, these teams after "
              f"{best['episodes']}; the team claims count plain greedy passes. rvq: master-first teams "
              f"pass greedily on {passed:.0%} of seeds (with the unstick aid {aided:.0%}) in {fmt_stat(ratio, 2)} "
              "times the "
              f"geometric minimum; from scratch with rvq's credit remedy (the master skips its update when the bar "
              f"undid its move) {scratch:.0%}; the paper's simultaneous learning without it {literal:.0%}."),
        ("summary", f"bar: master first, {passed:.0%} of seeds pass greedily (with the unstick aid {aided:.0%}) "
                    "in "
                    f"{fmt_stat(ratio, 2)} x the minimum (median / IQM{' [95% CI]' if ratio['ci'] else ''}); from scratch {scratch:.0%} with rvq's credit remedy, "
                    f"{literal:.0%} without it (the paper's simultaneous learning)"),
        ("img", "figures/fig6_traces.png", "Fig. 6 counterpart: a greedy trial, SRV beside RVQ (master first)"),
        ("img", "figures/fig7_steps.png", "Fig. 7 counterpart: steps per trial against the trial number, with the paper's "
                                          "marks (those beyond this run's trials are listed, not drawn)"),
        ("img", "figures/bar_intervals.png", "Final greedy success and step ratio of every team: point estimate (tick) "
                                             f"and 95% bootstrap interval over seeds (bar, from {MIN_INTERVAL_SEEDS} "
                                             "seeds up)"),
        ("img", "figures/bar_rvq.gif", f"The rvq team (master first) of seed 0, greedy after {best['episodes']} trials: "
                                       f"{film_text}"),
    ]


def _transfer_section(out: Path, rc: ReproduceConfig, workers: int, engine: str, progress: bool) -> list:
    src = out / "bar" / folder_name("rvq master first")
    s = transfer.run(src, 1.5, rc.transfer_trials, out / "transfer", workers=workers, engine=engine, progress=progress)
    z = s["zero_shot"]
    rows = [["zero-shot", f"{z['greedy_success']:.2f}", f"{z['greedy_aided_success']:.2f}", f"{z['epsilon_success']:.2f}",
             "-"]]
    names = {"fine_tuned": "fine-tuned, both learning", "fine_tuned_frozen": "fine-tuned, master frozen",
             "fresh": "fresh team"}
    for part in transfer.PARTS:
        if part in s:
            p = s[part]
            rows.append([f"{names[part]} ({rc.transfer_trials} trials)", f"{p['greedy_success']:.2f}",
                         f"{p['greedy_aided_success']:.2f}", f"{p['epsilon_success']:.2f}", f"{p['steps_per_trial_last10']['median']:.0f}"])
    judged = transfer_claims(json.loads((out / "transfer" / "transfer.json").read_text())["seeds"])
    return [("h2", "The 1.5x bar (Section IV, last demonstration)"),
            ("p", "Teams trained with the normal bar (master first) face a bar 1.5 times longer: as they are, after "
                  "fine-tuning with both robots learning (the paper's retraining), after fine-tuning with the "
                  "master frozen while the slave adapts (rvq's remedy, the paper's Section V applied to the "
                  "retraining), and beside a fresh team trained for as many trials on the long bar. The paper shows "
                  "the long-bar trace without numbers, so the claims below are comparisons between these teams."),
            ("table", ["team", "greedy success", "with unstick (eval aid)", "eps=0.05 success", "steps per trial (last 10, median)"], rows),
            *claims_blocks("bar x1.5", judged),
            ("summary", "bar x1.5: greedy success " + "; ".join(f"{row[0]} {row[1]}" for row in rows))]
