"""Episode loops that improve a policy: SARSA, Expected SARSA, Q-learning, SARSA(lambda)
and Watkins's Q(lambda).

The agent acts epsilon-greedily on its own Q, or, when a fixed behaviour policy mu is
given, follows mu and explores with probability epsilon (the post's Q-learning set-up).
The loops take arrays, scalars and a generator only; ``tdlib.experiments`` compiles
``control_episodes`` with numba for bulk runs, and walk-throughs call ``control_episode``
uncompiled with a log array that records every update.

When the next action is chosen follows Sutton & Barto 2018 (chapter 6): SARSA and the
lambda methods choose a' before the update (they need it for the target or the trace
cut); Q-learning and Expected SARSA choose it after, from the updated Q.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from tdlib.policies import check_epsilon, epsilon_greedy_action, epsilon_soft_action
from tdlib.rules import (
    LOG_FIELDS,
    Update,
    check_algorithm,
    expected_sarsa_update,
    logged_update,
    q_learning_update,
    sarsa_lambda_update,
    sarsa_update,
    watkins_q_lambda_update,
    write_log,
)
from tdlib.validation import check_alpha, check_gamma, check_positive_int
from tdlib.worlds import exploring_start, sample_transition, uniform_index

SARSA, EXPECTED_SARSA, Q_LEARNING, SARSA_LAMBDA, WATKINS_Q_LAMBDA = range(5)
ALGORITHMS = {
    "sarsa": SARSA,
    "expected_sarsa": EXPECTED_SARSA,
    "q_learning": Q_LEARNING,
    "sarsa_lambda": SARSA_LAMBDA,
    "watkins_q_lambda": WATKINS_Q_LAMBDA,
}
LAMBDA_ALGORITHMS = ("sarsa_lambda", "watkins_q_lambda")


@register_jitable
def behave(
    Q: np.ndarray,
    state: int,
    behaviour: np.ndarray,
    use_behaviour: bool,
    epsilon: float,
    rng: np.random.Generator,
) -> int:
    """The action the agent takes in ``state``: epsilon-greedy on Q, or mu's action
    ``behaviour[state]`` with epsilon exploration when ``use_behaviour``."""
    if use_behaviour:
        return epsilon_soft_action(behaviour[state], Q.shape[1], epsilon, rng)
    return epsilon_greedy_action(Q, state, epsilon, rng)


@register_jitable
def control_episode(
    algorithm: int,
    outcome_prob: np.ndarray,
    outcome_next: np.ndarray,
    outcome_reward: np.ndarray,
    outcome_terminated: np.ndarray,
    start: int,
    first_action: int,
    behaviour: np.ndarray,
    use_behaviour: bool,
    alpha: float,
    gamma: float,
    lam: float,
    epsilon: float,
    kind: int,
    max_steps: int,
    rng: np.random.Generator,
    Q: np.ndarray,
    trace: np.ndarray,
    log: np.ndarray,
    trace_log: np.ndarray,
) -> tuple[float, int, bool]:
    """One control episode from ``start``, updating Q after every step.

    Args:
        algorithm: ``SARSA``, ``EXPECTED_SARSA``, ``Q_LEARNING``, ``SARSA_LAMBDA`` or
            ``WATKINS_Q_LAMBDA``.
        outcome_*: the world's outcome arrays, shape ``(n_states, n_actions, n_outcomes)``.
        start: s_0.
        first_action: a_0, or -1 to choose it with the behaviour.
        behaviour: mu, an action per state, shape ``(n_states,)`` (read when ``use_behaviour``).
        alpha, gamma, lam, epsilon, kind: the parameters (lam and kind for the lambda methods).
        max_steps: cap on the episode's length.
        rng: the run's generator.
        Q, trace: shape ``(n_states, n_actions)``, in place; the lambda methods reset
            ``trace`` first.
        log: shape ``(max_steps, LOG_FIELDS)`` to record each update, or zero rows.
        trace_log: shape ``(max_steps, n_states, n_actions)`` for the traces, or zero rows.

    Returns:
        ``(summed reward, steps, finite)``; ``finite`` is False if a TD error became inf
        or NaN (the episode stops there).
    """
    traced = algorithm == SARSA_LAMBDA or algorithm == WATKINS_Q_LAMBDA
    if traced:
        for s in range(trace.shape[0]):
            for a in range(trace.shape[1]):
                trace[s, a] = 0.0
    chooses_first = algorithm == SARSA or traced
    state = start
    action = (
        first_action
        if first_action >= 0
        else behave(Q, state, behaviour, use_behaviour, epsilon, rng)
    )
    total = 0.0
    for t in range(max_steps):
        next_state, reward, done = sample_transition(
            outcome_prob,
            outcome_next,
            outcome_reward,
            outcome_terminated,
            state,
            action,
            rng.random(),
        )
        total += reward
        next_action = 0
        if chooses_first and not done:
            next_action = behave(Q, next_state, behaviour, use_behaviour, epsilon, rng)
        old = Q[state, action]
        if algorithm == SARSA:
            target, delta = sarsa_update(
                Q, state, action, reward, next_state, next_action, done, alpha, gamma
            )
        elif algorithm == EXPECTED_SARSA:
            target, delta = expected_sarsa_update(
                Q, state, action, reward, next_state, done, alpha, gamma, epsilon
            )
        elif algorithm == Q_LEARNING:
            target, delta = q_learning_update(
                Q, state, action, reward, next_state, done, alpha, gamma
            )
        elif algorithm == SARSA_LAMBDA:
            target, delta = sarsa_lambda_update(
                Q,
                trace,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                alpha,
                gamma,
                lam,
                kind,
            )
        else:
            target, delta = watkins_q_lambda_update(
                Q,
                trace,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                alpha,
                gamma,
                lam,
                kind,
            )
        if not chooses_first and not done:
            next_action = behave(Q, next_state, behaviour, use_behaviour, epsilon, rng)
        if log.shape[0] > 0:
            write_log(
                log,
                t,
                state,
                action,
                reward,
                next_state,
                -1 if done else next_action,
                done,
                old,
                target,
                delta,
                Q[state, action],
            )
        if trace_log.shape[0] > 0:
            for s in range(trace.shape[0]):
                for a in range(trace.shape[1]):
                    trace_log[t, s, a] = trace[s, a]
        if not math.isfinite(delta):
            return total, t + 1, False
        if done:
            return total, t + 1, True
        state, action = next_state, next_action
    return total, max_steps, True


@register_jitable
def control_episodes(
    algorithm: int,
    outcome_prob: np.ndarray,
    outcome_next: np.ndarray,
    outcome_reward: np.ndarray,
    outcome_terminated: np.ndarray,
    starts: np.ndarray,
    random_first_action: bool,
    behaviour: np.ndarray,
    use_behaviour: bool,
    alpha: float,
    gamma: float,
    lam: float,
    epsilon: float,
    epsilon_halflife: float,
    kind: int,
    first: int,
    last: int,
    record_every: int,
    rng: np.random.Generator,
    Q: np.ndarray,
    trace: np.ndarray,
    returns: np.ndarray,
    lengths: np.ndarray,
    history: np.ndarray,
    max_steps: int,
    log: np.ndarray,
    trace_log: np.ndarray,
) -> int:
    """Episodes ``first .. last - 1`` of one control run (the engine's inner loop).

    Args:
        starts: start states to draw from uniformly (one entry: a fixed start, no draw).
        random_first_action: draw a_0 uniformly (exploring starts) instead of behaving.
        epsilon_halflife: 0 for a constant epsilon; else episode e explores with
            ``epsilon / (1 + e / epsilon_halflife)``, a GLIE schedule (greedy in the limit,
            with infinite exploration: the sum of the rates diverges).
        record_every: store Q in ``history[(e + 1) // record_every]`` after every
            ``record_every``-th episode e; 0 for never.
        Q, trace: shape ``(n_states, n_actions)``, carried across chunks, in place.
        returns, lengths: shape ``(episodes,)``.
        history: shape ``(n_records, n_states, n_actions)``.
        log, trace_log: zero-row arrays (bulk runs record nothing; walk-throughs call
            ``control_episode`` with real logs).
        the rest: as in ``control_episode``.

    Returns:
        The first episode in which a TD error became inf or NaN, or -1. (A value can
        only become inf through an inf TD error, so checking delta at every step is
        enough.)
    """
    n_actions = Q.shape[1]
    for episode in range(first, last):
        start = exploring_start(starts, rng)
        first_action = uniform_index(n_actions, rng) if random_first_action else -1
        rate = epsilon if epsilon_halflife <= 0.0 else epsilon / (1.0 + episode / epsilon_halflife)
        total, length, finite = control_episode(
            algorithm,
            outcome_prob,
            outcome_next,
            outcome_reward,
            outcome_terminated,
            start,
            first_action,
            behaviour,
            use_behaviour,
            alpha,
            gamma,
            lam,
            rate,
            kind,
            max_steps,
            rng,
            Q,
            trace,
            log,
            trace_log,
        )
        returns[episode] = total
        lengths[episode] = length
        if not finite:
            return episode
        if record_every > 0 and (episode + 1) % record_every == 0:
            record = (episode + 1) // record_every
            for s in range(Q.shape[0]):
                for a in range(n_actions):
                    history[record, s, a] = Q[s, a]
    return -1


def check_control_algorithm(
    algorithm: str, lam: float | None, trace: str
) -> tuple[int, float, int]:
    """Validate a control algorithm's name, lam and trace kind (``rules.check_algorithm``).

    Returns:
        ``(algorithm code, lam as float (0 when unused), trace kind code)``.
    """
    return check_algorithm(algorithm, ALGORITHMS, LAMBDA_ALGORITHMS, lam, trace)


def record_episode(
    env,
    Q: np.ndarray,
    *,
    algorithm: str,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
    epsilon: float = 0.0,
    lam: float | None = None,
    trace: str = "accumulating",
    behaviour: np.ndarray | None = None,
    exploring_starts: bool = False,
    max_steps: int = 1000,
) -> tuple[np.ndarray, list[Update]]:
    """One control episode, recording every update (for walk-throughs and widgets).

    The same ``control_episode`` the engine compiles, run uncompiled with a log.

    Args:
        env: a world.
        Q: action values before the episode, shape ``(n_states, n_actions)`` (not modified).
        algorithm: ``"sarsa"``, ``"expected_sarsa"``, ``"q_learning"``, ``"sarsa_lambda"``
            or ``"watkins_q_lambda"``.
        alpha, gamma, epsilon, lam, trace: as for ``tdlib.experiments.run``.
        rng: the generator; the same generator state gives the same episode, so a
            walk-through can replay its first k steps with ``max_steps=k``.
        behaviour: a fixed behaviour policy mu (an action per state), else epsilon-greedy on Q.
        exploring_starts: uniform first state and first action.
        max_steps: cap on the episode's length.

    Returns:
        ``(Q_after, updates)``: one ``Update`` per step, with the tuple (s, a, r, s', a')
        (``next_action`` is None after a terminal) and, for the lambda methods, the traces
        after the step, shape ``(n_states, n_actions)``.
    """
    code, lam_value, kind = check_control_algorithm(algorithm, lam, trace)
    alpha, gamma, epsilon = check_alpha(alpha), check_gamma(gamma), check_epsilon(epsilon)
    max_steps = check_positive_int("max_steps", max_steps)
    Q = np.array(Q, dtype=float)
    if Q.shape != (env.n_states, env.n_actions):
        raise ValueError(f"Q must have shape ({env.n_states}, {env.n_actions}), got {Q.shape}")
    use_behaviour = behaviour is not None
    mu = np.asarray(behaviour if use_behaviour else np.zeros(env.n_states), dtype=np.int64)
    start = exploring_start(env.start_candidates(exploring_starts), rng)
    first_action = uniform_index(env.n_actions, rng) if exploring_starts else -1
    log = np.zeros((max_steps, LOG_FIELDS))
    traced = algorithm in LAMBDA_ALGORITHMS
    trace_log = np.zeros((max_steps if traced else 0, env.n_states, env.n_actions))
    _, length, _ = control_episode(
        code,
        env.outcome_prob,
        env.outcome_next,
        env.outcome_reward,
        env.outcome_terminated,
        start,
        first_action,
        mu,
        use_behaviour,
        alpha,
        gamma,
        lam_value,
        epsilon,
        kind,
        max_steps,
        rng,
        Q,
        np.zeros_like(Q),
        log,
        trace_log,
    )
    updates = [
        logged_update(t + 1, row, trace_log[t].copy() if traced else None)
        for t, row in enumerate(log[:length])
    ]
    return Q, updates
