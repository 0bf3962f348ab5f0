import numpy as np
import pytest

from tdlib.rules import td0_update


def test_td0_first_update_of_the_worked_episode():
    U = np.zeros(12)
    target, delta = td0_update(U, 8, -0.04, 4, False, 0.1, 0.9)
    assert (target, delta) == pytest.approx((-0.04, -0.04))
    assert U[8] == pytest.approx(-0.004)
    assert np.count_nonzero(U) == 1


def test_td0_bootstraps_on_the_next_state():
    # k = 4 of the post's episode: U(1,2) = -0.004, U(1,3) = -0.00436.
    U = np.zeros(12)
    U[4], U[0] = -0.004, -0.00436
    target, delta = td0_update(U, 4, -0.04, 0, False, 0.1, 0.9)
    assert target == pytest.approx(-0.04 + 0.9 * -0.00436)
    assert delta == pytest.approx(-0.043924 + 0.004)
    assert U[4] == pytest.approx(-0.0079924, abs=1e-15)


def test_td0_does_not_bootstrap_from_a_terminal():
    U = np.zeros(3)
    U[2] = 5.0  # whatever is stored for the terminal must not count
    target, _ = td0_update(U, 1, 1.0, 2, True, 0.5, 0.9)
    assert target == 1.0 and U[1] == 0.5


def test_td0_self_loop_uses_the_old_value():
    U = np.array([1.0])
    td0_update(U, 0, 0.0, 0, False, 0.5, 1.0)
    assert U[0] == 1.0


from tdlib.rules import (  # noqa: E402
    ACCUMULATING,
    DUTCH,
    REPLACING,
    expected_sarsa_update,
    mc_update,
    q_learning_update,
    sarsa_lambda_update,
    sarsa_update,
    td_lambda_update,
    visited_trace,
    watkins_q_lambda_update,
)


def trace_of_x(kind, alpha=0.1):
    """The post's example: state X = 1 visited at steps 2 and 4, gamma * lambda = 0.5."""
    U, trace = np.zeros(3), np.zeros(3)
    visits = [0, 1, 2, 1, 2, 2, 2]
    seen = []
    for t, s in enumerate(visits):
        td_lambda_update(U, trace, s, 0.0, visits[min(t + 1, 6)], False, alpha, 1.0, 0.5, kind)
        seen.append(trace[1])
    return seen


def test_trace_kinds_on_the_posts_example():
    np.testing.assert_allclose(trace_of_x(ACCUMULATING), [0, 1, 0.5, 1.25, 0.625, 0.3125, 0.15625])
    np.testing.assert_allclose(trace_of_x(REPLACING), [0, 1, 0.5, 1.0, 0.5, 0.25, 0.125])
    # dutch: (1 - alpha) * 0.25 + 1 at the second visit.
    np.testing.assert_allclose(trace_of_x(DUTCH), [0, 1, 0.5, 1.225, 0.6125, 0.30625, 0.153125])
    assert visited_trace(0.3, 0.5, DUTCH) == pytest.approx(1.15)


def test_td_lambda_moves_every_state_by_its_trace():
    U = np.array([0.0, 0.0, 2.0])
    trace = np.array([0.0, 1.0, 0.0])  # state 1 was visited last step
    target, delta = td_lambda_update(U, trace, 0, 1.0, 2, False, 0.5, 0.9, 0.8, ACCUMULATING)
    assert target == pytest.approx(1.0 + 0.9 * 2.0) and delta == pytest.approx(2.8)
    np.testing.assert_allclose(trace, [1.0, 0.72, 0.0])
    np.testing.assert_allclose(U, [0.5 * 2.8, 0.5 * 2.8 * 0.72, 2.0])


def test_mc_update():
    U = np.array([0.5])
    assert mc_update(U, 0, 1.5, 0.2) == pytest.approx(1.0)
    assert U[0] == pytest.approx(0.7)


def test_sarsa_bootstraps_on_the_action_taken_and_q_learning_on_the_best():
    Q = np.zeros((2, 4))
    Q[1] = [2.0, 5.0, 0.0, 1.0]
    Q_sarsa, Q_q = Q.copy(), Q.copy()
    target_sarsa, _ = sarsa_update(Q_sarsa, 0, 3, -0.04, 1, 0, False, 0.5, 0.9)
    target_q, _ = q_learning_update(Q_q, 0, 3, -0.04, 1, False, 0.5, 0.9, 4)
    assert target_sarsa == pytest.approx(-0.04 + 0.9 * 2.0)
    assert target_q == pytest.approx(-0.04 + 0.9 * 5.0)
    assert Q_sarsa[0, 3] == pytest.approx(0.5 * target_sarsa)
    assert Q_q[0, 3] == pytest.approx(0.5 * target_q)
    # Entering a terminal: nothing to bootstrap on, whatever is stored there.
    assert sarsa_update(Q.copy(), 0, 0, 1.0, 1, 1, True, 0.5, 0.9)[0] == 1.0
    assert q_learning_update(Q.copy(), 0, 0, 1.0, 1, True, 0.5, 0.9, 4)[0] == 1.0


def test_expected_sarsa_takes_the_epsilon_greedy_expectation():
    Q = np.zeros((2, 4))
    Q[1] = [1.0, 3.0, 3.0, 0.0]  # two greedy actions share 1 - epsilon
    target, _ = expected_sarsa_update(Q.copy(), 0, 0, 0.0, 1, False, 0.5, 1.0, 0.2, 4)
    assert target == pytest.approx(0.05 * 1 + 0.45 * 3 + 0.45 * 3 + 0.05 * 0)
    greedy, _ = expected_sarsa_update(Q.copy(), 0, 0, -0.04, 1, False, 0.5, 0.9, 0.0, 4)
    assert greedy == pytest.approx(
        q_learning_update(Q.copy(), 0, 0, -0.04, 1, False, 0.5, 0.9, 4)[0]
    )


def test_sarsa_lambda_updates_every_traced_pair():
    Q = np.zeros((2, 2))
    Q[1, 1] = 1.0
    trace = np.zeros((2, 2))
    trace[1, 0] = 1.0
    target, delta = sarsa_lambda_update(
        Q, trace, 0, 1, 0.0, 1, 1, False, 0.5, 1.0, 0.5, ACCUMULATING
    )
    assert (target, delta) == (1.0, 1.0)
    np.testing.assert_allclose(trace, [[0, 1], [0.5, 0]])
    np.testing.assert_allclose(Q, [[0, 0.5], [0.25, 1.0]])


def test_watkins_cuts_the_traces_after_an_exploratory_action():
    Q = np.zeros((2, 2))
    Q[1] = [1.0, 0.0]
    explored = np.zeros((2, 2))
    target, _ = watkins_q_lambda_update(
        Q.copy(), explored, 0, 0, 0.0, 1, 1, False, 0.5, 1.0, 0.9, ACCUMULATING, 2
    )
    assert target == 1.0  # Q-learning's target: the max, not the action taken
    assert not explored.any()
    greedy = np.zeros((2, 2))
    watkins_q_lambda_update(
        Q.copy(), greedy, 0, 0, 0.0, 1, 0, False, 0.5, 1.0, 0.9, ACCUMULATING, 2
    )
    assert greedy[0, 0] == 1.0
    # A tie for the best counts as greedy.
    tied = np.zeros((2, 2))
    watkins_q_lambda_update(
        np.zeros((2, 2)), tied, 0, 0, 0.0, 1, 1, False, 0.5, 1.0, 0.9, ACCUMULATING, 2
    )
    assert tied[0, 0] == 1.0
