"""The paper's claims that ``rvq reproduce`` states, in one list, each with its verdict or the reason it has none.

``CLAIMS`` is every claim the report prints, by section. A section's judging function below
takes the summaries of its runs (``rvq.report.summary``'s, as ``run()`` returns them) and
gives, for each of its claims, what rvq measured and either a :class:`Verdict` (on the plain
greedy policy, through :mod:`rvq.report.verdicts`) or :class:`NotJudged` with the reason;
:func:`claims_blocks` refuses a section that leaves one out, and writes the section's table
and one terminal line per claim.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rvq.report.document import describe
from rvq.report.verdicts import Verdict, fewer, higher


@dataclass(frozen=True)
class Claim:
    key: str
    section: str
    """The terminal line's prefix: the report section the claim belongs to."""
    text: str
    """The paper's claim as the report states it."""
    judged_on: str
    """What P(improvement) compares, or what would have to be compared."""


@dataclass(frozen=True)
class NotJudged:
    reason: str
    verdict = "not judged"

    @property
    def said(self) -> str:
        return f"not judged, because {self.reason}"

    @property
    def marked(self) -> str:
        return f"**not judged**, because {self.reason}"


STEP_LENGTHS = ("The step lengths differ: the paper's 126 and 105 are steps of its robot, whose length it gives only "
                "as 'a distance', on a field it draws; rvq's are rvq/Navigation-v0's (the shortest path, {length:.0f} "
                "field units, takes {steps} of them), so only SRV against RVQ within each carries over, not the "
                "counts themselves.")
"""Why the Fig. 4 row's step counts stand side by side without being compared with each other."""

STEPS = "P(a seed of {a} takes fewer plain greedy steps than one of {b}; a failed seed is the worst)"
PASSES = "P(a seed of {a} passes greedily where one of {b} does not; ties half)"

CLAIMS: tuple[Claim, ...] = (
    *(Claim(f"funcmax eta={eta}", "function maximisation",
            f"The SRRV unit escapes the local maxima the SRV unit is trapped in (eta = {eta})",
            "P(a seed of SRRV ends within the tolerance of the maximiser where one of SRV does not; ties half)")
      for eta in ("0.2", "0.1")),
    Claim("fig4 shorter", "navigation", "Fig. 4: SRV path 126 steps, RVQ path 105 steps (RVQ ~17% shorter)",
          STEPS.format(a="RVQ", b="SRV")),
    Claim("fig5 shorter", "navigation", "Fig. 5: after 95 learning cycles, too, RVQ's path is shorter than SRV's",
          STEPS.format(a="RVQ after 95 episodes", b="SRV after 95")),
    Claim("smoother", "navigation", "Figs. 4-5: RVQ's path is smoother than SRV's", "a smoothness of the paths"),
    Claim("fewer episodes", "navigation", "RVQ needs fewer learning episodes than SRV",
          "P(a seed of RVQ first reaches the goal in an earlier episode than one of SRV; never is the worst)"),
    Claim("fixed headings", "navigation", "RVQ's continuous heading beats fixed headings (q4)",
          STEPS.format(a="RVQ", b="q4")),
    Claim("fig6 tighter", "bar", "Fig. 6: the RVQ team's trace through the gate is tighter than the SRV team's",
          "P(a seed of the RVQ team that passes takes fewer plain greedy steps than one of the SRV team's that "
          "passes), both master first"),
    Claim("rvq team", "bar", "RVQ's team passes the gate where SRV's does not (the paper's RVQ against SRV, on "
                             "two robots)", PASSES.format(a="the RVQ team", b="the SRV team") + ", both master first"),
    Claim("fig7 level", "bar", "Fig. 7: more than 500 steps per trial in the first 100 trials, about 200 after "
                               "100, about 10 after 450", "the paper's step counts on rvq's field"),
    Claim("fig7 after 100", "bar", "Fig. 7: steps per trial fall after the first 100 trials (from > 500 to ~200)",
          "P(a seed's median steps per training trial in trials 101-450 are fewer than a seed's in trials 1-100), "
          "RVQ team, master first"),
    Claim("fig7 after 450", "bar", "Fig. 7: steps per trial fall again after trial 450 (from ~200 to ~10)",
          "P(a seed's median steps per training trial after trial 450 are fewer than a seed's in trials 101-450), "
          "RVQ team, master first"),
    Claim("master first", "bar", "Section V: training must begin with the master (Q-learning) before the team "
                                 "cooperates", PASSES.format(a="the master-first team", b="the team learning from scratch")
          + ", both with rvq's credit remedy"),
    Claim("zero-shot", "bar x1.5", "The trained team carries over to the 1.5x bar: as it is, it beats a fresh team",
          PASSES.format(a="the trained team (zero-shot)", b="a fresh team trained on the long bar")),
    Claim("fine-tuned", "bar x1.5", "Retrained on the 1.5x bar (both robots learning), the team beats a fresh one",
          PASSES.format(a="the retrained team", b="a fresh team trained as long")),
    Claim("retraining", "bar x1.5", "Retraining on the 1.5x bar improves on the team as it is",
          PASSES.format(a="the retrained team", b="the team as it is (zero-shot)")),
)
"""Every claim the report prints, in the report's order."""

Judged = tuple[str, Verdict | NotJudged]
"""What rvq measured, and the claim's verdict or why it has none."""


def section_claims(section: str) -> list[Claim]:
    return [c for c in CLAIMS if c.section == section]


def claims_blocks(section: str, judged: Mapping[str, Judged]) -> list:
    """The section's claims table (claim, judged on, measured, verdict) and one summary line per claim."""
    claims = section_claims(section)
    if set(judged) != {c.key for c in claims}:
        raise ValueError(f"{section}: judged {sorted(judged)}, but its claims are {[c.key for c in claims]}")
    rows = [[c.text, c.judged_on, judged[c.key][0], judged[c.key][1].marked] for c in claims]
    return [("table", ["paper's claim", "judged on", "rvq measured", "verdict"], rows),
            *(("summary", f"{section}: {c.text}: {_said(judged[c.key][1])} ({judged[c.key][0]})") for c in claims)]


def _said(v: Verdict | NotJudged) -> str:
    return v.said if isinstance(v, NotJudged) else v.verdict


def _median(values: Sequence[float | None]) -> str:
    """The median of the seeds that got there, or "-" when none did."""
    median = describe(values)["median"]
    return "-" if median is None else f"{median:g}"


def _successes(summary: dict) -> list[float]:
    return [float(v) for v in summary["final_per_seed"]["greedy_success"]]


def funcmax_claims(successes: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> dict[str, Judged]:
    """``successes``: by eta as the claims write it (``"0.2"``), each seed's 0/1 success of SRRV and of SRV."""
    judged = {}
    for eta, (srrv, srv) in successes.items():
        v = higher(srrv, srv)
        judged[f"funcmax eta={eta}"] = (f"success rate SRRV {np.mean(srrv):.2f}, SRV {np.mean(srv):.2f}; {v.interval}", v)
    return judged


def navigation_claims(rvq: dict, srv: dict, q4: dict, rvq_95: dict, srv_95: dict) -> dict[str, Judged]:
    """The single robot's claims from the summaries of the runs (``*_95``: the Fig. 5 runs of 95 episodes)."""
    steps = {name: s["final_per_seed"]["greedy_steps"] for name, s in
             (("rvq", rvq), ("srv", srv), ("q4", q4), ("rvq_95", rvq_95), ("srv_95", srv_95))}
    shorter, short_95, beats = (fewer(steps["rvq"], steps["srv"]), fewer(steps["rvq_95"], steps["srv_95"]),
                                fewer(steps["rvq"], steps["q4"]))
    earlier = fewer(rvq["first_success"], srv["first_success"])
    med = {k: _median(v) for k, v in steps.items()}
    return {
        "fig4 shorter": (f"SRV {med['srv']}, RVQ {med['rvq']} greedy steps (median; geometric minimum "
                         f"{rvq['optimal_steps']}); {shorter.interval}. "
                         + STEP_LENGTHS.format(length=rvq["optimal_path_length"], steps=rvq["optimal_steps"]), shorter),
        "fig5 shorter": (f"after 95 episodes: SRV {med['srv_95']}, RVQ {med['rvq_95']} greedy steps (median); "
                         f"{short_95.interval}", short_95),
        "smoother": ("the Fig. 4 and Fig. 5 panels below draw every seed's greedy path",
                     NotJudged("the paper gives no measure of smoothness, only the drawn paths")),
        "fewer episodes": (f"first success (median episode): RVQ {rvq['first_success_median']}, SRV "
                           f"{srv['first_success_median']}; {earlier.interval}", earlier),
        "fixed headings": (f"RVQ {med['rvq']} vs q4 {med['q4']} greedy steps (median); {beats.interval}", beats),
    }


def trial_steps(folder: Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Each seed's training trials and their steps, from an output folder's ``episodes.csv``."""
    by_seed: dict[int, tuple[list, list]] = {}
    with (folder / "episodes.csv").open() as f:
        for row in csv.DictReader(f):
            trials, steps = by_seed.setdefault(int(row["seed"]), ([], []))
            trials.append(int(row["episode"]))
            steps.append(float(row["steps"]))
    return {seed: (np.array(t), np.array(s)) for seed, (t, s) in by_seed.items()}


def window_medians(runs: Mapping[int, tuple[np.ndarray, np.ndarray]], lo: int, hi: int) -> list[float]:
    """Each seed's median steps per trial over trials ``lo + 1 .. hi`` (seeds without such trials left out)."""
    out = []
    for trials, steps in runs.values():
        window = steps[(trials > lo) & (trials <= hi)]
        if window.size:
            out.append(float(np.median(window)))
    return out


FIG7_WINDOWS = ((0, 100), (100, 450), (450, 10**9))
"""The paper's Fig. 7 read-outs: trials 1-100, 101-450, after 450."""


def bar_claims(rvq: dict, srv: dict, scratch: dict, windows: Sequence[list[float]]) -> dict[str, Judged]:
    """The bar's claims; ``rvq``, ``srv``: the master-first teams; ``windows``: the RVQ team's
    :func:`window_medians` over ``FIG7_WINDOWS``."""
    passed = {name: [v for v in s["final_per_seed"]["greedy_steps"] if v is not None and np.isfinite(v)]
              for name, s in (("RVQ", rvq), ("SRV", srv))}
    if all(passed.values()):
        tighter = fewer(passed["RVQ"], passed["SRV"])
        trace = (f"greedy steps of the teams that passed (median): RVQ {_median(passed['RVQ'])} "
                 f"({len(passed['RVQ'])} seeds), SRV {_median(passed['SRV'])} ({len(passed['SRV'])}); "
                 f"{tighter.interval}", tighter)
    else:
        none = " or of the ".join(f"{name} team" for name, v in passed.items() if not v)
        trace = ("no trace through the gate to compare",
                 NotJudged(f"no seed of the {none} passed greedily after {rvq['episodes']} trials"))
    team = higher(_successes(rvq), _successes(srv))
    first = higher(_successes(rvq), _successes(scratch))
    levels = "; ".join(f"{name}: " + ("-" if not w else f"{np.median(w):.0f}")
                       for name, w in zip(("trials 1-100", "trials 101-450", "after 450"), windows))
    judged = {
        "fig6 tighter": trace,
        "rvq team": (f"greedy success RVQ {np.mean(_successes(rvq)):.2f}, SRV {np.mean(_successes(srv)):.2f}; "
                     f"{team.interval}", team),
        "fig7 level": (f"median over seeds of each seed's median steps per trial, RVQ team: {levels}",
                       NotJudged(f"the paper gives neither its field nor its step length, so its step counts do not "
                                 f"carry over (here the geometric minimum is {rvq['optimal_steps']} master steps)")),
        "master first": (f"greedy success master first {np.mean(_successes(rvq)):.2f}, from scratch "
                         f"{np.mean(_successes(scratch)):.2f}; {first.interval}", first),
    }
    for key, (early, late), (start, _) in (("fig7 after 100", windows[:2], FIG7_WINDOWS[1]),
                                           ("fig7 after 450", windows[1:], FIG7_WINDOWS[2])):
        if not late:
            judged[key] = ("no trial in the later window",
                           NotJudged(f"this run has {rvq['episodes']} trials per seed, none after trial {start}"))
        else:
            v = fewer(late, early)
            judged[key] = (f"median steps per trial {np.median(early):.0f} before trial {start + 1}, "
                           f"{np.median(late):.0f} after; {v.interval}", v)
    return judged


def transfer_claims(seeds: Sequence[dict]) -> dict[str, Judged]:
    """The 1.5x bar's claims from ``transfer.json``'s per-seed rows (rvq.experiments.transfer)."""
    success = {part: [float(r[part]["greedy_success"]) for r in seeds if part in r]
               for part in ("zero_shot", "fine_tuned", "fresh")}
    names = {"zero_shot": "as it is", "fine_tuned": "retrained", "fresh": "fresh"}
    judged = {}
    for key, (a, b) in {"zero-shot": ("zero_shot", "fresh"), "fine-tuned": ("fine_tuned", "fresh"),
                        "retraining": ("fine_tuned", "zero_shot")}.items():
        if not success[a] or not success[b]:
            judged[key] = ("no team trained on the long bar",
                           NotJudged("the transfer ran no fine-tuning trials, so there is no retrained or fresh team"))
            continue
        v = higher(success[a], success[b])
        judged[key] = (f"greedy success {names[a]} {np.mean(success[a]):.2f}, {names[b]} {np.mean(success[b]):.2f}; "
                       f"{v.interval}", v)
    return judged
