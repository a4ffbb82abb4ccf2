"""Verdicts tied to intervals, and run labels that say which run is which."""

from __future__ import annotations

import math

import pytest

from rvq.report.labels import derive_labels, run_labels
from rvq.report.verdicts import INCONCLUSIVE, NOT_REPRODUCED, REPRODUCED, TOO_FEW, fewer, higher, judge


@pytest.mark.parametrize("low, high, verdict", [
    (0.51, 1.0, REPRODUCED), (0.5, 1.0, INCONCLUSIVE), (0.2, 0.9, INCONCLUSIVE),
    (0.0, 0.5, INCONCLUSIVE), (0.5, 0.5, INCONCLUSIVE), (0.1, 0.4, NOT_REPRODUCED), (0.0, 0.49, NOT_REPRODUCED)])
def test_judge_reads_the_interval_of_the_probability_of_improvement(low, high, verdict):
    assert judge(low, high) == verdict


def test_the_issue_cases_are_no_longer_reproduced():
    # 3.5 against 4.0 episodes over 6 seeds: the medians differ, the seeds overlap
    rvq_first = [2, 3, 3, 4, 5, 9]
    srv_first = [3, 3, 4, 4, 6, 6]
    v = fewer(rvq_first, srv_first)
    assert v.verdict == INCONCLUSIVE and v.low < 0.5 < v.high
    # a tie decides nothing either way: identical agents would otherwise be 'not reproduced' whenever they tie
    tie = fewer([4] * 5, [4] * 5)
    assert (tie.p, tie.low, tie.high, tie.verdict) == (0.5, 0.5, 0.5, INCONCLUSIVE)
    # every seed of b succeeds, 4 of 6 of a: the interval touches 0.5 (resamples of a that all succeed)
    touching = higher([1, 1, 0, 1, 0, 1], [1] * 6)
    assert touching.high == 0.5 and touching.verdict == INCONCLUSIVE


def test_a_clear_difference_is_reproduced_and_its_opposite_is_not():
    fast, slow = [10, 11, 12, 13, 14, 15], [30, 31, 32, 33, 34, 35]
    assert fewer(fast, slow).verdict == REPRODUCED
    assert fewer(slow, fast).verdict == NOT_REPRODUCED
    assert fewer(fast, slow).interval == "P(improvement) 1.00 [1.00, 1.00]"


def test_under_five_seeds_a_side_there_is_the_estimate_and_no_interval_nor_verdict():
    fast, slow = [10, 11, 12, 13, 14], [30, 31, 32, 33, 34]
    assert fewer(fast, slow).verdict == REPRODUCED
    few = fewer(fast[:4], slow)
    assert (few.verdict, few.p) == (TOO_FEW, 1.0) and math.isnan(few.low) and math.isnan(few.high)
    assert few.interval == "P(improvement) 1.00 (no interval under 5 seeds)" and few.marked == f"**{TOO_FEW}**"
    assert higher([1, 1], [0, 0]).verdict == TOO_FEW


def test_a_failed_seed_counts_as_the_worst():
    # one seed of 'a' never got there: it loses to every seed of 'b'
    v = fewer([10, 10, None], [20, 20, 20])
    assert v.p == pytest.approx(2 / 3)


def test_higher_on_success_indicators():
    assert higher([1] * 50, [0] * 50).verdict == REPRODUCED
    assert higher([0] * 9, [1] * 9).verdict == NOT_REPRODUCED
    assert higher([1, 0] * 25, [0, 1] * 25).verdict == INCONCLUSIVE


def test_labels_name_what_differs_among_runs_of_one_kind():
    summaries = [{"agent": "rvq"}, {"agent": "rvq"}, {"agent": "srv"}, {"agent": "q4"}]
    configs = [{"agent": "rvq", "seeds": 5, "rvq.q_features": "fcmac", "srv.srv_alpha": 0.1},
               {"agent": "rvq", "seeds": 5, "rvq.q_features": "cell", "srv.srv_alpha": 0.1},
               {"agent": "srv", "seeds": 5, "rvq.q_features": "fcmac", "srv.srv_alpha": 0.3},
               {"agent": "q4", "seeds": 5, "rvq.q_features": "fcmac", "srv.srv_alpha": 0.1}]
    labels = derive_labels(summaries, configs, ["a", "b", "c", "d"])
    # runs of one kind differ in their own table (the srv.* of rvq runs does not act); kinds differ by name
    assert labels == ["rvq, rvq.q_features=fcmac", "rvq, rvq.q_features=cell", "srv", "q4"]
    two_srv = derive_labels([{"agent": "srv"}, {"agent": "srv"}], [configs[2], {**configs[2], "srv.srv_alpha": 0.1}],
                            ["c", "e"])
    assert two_srv == ["srv, srv.srv_alpha=0.3", "srv, srv.srv_alpha=0.1"]


def test_a_given_label_wins_and_identical_runs_are_told_apart_by_folder():
    same = {"agent": "rvq", "seeds": 5}
    assert derive_labels([{"agent": "rvq", "label": "mine"}, {"agent": "rvq"}], [same, same], ["x", "y"]) == [
        "mine", "rvq"]
    assert derive_labels([{"agent": "rvq"}, {"agent": "rvq"}], [same, same], ["x", "y"]) == ["rvq (x)", "rvq (y)"]


def test_run_labels_reads_config_files_and_checks_the_count(tmp_path):
    from rvq.errors import ConfigError

    one, two = tmp_path / "one", tmp_path / "two"
    for folder, commands in ((one, 4), (two, 8)):
        folder.mkdir()
        (folder / "config.toml").write_text(f'agent = "rvq"\nseeds = 3\n[rvq]\ncommands = {commands}\n')
    summaries = [{"agent": "rvq"}, {"agent": "rvq"}]
    assert run_labels([one, two], summaries) == ["rvq, rvq.commands=4", "rvq, rvq.commands=8"]
    assert run_labels([one, two], summaries, ["four", "eight"]) == ["four", "eight"]
    with pytest.raises(ConfigError, match="one per folder"):
        run_labels([one, two], summaries, ["only one"])
