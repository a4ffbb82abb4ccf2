import pytest

from rvq.stats import wilson_interval


def test_wilson_interval_matches_the_score_interval_and_its_bounds():
    low, high = wilson_interval(5, 10)
    assert (round(low, 4), round(high, 4)) == (0.2366, 0.7634)
    assert wilson_interval(0, 10) == (0.0, pytest.approx(0.2775, abs=1e-4))
    assert wilson_interval(10, 10)[1] == 1.0
    low, high = wilson_interval(30, 1000)
    assert (round(low, 4), round(high, 4)) == (0.0211, 0.0425)


@pytest.mark.parametrize("successes, n, message", [(11, 10, r"successes must be an integer in \[0, 10\]"),
                                                     (1, 0, "n must be a positive integer")])
def test_wilson_interval_refuses_impossible_counts(successes, n, message):
    with pytest.raises(ValueError, match=message):
        wilson_interval(successes, n)
