"""Acting: drawing actions from a policy, and the post's fixed policies.

A policy is an action per state, shape ``(n_states,)``, or action probabilities, shape
``(n_states, n_actions)``; ``tdlib.dp.policy_probabilities`` turns either into the latter.
"""

from __future__ import annotations

import numpy as np

from tdlib.worlds import ACTION_ARROWS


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


def policy_from_arrows(env, rows: list[str]) -> np.ndarray:
    """A deterministic policy from arrow rows in the grid's layout, top row first.

    ``"^ > v <"`` are the actions; ``*`` (terminal) and ``#`` (obstacle) must stand on
    the world's terminal and obstacle cells. Spaces are ignored.

    Returns:
        An action per state, shape ``(n_states,)``; 0 on terminals and the obstacle.
    """
    cells = [c for row in rows for c in row if c != " "]
    if len(cells) != env.n_states:
        raise ValueError(f"arrow map has {len(cells)} cells, the world has {env.n_states}")
    policy = np.zeros(env.n_states, dtype=np.int64)
    for s, c in enumerate(cells):
        expected = "#" if env.obstacle[s] else "*" if env.terminal[s] else None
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
