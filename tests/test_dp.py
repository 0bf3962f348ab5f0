import numpy as np
import pytest

from tdlib import dp
from tdlib.policies import optimal_policy
from tdlib.worlds import LEFT, cleaning_robot

RN_TABLE = np.array(
    [[0.812, 0.868, 0.918, 1.0], [0.762, 0.0, 0.660, -1.0], [0.705, 0.655, 0.611, 0.388]]
)
TD_VALUES = np.array(
    [[0.8488, 0.9063, 0.9575, 0], [0.7978, 0, 0.6991, 0], [0.7404, 0.6895, 0.6454, 0.4219]]
)


@pytest.fixture
def env():
    return cleaning_robot()


def test_value_iteration_reproduces_russell_norvig(env):
    U = dp.value_iteration(env, 1.0)
    np.testing.assert_array_equal(np.round(U, 3).reshape(3, 4), RN_TABLE)


@pytest.mark.parametrize("gamma", [1.0, 0.999])
def test_optimal_policy(env, gamma):
    pi = dp.greedy_policy(env, dp.value_iteration(env, gamma), gamma)
    assert env.format_policy(pi) == "> > > *\n^ # ^ *\n^ < < <"
    np.testing.assert_array_equal(pi[env.nonterminal], optimal_policy(env)[env.nonterminal])


def test_gamma_09_changes_the_bottom_row(env):
    pi = dp.greedy_policy(env, dp.value_iteration(env, 0.9), 0.9)
    assert env.format_policy(pi).splitlines()[2].split()[1:3] != ["<", "<"]
    assert env.format_policy(pi).splitlines()[:2] == ["> > > *", "^ # ^ *"]


def test_policy_evaluation_of_the_optimal_policy(env):
    pi = optimal_policy(env)
    np.testing.assert_allclose(
        dp.policy_evaluation(env, pi, 1.0), dp.value_iteration(env, 1.0), atol=1e-9
    )
    V = dp.policy_evaluation(env, pi, 0.999, convention="td")
    np.testing.assert_array_equal(np.round(V, 4).reshape(3, 4), TD_VALUES)
    # The two conventions: V = (U - R) / gamma on non-terminal states.
    U = dp.policy_evaluation(env, pi, 0.999)
    np.testing.assert_allclose(dp.to_td_values(env, U, 0.999), V, atol=1e-12)


def test_stochastic_policy_matches_its_deterministic_form(env):
    pi = optimal_policy(env)
    probs = np.eye(4)[pi]
    np.testing.assert_allclose(
        dp.policy_evaluation(env, probs, 0.9), dp.policy_evaluation(env, pi, 0.9)
    )
    uniform = np.full((12, 4), 0.25)
    assert np.all(dp.policy_evaluation(env, uniform, 0.9) <= dp.value_iteration(env, 0.9) + 1e-12)


def test_action_values_back_up_one_step(env):
    V = np.zeros(12)
    V[env.to_state((3, 3))] = 0.5
    Q = dp.action_values(env, V, 0.9)
    s = env.to_state((2, 3))
    # RIGHT from (2,3): 0.8 to (3,3), 0.1 up (wall, stay), 0.1 down (obstacle, stay).
    assert Q[s, 1] == pytest.approx(-0.04 + 0.8 * 0.9 * 0.5)


def test_improper_policy_with_gamma_1_is_rejected(env):
    always_left = np.full(12, LEFT)
    with pytest.raises(ValueError, match="never reaches a terminal"):
        dp.policy_evaluation(env, always_left, 1.0)
    assert np.isfinite(dp.policy_evaluation(env, always_left, 0.9)).all()


@pytest.mark.parametrize(
    ("policy", "message"),
    [
        (np.zeros(11, dtype=int), "shape"),
        (np.full(12, 4), r"actions are in \[0, 3\]"),
        (np.full((12, 4), 0.5), "not a probability distribution"),
        (np.zeros(12), "integer actions"),
    ],
)
def test_bad_policies_raise(env, policy, message):
    with pytest.raises(ValueError, match=message):
        dp.policy_evaluation(env, policy, 0.9)


@pytest.mark.parametrize("gamma", [-1, 1.5])
def test_bad_gamma_raises(env, gamma):
    with pytest.raises(ValueError, match=r"gamma must be in \[0, 1\], got"):
        dp.value_iteration(env, gamma)


def test_unknown_convention_raises(env):
    with pytest.raises(ValueError, match="convention must be one of"):
        dp.value_iteration(env, 0.9, convention="sutton")
