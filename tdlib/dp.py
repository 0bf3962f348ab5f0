"""Dynamic programming on a world's transition table: the exact references the course
compares TD estimates against.

Two conventions for the value of a state, and the functions take ``convention=``:

- ``"utility"`` (default): Russell & Norvig's ``U(s) = R(s) + gamma * max_a sum T U(s')``,
  where ``R(s)`` is the reward of being in ``s`` and a terminal's utility is its reward.
  This is the post's "Utility Matrix".
- ``"td"``: the reward is received on arrival and a terminal is worth 0, which is what
  TD(0) estimates in the post's code: ``V(s) = max_a sum p (r + gamma (1 - done) V(s'))``.
  The two relate by ``U = R + gamma * V`` on non-terminal states.

Sutton & Barto write V for what the post calls U.
"""

from __future__ import annotations

import numpy as np

from tdlib.validation import check_gamma, check_in_range

CONVENTIONS = ("utility", "td")


def action_values(env, V: np.ndarray, gamma: float) -> np.ndarray:
    """One Bellman backup in the ``"td"`` convention.

    ``Q(s, a) = sum_{s'} p(s' | s, a) * (r + gamma * (1 - terminated) * V(s'))``

    Args:
        env: a world with outcome arrays of shape ``(n_states, n_actions, n_outcomes)``.
        V: state values, reward-on-arrival convention, shape ``(n_states,)``.
        gamma: discount factor in [0, 1].

    Returns:
        Q, shape ``(n_states, n_actions)``; rows of terminal and blocked (obstacle, cliff)
        states are 0.
    """
    bootstrap = gamma * (1.0 - env.outcome_terminated) * V[env.outcome_next]
    Q = (env.outcome_prob * (env.outcome_reward + bootstrap)).sum(axis=2)
    Q[~env.nonterminal] = 0.0
    return Q


def value_iteration(
    env,
    gamma: float,
    *,
    convention: str = "utility",
    tol: float = 1e-12,
    max_iterations: int = 100_000,
) -> np.ndarray:
    """Optimal values by value iteration (Sutton & Barto 2018, section 4.4; R&N 17.2).

    Args:
        env: a world (``tdlib.worlds.GridWorld``).
        gamma: discount factor in [0, 1]; with gamma = 1 every optimal policy must reach
            a terminal, as in the 4x3 world.
        convention: ``"utility"`` (terminal = its reward) or ``"td"`` (see the module).
        tol: stop when no value changes by more than this.
        max_iterations: give up (``RuntimeError``) after this many sweeps.

    Returns:
        Values, shape ``(n_states,)``; blocked cells (obstacle, cliff) are 0.
    """
    gamma = check_gamma(gamma)
    _check_convention(convention)
    V = np.zeros(env.n_states)
    for _ in range(max_iterations):
        new = own_actions(env, action_values(env, V, gamma)).max(axis=1)
        new[~env.nonterminal] = 0.0
        if np.max(np.abs(new - V)) < tol:
            return _in_convention(env, new, gamma, convention)
        V = new
    raise RuntimeError(
        f"value iteration did not converge in {max_iterations} sweeps (gamma={gamma})"
    )


def policy_evaluation(
    env, policy: np.ndarray, gamma: float, *, convention: str = "utility"
) -> np.ndarray:
    """Exact value of a fixed policy, by solving the linear Bellman equations.

    ``V = r_pi + gamma * P_pi V`` on the non-terminal states (Sutton & Barto 2018, eq. 4.4).

    Args:
        env: a world.
        policy: an action per state, shape ``(n_states,)``, or action probabilities,
            shape ``(n_states, n_actions)`` (rows of terminals and obstacle are ignored).
        gamma: discount factor in [0, 1].
        convention: ``"utility"`` or ``"td"`` (see the module).

    Returns:
        Values, shape ``(n_states,)``.

    Raises:
        ValueError: for a malformed policy, or when gamma = 1 and the policy can run
            forever without reaching a terminal (its value is then undefined).
    """
    gamma = check_gamma(gamma)
    _check_convention(convention)
    probs = policy_probabilities(env, policy)
    live = np.flatnonzero(env.nonterminal)
    n = env.n_states
    P = np.zeros((n, n))
    r = np.zeros(n)
    for s in live:
        for a in range(env.n_actions):
            for p, nxt, reward, terminated in env.P[s][a]:
                r[s] += probs[s, a] * p * reward
                if not terminated:
                    P[s, nxt] += probs[s, a] * p
    A = np.eye(live.size) - gamma * P[np.ix_(live, live)]
    if np.linalg.matrix_rank(A) < live.size:
        raise ValueError(
            f"with gamma={gamma} this policy's value is undefined: from some state it never "
            "reaches a terminal; use gamma < 1 or a policy that ends episodes"
        )
    V = np.zeros(n)
    V[live] = np.linalg.solve(A, r[live])
    return _in_convention(env, V, gamma, convention)


def horizon_value(env, policy: np.ndarray, horizon: int, gamma: float = 1.0) -> np.ndarray:
    """The expected discounted return of the first ``horizon`` steps under ``policy``, in
    the ``"td"`` convention: ``horizon`` Bellman backups from zero (Sutton & Barto 2018,
    eq. 4.5, stopped after ``horizon`` sweeps).

    An episode cut off after ``horizon`` steps (Gymnasium's ``TimeLimit``: FrozenLake-v1
    stops at 100) earns exactly this; where the only reward is 1 on reaching the goal, it
    is the probability of reaching it in time.

    Args:
        env: a world.
        policy: an action per state, shape ``(n_states,)``, or action probabilities,
            shape ``(n_states, n_actions)``.
        horizon: the number of steps, an integer >= 0.
        gamma: discount factor in [0, 1].

    Returns:
        Values, shape ``(n_states,)`` (0 on terminals).
    """
    gamma = check_gamma(gamma)
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 0:
        raise ValueError(f"horizon must be an integer >= 0, got {horizon!r}")
    probs = policy_probabilities(env, policy)
    V = np.zeros(env.n_states)
    for _ in range(horizon):
        V = (probs * action_values(env, V, gamma)).sum(axis=1)
    return V


def greedy_policy(env, U: np.ndarray, gamma: float, *, convention: str = "utility") -> np.ndarray:
    """The policy that is greedy with respect to ``U``.

    ``pi(s) = argmax_a sum_{s'} p(s' | s, a) (r + gamma (1 - done) V(s'))``; ties go to the
    first action in the order UP, RIGHT, DOWN, LEFT, so the result is deterministic.

    Args:
        env: a world.
        U: values, shape ``(n_states,)``, in ``convention``.
        gamma: discount factor in [0, 1].

    Returns:
        An action per state, shape ``(n_states,)``, int; entries of terminals and the
        obstacle are 0 and mean nothing (use the world's masks).
    """
    gamma = check_gamma(gamma)
    _check_convention(convention)
    V = to_td_values(env, U, gamma) if convention == "utility" else np.asarray(U, dtype=float)
    Q = action_values(env, V, gamma)
    # Round so that floating-point noise does not decide between equal actions.
    policy = own_actions(env, np.round(Q, 12)).argmax(axis=1)
    policy[~env.nonterminal] = 0
    return policy


def own_actions(env, Q: np.ndarray) -> np.ndarray:
    """``Q`` with the actions a state does not have at -inf, for a max or an argmax over
    each state's own actions (``env.action_mask``)."""
    return np.where(env.action_mask, Q, -np.inf)


def policy_probabilities(env, policy: np.ndarray) -> np.ndarray:
    """Action probabilities of ``policy``, shape ``(n_states, n_actions)``.

    Args:
        policy: an action per state, shape ``(n_states,)``, or probabilities, shape
            ``(n_states, n_actions)`` with rows of non-terminal states summing to 1.

    Raises:
        ValueError: for any other shape, actions outside ``[0, n_actions)`` or rows that
            are not probability distributions.
    """
    policy = np.asarray(policy)
    live = env.nonterminal
    if policy.shape == (env.n_states,):
        if not np.issubdtype(policy.dtype, np.integer):
            raise ValueError(
                f"a deterministic policy must hold integer actions, got dtype {policy.dtype}"
            )
        bad = live & ((policy < 0) | (policy >= env.n_actions_at))
        if bad.any():
            s = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"policy[{s}] = {policy[s]} is not an action of state {s}; "
                f"its actions are in [0, {env.n_actions_at[s] - 1}]"
            )
        probs = np.zeros((env.n_states, env.n_actions))
        probs[np.arange(env.n_states), np.clip(policy, 0, env.n_actions - 1)] = 1.0
        return probs
    if policy.shape == (env.n_states, env.n_actions):
        probs = policy.astype(float)
        rows_ok = np.isclose(probs.sum(axis=1), 1.0) & (probs >= 0).all(axis=1)
        if not rows_ok[live].all():
            s = int(np.flatnonzero(live & ~rows_ok)[0])
            raise ValueError(f"policy row {s} = {probs[s]} is not a probability distribution")
        return probs
    raise ValueError(
        f"policy must have shape ({env.n_states},) (an action per state) or "
        f"({env.n_states}, {env.n_actions}) (action probabilities), got {policy.shape}"
    )


def to_td_values(env, U: np.ndarray, gamma: float) -> np.ndarray:
    """Convert utilities (R&N, terminal = reward) to reward-on-arrival values:
    ``V = (U - R) / gamma`` on non-terminal states, 0 on terminals and the obstacle.

    Args:
        U: utilities, shape ``(n_states,)``.
        gamma: discount factor in (0, 1].
    """
    gamma = check_in_range("gamma", gamma, 0.0, 1.0, low_open=True)
    V = (np.asarray(U, dtype=float) - env.cell_reward) / gamma
    V[~env.nonterminal] = 0.0
    return V


def _in_convention(env, V: np.ndarray, gamma: float, convention: str) -> np.ndarray:
    if convention == "td":
        return V
    U = env.cell_reward + gamma * V
    U[env.blocked] = 0.0
    return U


def _check_convention(convention: str) -> None:
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS!r}, got {convention!r}")
