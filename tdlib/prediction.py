"""Episode loops that estimate U for a fixed policy.

A prediction episode is sampled first and learned from second: the policy does not
depend on U, so this gives exactly the numbers of an interleaved loop, and the same
learning loop replays a given trajectory (the post's worked episode) or a sampled one.
The inner loops (``sample_into``, ``learn_td0``) take arrays, scalars and a generator
only, so that numba can compile them; the other functions are the learner-facing
wrappers that validate their input and build records.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tdlib.dp import policy_probabilities
from tdlib.policies import sample_action
from tdlib.rules import Update, td0_update
from tdlib.validation import check_alpha, check_gamma, check_positive_int
from tdlib.worlds import exploring_start, sample_transition

# Columns of a TD(0) log row, written by ``learn_td0``.
LOG_STATE, LOG_REWARD, LOG_NEXT, LOG_TERMINATED, LOG_OLD, LOG_TARGET, LOG_DELTA, LOG_NEW = range(8)
TD0_LOG_FIELDS = 8
NO_LOG = np.zeros((0, TD0_LOG_FIELDS))


@dataclass(frozen=True)
class Episode:
    """A trajectory ``s_0, r_1, s_1, ..., r_T, s_T``.

    Attributes:
        states: ``s_0 .. s_T``, shape ``(T + 1,)``.
        rewards: ``r_1 .. r_T`` (``rewards[t]`` is received on entering ``states[t + 1]``),
            shape ``(T,)``.
        actions: ``a_0 .. a_{T-1}``, shape ``(T,)``, or ``None`` for a trajectory given
            as cells.
        terminated: whether ``s_T`` is terminal (else the episode was truncated).
    """

    states: np.ndarray
    rewards: np.ndarray
    actions: np.ndarray | None
    terminated: bool

    def __len__(self) -> int:
        return len(self.rewards)


def sample_into(
    outcome_prob: np.ndarray,
    outcome_next: np.ndarray,
    outcome_reward: np.ndarray,
    outcome_terminated: np.ndarray,
    probs: np.ndarray,
    start: int,
    rng: np.random.Generator,
    states: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
) -> tuple[int, bool]:
    """Run one episode of the policy ``probs`` from ``start`` into preallocated buffers.

    Args:
        outcome_*: the world's outcome arrays, shape ``(n_states, n_actions, n_outcomes)``.
        probs: action probabilities, shape ``(n_states, n_actions)``.
        start: s_0.
        rng: the generator; one draw per stochastic action, one per transition.
        states: buffer of shape ``(max_steps + 1,)``; ``actions``, ``rewards``: ``(max_steps,)``.

    Returns:
        ``(T, terminated)``: the episode fills ``states[:T + 1]``, ``actions[:T]``,
        ``rewards[:T]``; ``terminated`` is False when it stopped at ``max_steps``.
    """
    max_steps = rewards.shape[0]
    states[0] = start
    for t in range(max_steps):
        action = sample_action(probs, states[t], rng)
        nxt, reward, terminated = sample_transition(
            outcome_prob,
            outcome_next,
            outcome_reward,
            outcome_terminated,
            states[t],
            action,
            rng.random(),
        )
        actions[t] = action
        rewards[t] = reward
        states[t + 1] = nxt
        if terminated:
            return t + 1, True
    return max_steps, False


def learn_td0(
    U: np.ndarray,
    states: np.ndarray,
    rewards: np.ndarray,
    length: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    log: np.ndarray,
) -> None:
    """Apply the TD(0) rule at each transition of one episode, in order.

    Args:
        U: utilities, shape ``(n_states,)``, updated in place.
        states, rewards: the episode (see ``Episode``); only the first ``length``
            transitions are used.
        length: T, the number of transitions.
        terminated: whether the last transition entered a terminal.
        alpha, gamma: step size and discount.
        log: shape ``(T, TD0_LOG_FIELDS)`` to record each update (columns ``LOG_*``), or
            ``NO_LOG`` (zero rows) to record nothing.
    """
    for t in range(length):
        done = terminated and t == length - 1
        old = U[states[t]]
        target, delta = td0_update(U, states[t], rewards[t], states[t + 1], done, alpha, gamma)
        if log.shape[0] > 0:
            log[t, LOG_STATE] = states[t]
            log[t, LOG_REWARD] = rewards[t]
            log[t, LOG_NEXT] = states[t + 1]
            log[t, LOG_TERMINATED] = done
            log[t, LOG_OLD] = old
            log[t, LOG_TARGET] = target
            log[t, LOG_DELTA] = delta
            log[t, LOG_NEW] = U[states[t]]


def episode_from_cells(env, cells: Sequence[tuple[int, int]]) -> Episode:
    """The episode that visits ``cells`` (post coordinates) in order, with the world's
    rewards for entering each cell (for replaying the post's worked example).

    Raises:
        ValueError: for a cell that is not a state, a move no action can make, a step
            out of a terminal, or fewer than two cells.
    """
    if len(cells) < 2:
        raise ValueError(f"cells must list at least two cells (one move), got {len(cells)}")
    states = np.array([env.to_state(c) for c in cells], dtype=np.int64)
    for t in range(len(states) - 1):
        s, nxt = states[t], states[t + 1]
        if env.terminal[s]:
            raise ValueError(f"cells[{t}] = {cells[t]} is terminal; the episode ends there")
        if not any(p > 0 and n == nxt for a in range(env.n_actions) for p, n, _, _ in env.P[s][a]):
            raise ValueError(
                f"no action moves from {cells[t]} to {cells[t + 1]} (cells[{t}] -> cells[{t + 1}])"
            )
    rewards = env.cell_reward[states[1:]].astype(float)
    return Episode(states, rewards, None, bool(env.terminal[states[-1]]))


def sample_episode(
    env,
    policy: np.ndarray,
    rng: np.random.Generator,
    *,
    start: tuple[int, int] | None = None,
    exploring_starts: bool = False,
    max_steps: int = 1000,
) -> Episode:
    """Sample one episode of ``policy`` in ``env``.

    Args:
        env: a world.
        policy: an action per state ``(n_states,)`` or probabilities ``(n_states, n_actions)``.
        rng: the generator (``np.random.default_rng(seed)``).
        start: the first cell; default the world's start, or uniform with
            ``exploring_starts=True``.
        max_steps: cap on the episode length (the post uses 1000).
    """
    probs = policy_probabilities(env, policy)
    max_steps = check_positive_int("max_steps", max_steps)
    if start is not None and exploring_starts:
        raise ValueError("give either start or exploring_starts=True, not both")
    if exploring_starts:
        s0 = exploring_start(env.nonterminal, rng)
    elif start is not None:
        s0 = env.to_state(start)
    else:
        s0 = env.start_state
    states = np.zeros(max_steps + 1, dtype=np.int64)
    actions = np.zeros(max_steps, dtype=np.int64)
    rewards = np.zeros(max_steps)
    length, terminated = sample_into(
        env.outcome_prob,
        env.outcome_next,
        env.outcome_reward,
        env.outcome_terminated,
        probs,
        s0,
        rng,
        states,
        actions,
        rewards,
    )
    return Episode(
        states[: length + 1].copy(), rewards[:length].copy(), actions[:length].copy(), terminated
    )


def td0_episode(
    U: np.ndarray, episode: Episode, alpha: float, gamma: float
) -> tuple[np.ndarray, list[Update]]:
    """TD(0) along one episode, recording every update.

    Args:
        U: utilities before the episode, shape ``(n_states,)`` (not modified).
        episode: from ``episode_from_cells`` or ``sample_episode``.
        alpha: step size in (0, 1].
        gamma: discount factor in [0, 1].

    Returns:
        ``(U_after, updates)``: the utilities after the episode and one ``Update`` per
        transition, ``k = 1 .. T``.
    """
    alpha, gamma = check_alpha(alpha), check_gamma(gamma)
    U = np.array(U, dtype=float)
    T = len(episode)
    log = np.zeros((T, TD0_LOG_FIELDS))
    learn_td0(U, episode.states, episode.rewards, T, episode.terminated, alpha, gamma, log)
    actions = episode.actions
    updates = [
        Update(
            k=t + 1,
            state=int(row[LOG_STATE]),
            action=None if actions is None else int(actions[t]),
            reward=float(row[LOG_REWARD]),
            next_state=int(row[LOG_NEXT]),
            next_action=None,
            terminated=bool(row[LOG_TERMINATED]),
            old_value=float(row[LOG_OLD]),
            target=float(row[LOG_TARGET]),
            delta=float(row[LOG_DELTA]),
            new_value=float(row[LOG_NEW]),
        )
        for t, row in enumerate(log)
    ]
    return U, updates


def td0_prediction(
    env,
    policy: np.ndarray,
    *,
    episodes: int,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
    exploring_starts: bool = False,
    init: float = 0.0,
    max_steps: int = 1000,
) -> np.ndarray:
    """Estimate the utilities of ``policy`` with TD(0) over many episodes.

    Args:
        env: a world.
        policy: an action per state ``(n_states,)`` or probabilities ``(n_states, n_actions)``.
        episodes: number of episodes, >= 1.
        alpha, gamma: step size in (0, 1], discount in [0, 1].
        rng: the generator.
        exploring_starts: start each episode in a uniformly drawn non-terminal state.
        init: initial value of every non-terminal state (terminals stay 0).
        max_steps: cap on each episode's length.

    Returns:
        U, shape ``(n_states,)``, in the reward-on-arrival convention (``tdlib.dp``'s "td").
    """
    probs = policy_probabilities(env, policy)
    alpha, gamma = check_alpha(alpha), check_gamma(gamma)
    episodes = check_positive_int("episodes", episodes)
    max_steps = check_positive_int("max_steps", max_steps)
    U = np.where(env.nonterminal, float(init), 0.0)
    states = np.zeros(max_steps + 1, dtype=np.int64)
    actions = np.zeros(max_steps, dtype=np.int64)
    rewards = np.zeros(max_steps)
    for _ in range(episodes):
        s0 = exploring_start(env.nonterminal, rng) if exploring_starts else env.start_state
        length, terminated = sample_into(
            env.outcome_prob,
            env.outcome_next,
            env.outcome_reward,
            env.outcome_terminated,
            probs,
            s0,
            rng,
            states,
            actions,
            rewards,
        )
        learn_td0(U, states, rewards, length, terminated, alpha, gamma, NO_LOG)
    return U
