import numpy as np
import pytest

from tdlib.worlds import DOWN, LEFT, RIGHT, UP, GridWorld, cleaning_robot


@pytest.fixture
def env():
    return cleaning_robot()


def test_cleaning_robot_layout(env):
    assert (env.n_states, env.n_actions, env.n_cols, env.n_rows) == (12, 4, 4, 3)
    assert (UP, RIGHT, DOWN, LEFT) == (0, 1, 2, 3)
    assert env.to_cell(env.start_state) == (1, 1)
    assert [env.to_cell(s) for s in np.flatnonzero(env.terminal)] == [(4, 3), (4, 2)]
    assert env.obstacle.sum() == 1 and env.to_cell(int(np.flatnonzero(env.obstacle)[0])) == (2, 2)
    assert env.cell_reward[env.to_state((4, 3))] == 1.0
    assert env.cell_reward[env.to_state((4, 2))] == -1.0
    assert env.cell_reward[env.to_state((3, 1))] == -0.04
    assert env.nonterminal.sum() == 9


def test_coordinates_round_trip(env):
    for s in np.flatnonzero(~env.obstacle):
        assert env.to_state(env.to_cell(s)) == s
    # The post's code stores [row, col] with row 0 at the top: (x, y) = (col + 1, 3 - row).
    assert env.to_row_col(env.to_state((1, 1))) == (2, 0)
    assert env.to_row_col(env.to_state((4, 3))) == (0, 3)


@pytest.mark.parametrize(
    ("cell", "message"),
    [
        ((5, 1), "off the grid"),
        ((0, 2), "off the grid"),
        ((1, 4), "off the grid"),
        ((2, 2), "obstacle"),
        ((1.5, 1), "pair of integers"),
        ("a1", "pair of integers"),
    ],
)
def test_bad_cells_raise(env, cell, message):
    with pytest.raises(ValueError, match=message):
        env.to_state(cell)


def test_transition_probabilities_sum_to_one(env):
    for s in range(env.n_states):
        for a in range(env.n_actions):
            assert sum(p for p, *_ in env.P[s][a]) == pytest.approx(1.0)
    np.testing.assert_allclose(env.outcome_prob.sum(axis=2), 1.0)


def outcomes(env, cell, action):
    return {
        env.to_cell(n): (round(p, 12), r, t) for p, n, r, t in env.P[env.to_state(cell)][action]
    }


def test_slip_model(env):
    # Open cell: 0.8 ahead, 0.1 to each side.
    assert outcomes(env, (3, 1), UP) == {
        (3, 2): (0.8, -0.04, False),
        (2, 1): (0.1, -0.04, False),
        (4, 1): (0.1, -0.04, False),
    }
    # Into the wall: stay with 0.8 + the side that is also a wall.
    assert outcomes(env, (1, 1), LEFT) == {(1, 1): (0.9, -0.04, False), (1, 2): (0.1, -0.04, False)}
    # Into the obstacle: stay.
    assert outcomes(env, (1, 2), RIGHT) == {
        (1, 2): (0.8, -0.04, False),
        (1, 3): (0.1, -0.04, False),
        (1, 1): (0.1, -0.04, False),
    }
    # Entering terminals pays their reward and ends the episode.
    assert outcomes(env, (3, 3), RIGHT) == {
        (4, 3): (0.8, 1.0, True),
        (3, 3): (0.1, -0.04, False),
        (3, 2): (0.1, -0.04, False),
    }
    assert outcomes(env, (4, 1), UP)[(4, 2)] == (0.8, -1.0, True)


def test_text_map_makes_a_world_in_one_line():
    world = GridWorld(["S.+"], step_reward=-1.0, slip=0.0)
    state, _ = world.reset()
    assert world.step(RIGHT)[:3] == (1, -1.0, False)
    assert world.step(RIGHT)[:3] == (2, 1.0, True)


def test_seeded_episodes_repeat(env):
    def episode(seed):
        env.reset(seed=seed)
        trace, done, truncated = [], False, False
        while not (done or truncated):
            state, reward, done, truncated, _ = env.step(UP)
            trace.append((state, reward))
        return trace

    assert episode(3) == episode(3)
    assert any(episode(3) != episode(s) for s in range(4, 10))


def test_exploring_starts_are_uniform_over_nonterminal_cells(env):
    env.reset(seed=0)
    starts = [env.reset(options={"exploring_starts": True})[0] for _ in range(9000)]
    counts = np.bincount(starts, minlength=env.n_states)
    assert set(np.flatnonzero(counts)) == set(np.flatnonzero(env.nonterminal))
    assert counts[env.nonterminal].min() > 850 and counts[env.nonterminal].max() < 1150


def test_reset_start_option_and_info(env):
    state, info = env.reset(options={"start": (3, 2)})
    assert info == {"cell": (3, 2)} and state == env.to_state((3, 2))
    with pytest.raises(ValueError, match="terminal"):
        env.reset(options={"start": (4, 3)})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"begin": (1, 1)})


@pytest.mark.parametrize("action", [7, -1, 4, "UP", 1.5, True])
def test_unknown_action_raises(env, action):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, 3\]"):
        env.step(action)


def test_step_after_the_episode_ended_raises():
    world = GridWorld(["S+"], slip=0.0)
    with pytest.raises(ValueError, match="before reset"):
        world.step(RIGHT)
    world.reset()
    assert world.step(RIGHT)[2] is True
    with pytest.raises(ValueError, match="after the episode ended"):
        world.step(RIGHT)


def test_truncation_at_max_steps():
    world = GridWorld(["S.+"], slip=0.0, max_steps=3)
    world.reset()
    assert [world.step(LEFT)[3] for _ in range(3)] == [False, False, True]
    with pytest.raises(ValueError, match="after the episode ended"):
        world.step(LEFT)


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        (["S.+", ".."], "equal length"),
        (["S.x+"], "unknown characters"),
        (["..+"], "exactly one start"),
        (["S.S+"], "exactly one start"),
        (["S.."], "at least one terminal"),
        ([], "non-empty"),
        ("S.+", "non-empty list"),
    ],
)
def test_malformed_maps_raise(grid, message):
    with pytest.raises(ValueError, match=message):
        GridWorld(grid)


@pytest.mark.parametrize("slip", [-0.1, 1.0, 2])
def test_bad_slip_raises(slip):
    with pytest.raises(ValueError, match=r"slip must be in \[0, 1\)"):
        GridWorld(["S+"], slip=slip)


def test_text_rendering(env):
    env.reset()
    text = env.render()
    assert text.splitlines()[0].split() == ["y=3", ".", ".", ".", "+"]
    assert text.splitlines()[2].split() == ["y=1", "R", ".", ".", "."]
    assert "x=4" in text.splitlines()[3]
    assert "cleaning robot" in repr(env)


def test_random_walk_table_and_true_values():
    from tdlib import dp
    from tdlib.policies import random_policy
    from tdlib.worlds import random_walk

    walk = random_walk()
    assert walk.n_states == 7 and walk.nonterminal.sum() == 5
    assert walk.to_cell(walk.start_state) == (4, 1)  # C, the middle
    for s in walk.nonterminal_states:
        for a, step in ((LEFT, -1), (RIGHT, 1)):
            (outcome,) = walk.P[s][a]
            assert outcome[:2] == (1.0, s + step)
        assert walk.P[s][UP] == [(1.0, s, 0.0, False)]  # no slipping, no reward for bumping
    assert walk.P[5][RIGHT] == [(1.0, 6, 1.0, True)] and walk.P[1][LEFT] == [(1.0, 0, 0.0, True)]
    policy = random_policy(walk, (LEFT, RIGHT))
    V = dp.policy_evaluation(walk, policy, 1.0, convention="td")
    np.testing.assert_allclose(V[walk.nonterminal], np.arange(1, 6) / 6)
    long_walk = random_walk(19, left_reward=-1.0, right_reward=1.0)
    V = dp.policy_evaluation(
        long_walk, random_policy(long_walk, (LEFT, RIGHT)), 1.0, convention="td"
    )
    np.testing.assert_allclose(V[long_walk.nonterminal], np.linspace(-0.9, 0.9, 19), atol=1e-12)
    with pytest.raises(ValueError, match="n_states must be an integer >= 1"):
        random_walk(0)


def test_cliff_walking_table():
    from tdlib import dp
    from tdlib.worlds import cliff_walking

    cliff = cliff_walking()
    assert (cliff.n_cols, cliff.n_rows) == (12, 4) and cliff.cliff.sum() == 10
    start = cliff.start_state
    assert cliff.to_cell(start) == (1, 1)
    # Stepping into the cliff: -100, back to the start, the episode goes on.
    assert cliff.P[start][RIGHT] == [(1.0, start, -100.0, False)]
    assert cliff.P[cliff.to_state((5, 2))][DOWN] == [(1.0, start, -100.0, False)]
    assert cliff.P[cliff.to_state((12, 2))][DOWN] == [(1.0, cliff.to_state((12, 1)), -1.0, True)]
    assert cliff.P[start][UP] == [(1.0, cliff.to_state((1, 2)), -1.0, False)]
    assert not cliff.nonterminal[cliff.cliff].any()
    with pytest.raises(ValueError, match="cliff cell"):
        cliff.to_state((3, 1))
    V = dp.value_iteration(cliff, 1.0, convention="td")
    assert V[start] == pytest.approx(-13.0)  # up, eleven steps along the edge, down
    cliff.reset(seed=0)
    state, reward, terminated, _, _ = cliff.step(RIGHT)
    assert (state, reward, terminated) == (start, -100.0, False)
    assert "~~~" in cliff.format_values(V) and "C" in cliff.format_policy(
        dp.greedy_policy(cliff, V, 1.0, convention="td")
    )
