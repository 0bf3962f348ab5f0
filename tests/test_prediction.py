import numpy as np
import pytest

from tdlib import dp
from tdlib.policies import optimal_policy
from tdlib.prediction import episode_from_cells, sample_episode, td0_episode, td0_prediction
from tdlib.worlds import cleaning_robot

POST_EPISODE = [(1, 1), (1, 2), (1, 3), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3)]
# Hand-computed with gamma = 0.9, alpha = 0.1 (REFERENCE.md; k = 5 and 6 derived):
# k5: -0.00436 + 0.1 (-0.04 + 0.9 * 0 + 0.00436) = -0.007924; k6: 0 + 0.1 (-0.04) = -0.004.
POST_UPDATES = [
    ((1, 1), -0.004),
    ((1, 2), -0.004),
    ((1, 3), -0.00436),
    ((1, 2), -0.0079924),
    ((1, 3), -0.007924),
    ((2, 3), -0.004),
    ((3, 3), 0.1),
]


@pytest.fixture
def env():
    return cleaning_robot()


def test_the_posts_worked_episode(env):
    episode = episode_from_cells(env, POST_EPISODE)
    assert episode.terminated and len(episode) == 7
    np.testing.assert_allclose(episode.rewards, [-0.04] * 6 + [1.0])
    U, updates = td0_episode(np.zeros(12), episode, alpha=0.1, gamma=0.9)
    assert [(env.to_cell(u.state), round(u.new_value, 7)) for u in updates] == POST_UPDATES
    assert [u.k for u in updates] == list(range(1, 8))
    assert updates[-1].terminated and not any(u.terminated for u in updates[:-1])
    for u in updates:
        assert u.delta == pytest.approx(u.target - u.old_value)
        assert u.new_value == pytest.approx(u.old_value + 0.1 * u.delta)
    assert U[env.to_state((1, 2))] == pytest.approx(-0.0079924)


def test_td0_episode_does_not_modify_its_input(env):
    U0 = np.zeros(12)
    td0_episode(U0, episode_from_cells(env, POST_EPISODE), 0.1, 0.9)
    assert not U0.any()


@pytest.mark.parametrize(
    ("cells", "message"),
    [
        ([(1, 1), (3, 1)], "no action moves"),
        ([(3, 3), (4, 3), (3, 3)], "terminal"),
        ([(1, 1)], "at least two"),
        ([(1, 1), (2, 2)], "obstacle"),
    ],
)
def test_bad_trajectories_raise(env, cells, message):
    with pytest.raises(ValueError, match=message):
        episode_from_cells(env, cells)


def test_sampled_episodes_are_seeded(env):
    pi = optimal_policy(env)
    a = sample_episode(env, pi, np.random.default_rng(5))
    b = sample_episode(env, pi, np.random.default_rng(5))
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    assert a.terminated and env.terminal[a.states[-1]] and not env.terminal[a.states[:-1]].any()
    assert a.states[0] == env.start_state
    # A sampled episode replays through the same loop as a given one.
    _, updates = td0_episode(np.zeros(12), a, 0.1, 0.9)
    assert [u.state for u in updates] == a.states[:-1].tolist()
    assert [u.action for u in updates] == a.actions.tolist()


def test_truncated_episode_is_not_terminated(env):
    always_left = np.full(12, 3)
    episode = sample_episode(env, always_left, np.random.default_rng(0), max_steps=20)
    assert len(episode) == 20 and not episode.terminated
    _, updates = td0_episode(np.zeros(12), episode, 0.1, 0.9)
    assert not any(u.terminated for u in updates)


def test_td0_prediction_approaches_the_exact_policy_value(env):
    pi = optimal_policy(env)
    U = td0_prediction(
        env,
        pi,
        episodes=20_000,
        alpha=0.01,
        gamma=0.999,
        rng=np.random.default_rng(1),
        exploring_starts=True,
    )
    exact = dp.policy_evaluation(env, pi, 0.999, convention="td")
    error = np.abs(U - exact)[env.nonterminal]
    assert error.max() < 0.1 and error.mean() < 0.04
    assert (U[env.terminal] == 0).all()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"alpha": 2}, r"alpha must be in \(0, 1\], got 2"),
        ({"alpha": 0}, r"alpha must be in \(0, 1\]"),
        ({"gamma": -1}, r"gamma must be in \[0, 1\], got -1"),
        ({"gamma": 1.5}, r"gamma must be in \[0, 1\]"),
        ({"alpha": "fast"}, "alpha must be a number"),
    ],
)
def test_bad_hyperparameters_raise(env, kwargs, message):
    params = {"alpha": 0.1, "gamma": 0.9, **kwargs}
    with pytest.raises(ValueError, match=message):
        td0_episode(np.zeros(12), episode_from_cells(env, POST_EPISODE), **params)
    with pytest.raises(ValueError, match=message):
        td0_prediction(env, optimal_policy(env), episodes=1, rng=np.random.default_rng(0), **params)


def test_bad_episode_count_raises(env):
    with pytest.raises(ValueError, match="episodes must be an integer >= 1, got 0"):
        td0_prediction(
            env, optimal_policy(env), episodes=0, alpha=0.1, gamma=0.9, rng=np.random.default_rng(0)
        )
