"""Acting: drawing actions from a policy, and the post's fixed policies.

A policy is an action per state, shape ``(n_states,)``, or action probabilities, shape
``(n_states, n_actions)``; ``tdlib.dp.policy_probabilities`` turns either into the latter.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from tdlib.validation import check_in_range, check_index
from tdlib.worlds import ACTION_ARROWS, uniform_index


@register_jitable
def sample_action(probs: np.ndarray, state: int, rng: np.random.Generator) -> int:
    """Draw an action from row ``state`` of ``probs`` (shape ``(n_states, n_actions)``).

    A deterministic row (one action with probability 1) uses no draw, so a deterministic
    policy consumes the generator only for the world's randomness; otherwise one uniform
    draw, inverted through the cumulative probabilities. numba compiles it unchanged.
    """
    n_actions = probs.shape[1]
    for a in range(n_actions):
        if probs[state, a] == 1.0:
            return a
    u = rng.random()
    cumulative = 0.0
    for a in range(n_actions):
        cumulative += probs[state, a]
        if u < cumulative:
            return a
    return n_actions - 1


@register_jitable(inline="always")
def max_value(Q: np.ndarray, state: int, n_actions: int) -> float:
    """``max_a Q(state, a)`` over the state's actions ``0 .. n_actions - 1``, for ``Q`` of
    shape ``(n_states, max_actions)``."""
    best = Q[state, 0]
    for a in range(1, n_actions):
        if Q[state, a] > best:
            best = Q[state, a]
    return best


@register_jitable
def greedy_action(Q: np.ndarray, state: int, n_actions: int, rng: np.random.Generator) -> int:
    """``argmax_a Q(state, a)`` over the state's actions ``0 .. n_actions - 1``, ties
    broken uniformly at random.

    One draw from ``rng`` only when several actions tie for the best, so that no action
    is preferred just for coming first (the original code's ``argmax`` always took it).
    """
    best, best_action, ties = Q[state, 0], 0, 1
    for a in range(1, n_actions):
        if Q[state, a] > best:
            best, best_action, ties = Q[state, a], a, 1
        elif Q[state, a] == best:
            ties += 1
    if ties == 1:
        return best_action
    pick = uniform_index(ties, rng)
    for a in range(n_actions):
        if Q[state, a] == best:
            if pick == 0:
                return a
            pick -= 1
    return best_action


@register_jitable
def epsilon_greedy_action(
    Q: np.ndarray, state: int, n_actions: int, epsilon: float, rng: np.random.Generator
) -> int:
    """With probability epsilon an action drawn uniformly from the state's actions
    ``0 .. n_actions - 1``, else the greedy one.

    One draw decides both: a draw ``u < epsilon`` is uniform on [0, epsilon), so
    ``u / epsilon`` picks the random action. Every one of the ``n_actions`` actions can be
    explored, whatever the current policy prefers (the original code inferred the
    number of actions from the policy's contents). Sutton & Barto 2018, section 5.4.
    """
    if epsilon > 0.0:
        u = rng.random()
        if u < epsilon:
            return min(int(u / epsilon * n_actions), n_actions - 1)
    return greedy_action(Q, state, n_actions, rng)


@register_jitable
def epsilon_soft_action(
    action: int, n_actions: int, epsilon: float, rng: np.random.Generator
) -> int:
    """Follow a fixed ``action`` except, with probability epsilon, a uniform random one
    (how the post's fixed behaviour policy mu explores). One draw when epsilon > 0."""
    if epsilon > 0.0:
        u = rng.random()
        if u < epsilon:
            return min(int(u / epsilon * n_actions), n_actions - 1)
    return action


@register_jitable
def epsilon_greedy_probability(
    Q: np.ndarray, state: int, action: int, n_actions: int, epsilon: float
) -> float:
    """pi(action | state) of the epsilon-greedy policy on ``Q`` over the state's actions
    ``0 .. n_actions - 1``.

    ``epsilon / n_actions`` for every action, plus ``(1 - epsilon) / k`` for each of the k
    actions tied for the best (the random tie-break shares the greedy mass).
    """
    best = max_value(Q, state, n_actions)
    ties = 0
    for a in range(n_actions):
        if Q[state, a] == best:
            ties += 1
    greedy_share = (1.0 - epsilon) / ties if Q[state, action] == best else 0.0
    return epsilon / n_actions + greedy_share


def random_policy(env, actions: tuple[int, ...] | None = None) -> np.ndarray:
    """The uniform random policy over ``actions`` (default: all), as action probabilities
    of shape ``(n_states, n_actions)``; ``random_policy(walk, (LEFT, RIGHT))`` is the random
    walk's policy."""
    actions = tuple(range(env.n_actions)) if actions is None else tuple(actions)
    if not actions or any(a not in range(env.n_actions) for a in actions):
        raise ValueError(
            f"actions must be a non-empty subset of 0..{env.n_actions - 1}, got {actions!r}"
        )
    probs = np.zeros((env.n_states, env.n_actions))
    probs[:, list(actions)] = 1.0 / len(actions)
    return probs


def epsilon_greedy(Q: np.ndarray, state: int, epsilon: float, rng: np.random.Generator) -> int:
    """Choose an action epsilon-greedily on ``Q`` (shape ``(n_states, n_actions)``); ties
    for the best are broken at random. The learner-facing, validated form of
    ``epsilon_greedy_action``, which the engine uses.

    Raises:
        ValueError: for epsilon outside [0, 1] or a state outside the table.
    """
    Q = np.asarray(Q, dtype=float)
    state = check_index("state", state, Q.shape[0])
    return int(epsilon_greedy_action(Q, state, Q.shape[1], check_epsilon(epsilon), rng))


def epsilon_greedy_probabilities(Q: np.ndarray, state: int, epsilon: float) -> np.ndarray:
    """pi(. | state) of the epsilon-greedy policy on ``Q``, shape ``(n_actions,)``:
    ``epsilon / |A|`` each, plus ``1 - epsilon`` shared by the greedy actions."""
    Q = np.asarray(Q, dtype=float)
    state, epsilon = check_index("state", state, Q.shape[0]), check_epsilon(epsilon)
    n = Q.shape[1]
    return np.array([epsilon_greedy_probability(Q, state, a, n, epsilon) for a in range(n)])


def softmax_probabilities(Q: np.ndarray, state: int, temperature: float) -> np.ndarray:
    """Softmax (Boltzmann) action probabilities, shape ``(n_actions,)``:
    ``pi(a | s) = exp(Q(s, a) / T) / sum_b exp(Q(s, b) / T)`` (Sutton & Barto 2018,
    section 2.8 and 13.1). High T: nearly uniform; T -> 0: greedy, ties shared.

    Raises:
        ValueError: for a temperature that is not > 0.
    """
    Q = np.asarray(Q, dtype=float)
    state = check_index("state", state, Q.shape[0])
    temperature = check_in_range(
        "temperature", temperature, 0.0, np.inf, low_open=True, high_open=True
    )
    preferences = (Q[state] - Q[state].max()) / temperature  # shifted: no overflow
    weights = np.exp(preferences)
    return weights / weights.sum()


def softmax_action(Q: np.ndarray, state: int, temperature: float, rng: np.random.Generator) -> int:
    """Draw an action from ``softmax_probabilities``; one draw from ``rng``."""
    probs = softmax_probabilities(Q, state, temperature)
    return int(sample_action(probs[None, :], 0, rng))


def check_epsilon(epsilon: float) -> float:
    """The exploration rate: ``epsilon`` in [0, 1]."""
    return check_in_range("epsilon", epsilon, 0.0, 1.0)


def policy_from_arrows(env, rows: list[str]) -> np.ndarray:
    """A deterministic policy from arrow rows in the grid's layout, top row first.

    ``"^ > v <"`` are the actions; ``*`` (terminal), ``#`` (obstacle) and ``C`` (cliff)
    must stand on the world's terminal, obstacle and cliff cells. Spaces are ignored.

    Returns:
        An action per state, shape ``(n_states,)``; 0 on terminals and the obstacle.
    """
    cells = [c for row in rows for c in row if c != " "]
    if len(cells) != env.n_states:
        raise ValueError(f"arrow map has {len(cells)} cells, the world has {env.n_states}")
    policy = np.zeros(env.n_states, dtype=np.int64)
    for s, c in enumerate(cells):
        expected = (
            "#" if env.obstacle[s] else "C" if env.cliff[s] else "*" if env.terminal[s] else None
        )
        if expected is not None:
            if c != expected:
                raise ValueError(f"cell {env.to_row_col(s)} must be {expected!r}, got {c!r}")
        elif c not in ACTION_ARROWS:
            raise ValueError(f"unknown arrow {c!r}; use one of {ACTION_ARROWS!r}")
        else:
            policy[s] = ACTION_ARROWS.index(c)
    return policy


def optimal_policy(env) -> np.ndarray:
    """The optimal policy of the cleaning-robot world (gamma = 1 or 0.999), as the post
    prints it: ``> > > *`` / ``^ # ^ *`` / ``^ < < <``. Shape ``(n_states,)``."""
    return policy_from_arrows(env, ["> > > *", "^ # ^ *", "^ < < <"])


def exploratory_policy(env) -> np.ndarray:
    """The post's behaviour policy mu for Q-learning in the cleaning-robot world:
    ``> > > *`` / ``^ # ^ *`` / ``^ > ^ <`` (sub-optimal in (2, 1) and (3, 1))."""
    return policy_from_arrows(env, ["> > > *", "^ # ^ *", "^ > ^ <"])


def adversarial_policy(env) -> np.ndarray:
    """The post's adversarial mu, pushing away from the station towards the stairs:
    ``v < v *`` / ``v # > *`` / ``> > > ^``."""
    return policy_from_arrows(env, ["v < v *", "v # > *", "> > > ^"])
