"""The SRRV unit: eq. (16) and its two phases."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rvq.units import SRRVState, srrv_sigma, srrv_update

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)

START = SRRVState(mu=0.2, r_max=0.5, v=1.0)


def test_phase1_better_reward_records_and_updates_v():
    # r = 0.9 > r_max = 0.5, action 0.6, alpha = 0.5, beta = 0.25
    # v <- 1.0 + 0.5 * |0.9 - 0.5| - 0.25 * |0.6 - 0.2| = 1.0 + 0.2 - 0.1 = 1.1
    new = srrv_update(START, action=0.6, r=0.9, alpha=0.5, beta=0.25)
    assert new.mu == 0.6
    assert new.r_max == 0.9
    assert new.v == pytest.approx(1.1, abs=1e-12)


def test_phase1_divergence_can_widen_the_search():
    # a far better point: v <- 1.0 + 0.5 * 0.1 - 2.0 * |-0.8 - 0.2| = 1.05 - 2.0 = -0.95
    new = srrv_update(START, action=-0.8, r=0.6, alpha=0.5, beta=2.0)
    assert (new.mu, new.r_max) == (-0.8, 0.6)
    assert new.v == pytest.approx(-0.95, abs=1e-12)
    assert srrv_sigma(new.v) > srrv_sigma(START.v)


def test_phase2_worse_reward_keeps_record_and_grows_v():
    # r = 0.1 < 0.5: v <- 1.0 + 0.5 * |0.1 - 0.5| = 1.2; mu and r_max unchanged
    new = srrv_update(START, action=0.6, r=0.1, alpha=0.5, beta=0.25)
    assert new.mu == 0.2
    assert new.r_max == 0.5
    assert new.v == pytest.approx(1.2, abs=1e-12)
    assert srrv_sigma(new.v) < srrv_sigma(START.v)


def test_equal_reward_goes_to_phase2():
    new = srrv_update(START, action=0.9, r=0.5, alpha=0.5, beta=0.25)
    assert new == SRRVState(0.2, 0.5, 1.0)  # gap 0: nothing moves, in particular mu stays


def test_first_trial_is_recorded_and_leaves_v():
    first = SRRVState(mu=0.0, r_max=-math.inf, v=0.3)
    new = srrv_update(first, action=0.7, r=-5.0, alpha=0.5, beta=0.25)
    assert new == SRRVState(0.7, -5.0, 0.3)
    # a worse second trial is then phase 2: v <- 0.3 + 0.5 * |-6 - -5| = 0.8
    again = srrv_update(new, action=0.1, r=-6.0, alpha=0.5, beta=0.25)
    assert again.mu == 0.7 and again.r_max == -5.0
    assert again.v == pytest.approx(0.8)


def test_r_max_decay_applies_in_phase2_only():
    # phase 2 with decay 0.25: r_max <- 0.5 - 0.25 * (0.5 - 0.1) = 0.4; v <- 1 + 0.5 * 0.4 = 1.2
    new = srrv_update(START, action=0.6, r=0.1, alpha=0.5, beta=0.25, r_max_decay=0.25)
    assert new.r_max == pytest.approx(0.4)
    assert new.mu == 0.2
    assert new.v == pytest.approx(1.2)
    # full decay: r_max becomes r
    assert srrv_update(START, 0.6, 0.1, 0.5, 0.25, r_max_decay=1.0).r_max == pytest.approx(0.1)
    # phase 1 is unaffected by the decay: r_max is the new reward exactly
    better = srrv_update(START, action=0.6, r=0.9, alpha=0.5, beta=0.25, r_max_decay=0.25)
    assert better == srrv_update(START, action=0.6, r=0.9, alpha=0.5, beta=0.25)
    # the first trial too
    first = SRRVState(0.0, -math.inf, 0.0)
    assert srrv_update(first, 0.3, 1.0, 0.5, 0.25, r_max_decay=0.5) == SRRVState(0.3, 1.0, 0.0)


def test_sigma_eq16():
    assert srrv_sigma(0.0) == 0.5
    for v in (-3.0, -0.5, 0.7, 2.0, 10.0):
        assert srrv_sigma(v) == pytest.approx(1.0 - 1.0 / (1.0 + math.exp(-v)), rel=1e-12, abs=1e-15)
    vs = np.linspace(-30, 30, 601)
    sig = np.array([srrv_sigma(v) for v in vs])
    assert np.all(np.diff(sig) < 0)  # strictly decreasing
    assert np.all((sig > 0) & (sig < 1))


def test_sigma_no_overflow_at_extremes():
    hi, lo = srrv_sigma(1000.0), srrv_sigma(-1000.0)
    assert math.isfinite(hi) and 0.0 <= hi < 1e-300
    assert lo == 1.0
    assert srrv_sigma(math.inf) == pytest.approx(0.0, abs=1e-300)


trial = st.tuples(st.floats(-1, 1, allow_nan=False), st.floats(-100, 100, allow_nan=False))


@SEEDED
@given(
    st.floats(-1, 1, allow_nan=False),
    st.floats(-5, 5, allow_nan=False),
    st.lists(trial, min_size=1, max_size=40),
    st.floats(0, 2, allow_nan=False),
    st.floats(0, 2, allow_nan=False),
)
def test_record_property(mu0, v0, trials, alpha, beta):
    state = SRRVState(mu0, -math.inf, v0)
    tried = {mu0}
    best_r = -math.inf
    for action, r in trials:
        new = srrv_update(state, action, r, alpha, beta)
        tried.add(action)
        assert new.r_max >= state.r_max  # the record never decreases without decay
        assert new.mu in tried  # mu is always the initial or a tried action
        best_r = max(best_r, r)
        assert new.r_max == best_r  # and r_max is the best reward seen so far
        # mu is the (first) action that earned the record
        first_best = next(a for a, rr in trials if rr == best_r)
        assert new.mu == first_best
        state = new
