"""One small function per update rule, each written once.

The walk-throughs, the widgets, the episode loops and the fast multi-run engine all call
these functions. They take numpy arrays and scalars only (no classes or dicts), update
the table in place and return the terms a learner wants to see, so numba can compile
them unchanged and the uncompiled call gives the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def td0_update(
    U: np.ndarray,
    state: int,
    reward: float,
    next_state: int,
    terminated: bool,
    alpha: float,
    gamma: float,
) -> tuple[float, float]:
    """TD(0): move ``U(s)`` a step ``alpha`` towards the bootstrapped target.

    ``U(s) <- U(s) + alpha * (r + gamma * U(s') - U(s))``, with ``U(s') = 0`` when the
    transition entered a terminal (Sutton & Barto 2018, eq. 6.2; the post, section TD(0)).

    Args:
        U: utilities, shape ``(n_states,)``, updated in place.
        state: s, the state left.
        reward: r, the reward received on entering ``next_state``.
        next_state: s'.
        terminated: whether s' ended the episode (then nothing is bootstrapped).
        alpha: step size in (0, 1].
        gamma: discount factor in [0, 1].

    Returns:
        ``(target, delta)``: the TD target ``r + gamma * U(s')`` and the TD error
        ``target - U(s)`` (before the update).
    """
    target = reward + gamma * (1.0 - terminated) * U[next_state]
    delta = target - U[state]
    U[state] += alpha * delta
    return target, delta


@dataclass(frozen=True)
class Update:
    """The record of one application of an update rule, for walk-throughs and widgets.

    Attributes:
        k: the update's number in the episode, from 1.
        state, action, reward, next_state, next_action: the transition (actions are
            ``None`` where the rule or the replayed trajectory has none).
        terminated: whether ``next_state`` ended the episode.
        old_value: the updated entry before the update.
        target: the rule's target.
        delta: the TD error, ``target - old_value``.
        new_value: the entry after the update.
        trace: eligibility traces after the update, or ``None`` for rules without them.
    """

    k: int
    state: int
    action: int | None
    reward: float
    next_state: int
    next_action: int | None
    terminated: bool
    old_value: float
    target: float
    delta: float
    new_value: float
    trace: np.ndarray | None = None
