"""Q-learning, eq. (20), the target policy's state value and the command choices, against hand-computed steps."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rvq.units import q_update, row_value
from rvq.units.learner import workspace
from rvq.units.numerics import pairwise_sum
from rvq.units.qlearning import (BOLTZMANN, CELL, EPSILON, FCMAC, GREEDY_TARGET, BEHAVIOUR_TARGET, LMS_STEP,
                                 NORMALISED_STEP, behaviour_command, greedy_command, interpolated_value,
                                 interpolated_values, learn_q, move_q, q_row, q_row_after_learn_q,
                                 reset_greedy_memory)

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)


def params(**fields):
    base = dict(target=GREEDY_TARGET, exploration=EPSILON, epsilon=0.1, temperature=1.0, q_features=FCMAC,
                tilings=1, alpha=0.5, gamma=0.9, q_step=LMS_STEP)
    return SimpleNamespace(**{**base, **fields})


def test_q_update_eq20_hand_computed():
    # (1 - 0.1) * 0.5 + 0.1 * (1.0 + 0.9 * 2.0) = 0.45 + 0.28 = 0.73
    assert q_update(0.5, 1.0, 2.0, alpha=0.1, gamma=0.9) == pytest.approx(0.73)
    # alpha = 1 replaces by the target; alpha = 0 keeps the old value
    assert q_update(0.5, 1.0, 2.0, alpha=1.0, gamma=0.9) == pytest.approx(2.8)
    assert q_update(0.5, 1.0, 2.0, alpha=0.0, gamma=0.9) == 0.5
    # gamma = 0: the reward alone; (0.5) * -1 + 0.5 * 3 = 1
    assert q_update(-1.0, 3.0, 100.0, alpha=0.5, gamma=0.0) == pytest.approx(1.0)


def test_state_value_under_each_target_hand_computed():
    ws = workspace(3, 1, 4, 2)
    row = np.array([1.0, 3.0, 2.0])
    assert row_value(params(), row, ws) == 3.0  # greedy: the maximum
    # behaviour, epsilon 0.3: 0.7 * 3 + 0.3 * mean(1, 3, 2) = 2.1 + 0.6 = 2.7
    assert row_value(params(target=BEHAVIOUR_TARGET, epsilon=0.3), row, ws) == pytest.approx(2.7)
    # behaviour, Boltzmann at temperature 1 / ln 2: weights 2^(Q - 3) = 1/4, 1, 1/2 -> (0.25 + 3 + 1) / 1.75
    p = params(target=BEHAVIOUR_TARGET, exploration=BOLTZMANN, temperature=1.0 / np.log(2.0))
    assert row_value(p, row, ws) == pytest.approx(4.25 / 1.75)


def test_boltzmann_value_does_not_overflow():
    ws = workspace(2, 1, 4, 2)
    p = params(target=BEHAVIOUR_TARGET, exploration=BOLTZMANN, temperature=0.001)
    assert row_value(p, np.array([1000.0, 1001.0]), ws) == pytest.approx(1001.0)


def test_epsilon_greedy_breaks_ties_at_random_and_explores_at_the_rate():
    ws = workspace(4, 1, 4, 2)
    row = np.array([2.0, 2.0, 0.0, 1.0])
    rng = np.random.default_rng(0)
    picks = np.array([behaviour_command(params(epsilon=0.0), rng, row, ws) for _ in range(400)])
    assert set(picks) == {0, 1}  # only the tied maximisers, both of them
    picks = np.array([behaviour_command(params(epsilon=0.4), rng, row, ws) for _ in range(4000)])
    # each non-greedy command gets epsilon / 4 = 0.1 of the choices
    assert abs(np.mean(picks == 2) - 0.1) < 0.02 and abs(np.mean(picks == 3) - 0.1) < 0.02


def test_boltzmann_command_follows_the_weights():
    ws = workspace(2, 1, 4, 2)
    rng = np.random.default_rng(1)
    p = params(exploration=BOLTZMANN, temperature=1.0)
    picks = np.array([behaviour_command(p, rng, np.array([0.0, np.log(3.0)]), ws) for _ in range(4000)])
    assert abs(np.mean(picks == 1) - 0.75) < 0.02  # weights 1 and 3


def test_greedy_command_unsticks_after_a_bump():
    ws = workspace(3, 1, 4, 2)
    reset_greedy_memory(ws)
    obs = np.array([0.1, 0.2])
    row = np.array([1.0, 3.0, 2.0])
    assert greedy_command(row.copy(), obs, ws, True) == 1
    # the same observation again: the greedy step bumped, so the next best is tried
    assert greedy_command(row.copy(), obs, ws, True) == 2
    assert greedy_command(row.copy(), obs, ws, True) == 0
    # every command tried: all but the last are forgotten
    assert greedy_command(row.copy(), obs, ws, True) == 1
    # without the remedy the greedy command repeats
    assert greedy_command(row.copy(), obs, ws, False) == 1
    assert greedy_command(row.copy(), obs, ws, False) == 1


def test_learn_q_on_cells_and_on_memberships_hand_computed():
    ws = workspace(2, 1, 2, 1)
    tables = SimpleNamespace(q=np.array([[1.0, 0.0], [2.0, 4.0], [0.0, 0.0]]))
    idx, w = np.array([0, 1]), np.array([0.75, 0.25])
    next_idx, next_w = np.array([1, 2]), np.array([0.5, 0.5])
    # cells: Q(0, 0) <- 1 + 0.5 (0.5 + 0.9 * max Q(1, .) - 1) = 1 + 0.5 (0.5 + 3.6 - 1) = 2.55
    learn_q(params(q_features=CELL), tables, 0, idx, w, 0, 0.5, 1, next_idx, next_w, False, ws)
    assert tables.q[0, 0] == pytest.approx(2.55)
    # memberships: Q(x, 1) = 0.75 * 0 + 0.25 * 4 = 1; V(x') = max(0.5 Q(1) + 0.5 Q(2)) = max(1, 2) = 2
    # error = 0.5 + 0.9 * 2 - 1 = 1.3; each cell moves by 0.5 * 1.3 * its membership
    learn_q(params(), tables, 0, idx, w, 1, 0.5, 1, next_idx, next_w, False, ws)
    assert tables.q[0, 1] == pytest.approx(0.5 * 1.3 * 0.75)
    assert tables.q[1, 1] == pytest.approx(4.0 + 0.5 * 1.3 * 0.25)
    # a terminal transition has no next value
    learn_q(params(q_features=CELL), tables, 2, idx, w, 0, 1.0, 1, next_idx, next_w, True, ws)
    assert tables.q[2, 0] == pytest.approx(0.5)


def test_normalised_step_moves_q_of_x_by_alpha_times_its_error_hand_computed():
    ws = workspace(2, 1, 2, 1)
    idx, w = np.array([0, 1]), np.array([0.75, 0.25])
    next_idx, next_w = np.array([1, 2]), np.array([0.5, 0.5])
    lms = SimpleNamespace(q=np.array([[1.0, 0.0], [2.0, 4.0], [0.0, 0.0]]))
    normalised = SimpleNamespace(q=lms.q.copy())
    # as above, error = 1.3; sum b^2 = 0.5625 + 0.0625 = 0.625, so each cell moves by 0.5 * 1.3 * b / 0.625
    learn_q(params(q_step=NORMALISED_STEP), normalised, 0, idx, w, 1, 0.5, 1, next_idx, next_w, False, ws)
    assert normalised.q[0, 1] == pytest.approx(0.5 * 1.3 * 0.75 / 0.625)
    assert normalised.q[1, 1] == pytest.approx(4.0 + 0.5 * 1.3 * 0.25 / 0.625)
    # so Q(x, 1) = 0.75 Q(0, 1) + 0.25 Q(1, 1) moved from 1 by alpha * error = 0.65, where LMS moves it by 0.65 * 0.625
    assert 0.75 * normalised.q[0, 1] + 0.25 * normalised.q[1, 1] == pytest.approx(1.0 + 0.65)
    learn_q(params(), lms, 0, idx, w, 1, 0.5, 1, next_idx, next_w, False, ws)
    assert 0.75 * lms.q[0, 1] + 0.25 * lms.q[1, 1] == pytest.approx(1.0 + 0.65 * 0.625)
    # at a centre (one membership of 1) the two steps are the same; on cells the option is unused
    one, other = SimpleNamespace(q=np.zeros((3, 2))), SimpleNamespace(q=np.zeros((3, 2)))
    at_centre = np.array([1.0, 0.0])
    learn_q(params(q_step=NORMALISED_STEP), one, 0, idx, at_centre, 0, 1.0, 1, next_idx, next_w, True, ws)
    learn_q(params(), other, 0, idx, at_centre, 0, 1.0, 1, next_idx, next_w, True, ws)
    assert one.q[0, 0] == other.q[0, 0] == pytest.approx(0.5)
    learn_q(params(q_features=CELL, q_step=NORMALISED_STEP), one, 2, idx, w, 0, 1.0, 1, next_idx, next_w, True, ws)
    assert one.q[2, 0] == pytest.approx(0.5)


def test_interpolated_value_weighs_the_cells_values_eq21():
    ws = workspace(2, 1, 2, 1)
    tables = SimpleNamespace(q=np.array([[1.0, 0.0], [2.0, 4.0]]))
    assert interpolated_value(params(), tables, np.array([0, 1]), np.array([0.75, 0.25]), ws) == pytest.approx(1.75)


@SEEDED
@given(st.data())
def test_interpolated_values_of_two_states_are_each_ones_value_to_the_bit(data):
    # cells shared in place, shared elsewhere, repeated (a hashed table's collision) or not shared
    cells, tilings = data.draw(st.integers(2, 9)), data.draw(st.integers(1, 3))
    n = data.draw(st.sampled_from([1, 2, 4])) * tilings
    q = data.draw(arrays(float, (cells, 5), elements=st.floats(-50, 50) | st.sampled_from([0.0, -0.0, np.nan])))
    tables = SimpleNamespace(q=q)
    picks = [data.draw(arrays(np.int64, n, elements=st.integers(0, cells - 1))) for _ in range(2)]
    weights = [data.draw(arrays(float, n, elements=st.floats(0.01, 1.0) | st.sampled_from([0.0, -0.0])))
               for _ in range(2)]
    ws = workspace(5, 1, n, 2)
    for p in (params(tilings=tilings), params(q_features=CELL, tilings=tilings),
              params(target=BEHAVIOUR_TARGET, exploration=BOLTZMANN, temperature=0.5)):
        pair = interpolated_values(p, tables, picks[0], weights[0], picks[1], weights[1], ws)
        alone = [interpolated_value(p, tables, picks[i], weights[i], ws) for i in range(2)]
        assert np.array(pair).tobytes() == np.array(alone).tobytes()


@SEEDED
@given(st.data())
def test_four_corners_are_valued_as_any_number_of_cells_to_the_bit(data):
    """interpolated_value's straight-line path for a plane's four corners is the general one: each
    cell's value (left in ws.cell_values), weighted, summed left to right from 0.0 (pairwise_sum below 8)."""
    q = data.draw(arrays(float, (6, 5), elements=st.floats(-50, 50) | st.sampled_from([0.0, -0.0, np.nan])))
    cells = data.draw(arrays(np.int64, 4, elements=st.integers(0, 5)))
    weights = data.draw(arrays(float, 4, elements=st.floats(0.0, 1.0) | st.just(-0.0)))
    ws = workspace(5, 1, 4, 2)
    for p in (params(), params(q_features=CELL), params(target=BEHAVIOUR_TARGET, epsilon=0.2)):
        value = interpolated_value(p, SimpleNamespace(q=q), cells, weights, ws)
        values = [row_value(p, q[c], ws) for c in cells]
        expected = 0.0
        for w, v in zip(weights, values):
            expected += w * v
        assert np.float64(value).tobytes() == np.float64(expected).tobytes()
        assert ws.cell_values[:4].tobytes() == np.array(values).tobytes()


def test_four_corners_are_summed_left_to_right_from_zero():
    """A reordered sum of the four corners' terms gives 0.0 here, not 1.0; one not started from 0.0
    keeps the -0.0 of four zero-weight corners. The same holds for the second state of a pair."""
    q = np.array([[1e16, 0.0], [1.0, 0.0], [-1e16, -1e17], [1.0, 0.0], [-2.0, -3.0]])
    ws, tables, corners = workspace(2, 1, 4, 2), SimpleNamespace(q=q), np.arange(4)
    assert interpolated_value(params(), tables, corners, np.ones(4), ws) == 1.0
    zero = interpolated_value(params(), tables, np.array([4, 4, 4, 4]), np.zeros(4), ws)
    assert np.float64(zero).tobytes() == np.float64(0.0).tobytes()
    pair = interpolated_values(params(), tables, np.array([4, 4, 4, 4]), np.zeros(4), corners, np.ones(4), ws)
    assert pair[1] == 1.0
    pair = interpolated_values(params(), tables, corners, np.ones(4), np.array([4, 4, 4, 4]), np.zeros(4), ws)
    assert np.float64(pair[1]).tobytes() == np.float64(0.0).tobytes()


q_rows = arrays(float, st.integers(1, 8), elements=st.floats(-1e3, 1e3, allow_nan=False))


@SEEDED
@given(q_rows, st.floats(0, 1), st.floats(1e-2, 100))
def test_state_values_lie_between_the_rows_extremes(q, epsilon, temperature):
    ws = workspace(q.shape[0], 1, 4, 2)
    for p in (params(), params(target=BEHAVIOUR_TARGET, epsilon=epsilon),
              params(target=BEHAVIOUR_TARGET, exploration=BOLTZMANN, temperature=temperature)):
        value = row_value(p, q, ws)
        assert q.min() - 1e-9 <= value <= q.max() + 1e-9


@SEEDED
@given(st.data())
def test_move_q_spreads_the_error_cell_by_cell_and_the_kept_row_is_the_row_summed_again(data):
    """move_q moves each active cell in turn (a cell met twice, a hash collision, moves twice, the second
    time from where the first left it), for four cells (straight-line) as for any other number; after it,
    q_row_after_learn_q's one column summed again gives the bits of the whole row summed again."""
    n = data.draw(st.sampled_from([1, 2, 3, 4, 5, 8]))
    q = data.draw(arrays(float, (5, 3), elements=st.floats(-50, 50) | st.just(-0.0)))
    cells = data.draw(arrays(np.int64, n, elements=st.integers(0, 4)))
    weights = data.draw(arrays(float, n, elements=st.floats(0.0, 1.0) | st.just(-0.0)))
    command, reward, v_next = data.draw(st.integers(0, 2)), data.draw(st.floats(-5, 5)), data.draw(st.floats(-5, 5))
    p, ws, tables = params(), workspace(3, 1, n, 2), SimpleNamespace(q=q.copy())
    move_q(p, tables, 0, cells, weights, command, reward, p.gamma, v_next, ws)
    expected = q.copy()
    total = pairwise_sum(weights * expected[cells, command], n)  # numpy's order, tests/units/test_numerics.py
    step = p.alpha * ((reward + p.gamma * v_next) - total)
    for c, w in zip(cells, weights):
        expected[c, command] += step * w
    assert tables.q.tobytes() == expected.tobytes()
    q_row(p, SimpleNamespace(q=q), 0, cells, weights, ws)  # the row before the update
    q_row_after_learn_q(tables, cells, weights, command, ws)
    kept = ws.q_row.copy()
    q_row(p, tables, 0, cells, weights, ws)
    assert kept.tobytes() == ws.q_row.tobytes()
