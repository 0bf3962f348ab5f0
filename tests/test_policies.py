import numpy as np
import pytest

from tdlib.policies import (
    adversarial_policy,
    check_epsilon,
    epsilon_greedy_action,
    epsilon_greedy_probability,
    epsilon_soft_action,
    exploratory_policy,
    greedy_action,
    optimal_policy,
    policy_from_arrows,
)
from tdlib.worlds import cleaning_robot, uniform_index


def frequencies(draw, n=20_000, size=4):
    rng = np.random.default_rng(0)
    return np.bincount([draw(rng) for _ in range(n)], minlength=size) / n


def test_greedy_breaks_ties_at_random_and_draws_only_for_ties():
    Q = np.array([[1.0, 3.0, 3.0, 0.0], [0.0, 0.0, 2.0, 0.0]])
    f = frequencies(lambda rng: greedy_action(Q, 0, 4, rng))
    assert f[0] == f[3] == 0 and abs(f[1] - 0.5) < 0.02
    rng = np.random.default_rng(1)
    assert greedy_action(Q, 1, 4, rng) == 2
    assert rng.random() == np.random.default_rng(1).random()  # no draw was used


def test_epsilon_greedy_explores_every_action():
    Q = np.zeros((1, 4))
    Q[0, 1] = 1.0
    f = frequencies(lambda rng: epsilon_greedy_action(Q, 0, 4, 0.4, rng))
    np.testing.assert_allclose(f, [0.1, 0.7, 0.1, 0.1], atol=0.015)
    assert [epsilon_greedy_probability(Q, 0, a, 4, 0.4) for a in range(4)] == pytest.approx(
        [0.1, 0.7, 0.1, 0.1]
    )


def test_epsilon_greedy_probabilities_share_ties_and_sum_to_one():
    Q = np.array([[1.0, 3.0, 3.0, 0.0]])
    probs = [epsilon_greedy_probability(Q, 0, a, 4, 0.2) for a in range(4)]
    assert probs == pytest.approx([0.05, 0.45, 0.45, 0.05])
    assert sum(probs) == pytest.approx(1.0)


def test_epsilon_soft_follows_mu_and_explores():
    f = frequencies(lambda rng: epsilon_soft_action(3, 4, 0.2, rng))
    np.testing.assert_allclose(f, [0.05, 0.05, 0.05, 0.85], atol=0.015)
    assert frequencies(lambda rng: epsilon_soft_action(2, 4, 0.0, rng))[2] == 1.0


def test_uniform_index_is_uniform():
    np.testing.assert_allclose(frequencies(lambda rng: uniform_index(4, rng)), 0.25, atol=0.015)


@pytest.mark.parametrize("epsilon", [-0.1, 1.5, float("nan")])
def test_bad_epsilon_raises(epsilon):
    with pytest.raises(ValueError, match=r"epsilon must be in \[0, 1\]"):
        check_epsilon(epsilon)


def test_the_posts_fixed_policies():
    env = cleaning_robot()
    assert env.format_policy(optimal_policy(env)) == "> > > *\n^ # ^ *\n^ < < <"
    assert env.format_policy(exploratory_policy(env)) == "> > > *\n^ # ^ *\n^ > ^ <"
    assert env.format_policy(adversarial_policy(env)) == "v < v *\nv # > *\n> > > ^"
    with pytest.raises(ValueError, match="must be '#'"):
        policy_from_arrows(env, ["> > > *", "^ ^ ^ *", "^ < < <"])


def test_random_policy():
    from tdlib.policies import random_policy
    from tdlib.worlds import LEFT, RIGHT

    env = cleaning_robot()
    np.testing.assert_allclose(random_policy(env), 0.25)
    probs = random_policy(env, (LEFT, RIGHT))
    np.testing.assert_allclose(probs[:, [LEFT, RIGHT]], 0.5)
    assert probs.sum() == pytest.approx(12)
    with pytest.raises(ValueError, match="actions must be a non-empty subset"):
        random_policy(env, (4,))


def test_softmax_probabilities_and_the_limit_of_low_temperature():
    from tdlib.policies import softmax_action, softmax_probabilities

    Q = np.array([[1.0, 3.0, 3.0, 0.0]])
    hot = softmax_probabilities(Q, 0, 1e6)
    np.testing.assert_allclose(hot, 0.25, atol=1e-5)
    warm = softmax_probabilities(Q, 0, 1.0)
    np.testing.assert_allclose(warm, np.exp(Q[0]) / np.exp(Q[0]).sum())
    gaps = [
        np.abs(softmax_probabilities(Q, 0, t) - [0, 0.5, 0.5, 0]).max()
        for t in (10, 1, 0.3, 0.1, 0.01)
    ]
    assert all(a > b for a, b in zip(gaps, gaps[1:], strict=False)) and gaps[-1] < 1e-12
    f = frequencies(lambda rng: softmax_action(Q, 0, 1.0, rng))
    np.testing.assert_allclose(f, warm, atol=0.015)
    for bad in (0, -1.0):
        with pytest.raises(ValueError, match=r"temperature must be in \(0, inf\)"):
            softmax_probabilities(Q, 0, bad)


def test_validated_epsilon_greedy():
    from tdlib.policies import epsilon_greedy, epsilon_greedy_probabilities

    Q = np.array([[0.0, 1.0, 0.0, 0.0]])
    np.testing.assert_allclose(epsilon_greedy_probabilities(Q, 0, 0.4), [0.1, 0.7, 0.1, 0.1])
    assert epsilon_greedy(Q, 0, 0.0, np.random.default_rng(0)) == 1
    with pytest.raises(ValueError, match=r"epsilon must be in \[0, 1\], got 1.5"):
        epsilon_greedy(Q, 0, 1.5, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"state must be an integer in \[0, 0\]"):
        epsilon_greedy_probabilities(Q, 3, 0.1)


def test_a_state_with_fewer_actions_is_explored_and_maximised_over_its_own():
    Q = np.array([[1.0, 0.0, 9.0, 9.0]])  # actions 2 and 3 are not the state's
    f = frequencies(lambda rng: epsilon_greedy_action(Q, 0, 2, 0.5, rng))
    np.testing.assert_allclose(f, [0.75, 0.25, 0.0, 0.0], atol=0.015)
    assert greedy_action(Q, 0, 2, np.random.default_rng(0)) == 0
    probs = [epsilon_greedy_probability(Q, 0, a, 2, 0.5) for a in range(2)]
    assert probs == pytest.approx([0.75, 0.25])
