"""The verdict rule between identical agents: ties decide nothing, and decisive verdicts stay rare."""

from __future__ import annotations

import json

import pytest

from rvq.report import false_positives as fp
from rvq.report.verdicts import NOT_REPRODUCED, REPRODUCED, fewer, higher


def test_all_ties_give_no_decisive_verdict():
    # every seed of both agents succeeds, or every one fails: P(improvement) is 0.5 in every resample
    assert fp.simulate(lambda rng, n: [1.0] * n, higher, 6, 25) == fp.Rates(0, 0, 25)
    assert fp.simulate(lambda rng, n: [None] * n, fewer, 20, 25) == fp.Rates(0, 0, 25)


def test_a_real_difference_is_decided_both_ways():
    fast, slow = [10, 11, 12, 13, 14, 15], [30, 31, 32, 33, 34, 35]
    assert fp.judge_pairs([(fast, slow)] * 3, fewer) == fp.Rates(3, 0, 3)
    rates = fp.judge_pairs([(slow, fast), (fast, fast)], fewer)
    assert rates == fp.Rates(0, 1, 2) and rates.text(NOT_REPRODUCED) == "50.0% [9.5, 90.5]"


def test_the_first_pairs_of_a_longer_simulation_are_the_shorter_one():
    draw, verdict = fp.CASES["steps, normal (mean 50, sd 5), fewer"]
    seen = []
    fp.simulate(lambda rng, n: seen.append(draw(rng, n)) or seen[-1], verdict, 6, 4, seed=3)
    again = []
    fp.simulate(lambda rng, n: again.append(draw(rng, n)) or again[-1], verdict, 6, 2, seed=3)
    assert again == seen[:4]


def _runs(root, base_seeds, steps, agent="rvq"):
    for base, per_seed in zip(base_seeds, steps):
        folder = root / f"nav-{base}"
        folder.mkdir(parents=True)
        (folder / "config.toml").write_text(f'agent = "{agent}"\nseeds = {len(per_seed)}\nbase_seed = {base}\n')
        (folder / "summary.json").write_text(json.dumps({"final_per_seed": {"greedy_steps": per_seed}}))


def test_runs_are_paired_in_turn_on_their_first_seeds(tmp_path):
    _runs(tmp_path, [1, 2, 3, 4], [[40, 41, None], [42, 43, 44], [45, 46, 47], [48, None, 49]])
    assert fp.run_pairs(tmp_path, 2) == [([40, 41], [42, 43]), ([45, 46], [48, None])]


@pytest.mark.parametrize("argv, message", [
    (["--runs", "{root}", "--seeds", "4", "--repetitions", "1"], "nav-1 has 3 seeds, fewer than 4"),
    (["--runs", "{root}/nav-1", "--repetitions", "1"], "needs at least two"),
    (["--repetitions", "0"], "must be positive")])
def test_bad_runs_or_budgets_are_one_line_errors(tmp_path, capsys, argv, message):
    _runs(tmp_path, [1, 2], [[40, 41, 42], [43, 44, 45]])
    assert fp.main([a.format(root=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rvq: error: ") and message in err and "\n" not in err


def test_runs_of_different_configs_are_refused(tmp_path, capsys):
    _runs(tmp_path / "a", [1], [[40, 41]])
    _runs(tmp_path / "b", [2], [[40, 41]], agent="srv")
    for folder in (tmp_path / "a" / "nav-1", tmp_path / "b" / "nav-2"):
        folder.rename(tmp_path / folder.name)
    assert fp.main(["--runs", str(tmp_path), "--seeds", "2", "--repetitions", "1"]) == 2
    assert "nav-2 differs from nav-1 in more than its base seed" in capsys.readouterr().err


def test_the_table_has_a_row_per_case_and_seed_count(tmp_path, capsys):
    _runs(tmp_path, [1, 2], [[40, 41, 42], [43, 44, 45]])
    assert fp.main(["--repetitions", "3", "--seeds", "2", "3", "--runs", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "| " + " | ".join(fp.HEADER) + " |"
    assert len(lines) == 2 + 2 * len(fp.CASES) + 2
    assert lines[-1].startswith("| `rvq train navigation` runs, plain greedy steps, fewer | 3 | 1 | ")


REPETITIONS = 1000


@pytest.mark.slow
@pytest.mark.parametrize("seeds", [6, 20])
@pytest.mark.parametrize("case", list(fp.CASES))
def test_identical_agents_are_decided_at_most_five_percent_of_the_time(case, seeds):
    draw, verdict = fp.CASES[case]
    rates = fp.simulate(draw, verdict, seeds, REPETITIONS, seed=list(fp.CASES).index(case))
    assert rates.rate(REPRODUCED) <= 0.05 and rates.rate(NOT_REPRODUCED) <= 0.05, rates
