"""Episode loops that improve a policy: SARSA, Expected SARSA, Q-learning, SARSA(lambda),
Watkins's Q(lambda), n-step SARSA and Double Q-learning.

The agent acts epsilon-greedily on its own Q, or, when a fixed behaviour policy mu is
given, follows mu and explores with probability epsilon (the post's Q-learning set-up).
Actions range over each state's own actions (``Outcomes.n_actions``). The loops (marked
``loop``) take the bundles of ``tdlib.algorithms`` (``Hyper``), ``tdlib.worlds``
(``Outcomes``) and this module (``Task``, ``RunState``), scalars and a generator, and
dispatch once, on ``ALGORITHM``. Each algorithm runs in its own copy of them
(``tdlib.algorithms.loops_for``, with ``constants``): ``tdlib.experiments`` compiles the
copy's ``control_episodes`` with numba for bulk runs, and walk-throughs call the copy's
``control_episode`` uncompiled with a log that records every update; a learner's function
can stand in for the algorithm's rule in a copy.

When the next action is chosen is the table's ``chooses_next`` (Sutton & Barto 2018,
chapter 6): SARSA, n-step SARSA and the lambda methods choose a' before the update (they
need it for the target or the trace cut); Q-learning, Expected SARSA and Double
Q-learning choose it after, from the updated Q.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from tdlib.algorithms import (
    BEFORE,
    CONTROL,
    Algorithm,
    Hyper,
    check_hyper,
    check_rule,
    loop,
    loops_for,
)
from tdlib.policies import epsilon_greedy_action, epsilon_soft_action
from tdlib.rules import (
    LOG_FIELDS,
    Log,
    Update,
    double_q_learning_update,
    expected_sarsa_update,
    logged_update,
    n_step_sarsa_update,
    q_learning_update,
    sarsa_lambda_update,
    sarsa_update,
    watkins_q_lambda_update,
    write_log,
)
from tdlib.worlds import Outcomes, check_world, exploring_start, sample_transition, uniform_index

# The algorithm these loops run and what its table entry says: placeholders here; set in
# each algorithm's copy of the loops (tdlib.algorithms.loops_for, from constants()), where
# numba drops every other algorithm's branch.
ALGORITHM: str | None = None
CHOOSES_FIRST = False  # a' is chosen before the update
TRACED = False  # keeps eligibility traces
KEEPS_EPISODE = False  # reads back the episode so far (n-step)


def constants(entry: Algorithm) -> dict[str, object]:
    """The module constants of ``entry``'s copy of the loops, from its table entry."""
    return {
        "ALGORITHM": entry.name,
        "CHOOSES_FIRST": entry.chooses_next == BEFORE,
        "TRACED": entry.traced,
        "KEEPS_EPISODE": "n" in entry.takes,
    }


class Task(NamedTuple):
    """How a control run acts: start states to draw from uniformly, shape ``(n_starts,)``
    (one entry: a fixed start, no draw); whether a_0 is drawn uniformly (exploring
    starts); mu, an action per state, shape ``(n_states,)``, and whether to follow it."""

    starts: np.ndarray
    random_first_action: bool
    behaviour: np.ndarray
    use_behaviour: bool


class RunState(NamedTuple):
    """One control run's arrays, carried across chunks of episodes.

    Attributes:
        rng: the run's generator.
        values: Q, shape ``(n_states, n_actions)`` (Double Q-learning: Q1 + Q2).
        trace: shape ``(n_states, n_actions)``.
        tables: Double Q-learning's Q1 and Q2, shape ``(2, n_states, n_actions)``, else
            ``(0, n_states, n_actions)``.
        returns, lengths: per episode, shape ``(episodes,)``.
        history: shape ``(n_records, n_states, n_actions)``.
        states, actions, rewards: the episode so far, shapes ``(max_steps + 1,)`` twice
            and ``(max_steps,)`` (n-step SARSA reads back up to n steps).
    """

    rng: np.random.Generator
    values: np.ndarray
    trace: np.ndarray
    tables: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    history: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray


def run_state(
    n_states: int,
    n_actions: int,
    max_steps: int,
    rng,
    *,
    double: bool,
    episodes: int = 0,
    n_records: int = 0,
) -> RunState:
    """A ``RunState`` of zeros (``double``: with Double Q-learning's two tables)."""
    table = (n_states, n_actions)
    return RunState(
        rng,
        np.zeros(table),
        np.zeros(table),
        np.zeros((2 if double else 0, *table)),
        np.zeros(episodes, dtype=np.float32),
        np.zeros(episodes, dtype=np.int32),
        np.zeros((n_records, *table)),
        np.zeros(max_steps + 1, dtype=np.int64),
        np.zeros(max_steps + 1, dtype=np.int64),
        np.zeros(max_steps),
    )


@loop(inline="always")
def behave(world: Outcomes, task: Task, Q: np.ndarray, state: int, epsilon: float, rng) -> int:
    """The action the agent takes in ``state``: epsilon-greedy on Q, or mu's action
    ``task.behaviour[state]`` with epsilon exploration when ``task.use_behaviour``; over
    the state's own actions."""
    n_actions = world.n_actions[state]
    if task.use_behaviour:
        return epsilon_soft_action(task.behaviour[state], n_actions, epsilon, rng)
    return epsilon_greedy_action(Q, state, n_actions, epsilon, rng)


@loop(inline="always")
def log_control(
    log: Log,
    k: int,
    state: int,
    action: int,
    reward: float,
    next_state: int,
    next_action: int,
    done: bool,
    old: float,
    target: float,
    delta: float,
    new: float,
    trace: np.ndarray,
) -> None:
    """Record update ``k`` (and the traces after it) in ``log``, if it has rows."""
    if log.rows.shape[0] > 0:
        write_log(
            log.rows,
            k,
            state,
            action,
            reward,
            next_state,
            -1 if done else next_action,
            done,
            old,
            target,
            delta,
            new,
        )
    if log.traces.shape[0] > 0:
        for s in range(trace.shape[0]):
            for a in range(trace.shape[1]):
                log.traces[k, s, a] = trace[s, a]


@loop
def n_step_sarsa_updates(
    hyper: Hyper, run: RunState, log: Log, t: int, done: bool, k: int
) -> tuple[int, bool]:
    """The n-step SARSA updates due after step t (Sutton & Barto 2018, section 7.2).

    Normally the one pair ``tau = t - n + 1`` (if >= 0), bootstrapping on
    ``(S_{t+1}, A_{t+1})``; when the episode ends at t (or is cut there) every pair still
    waiting, ``tau = t - n + 1 .. t``, each with the rewards up to ``R_{t+1}`` (and the
    bootstrapped term only if cut, not ended). With n = 1 this is SARSA's one update.

    Returns:
        ``(k, finite)``: the updates logged so far and whether every TD error was finite.
    """
    Q, states, actions = run.values, run.states, run.actions
    flush = done or t == hyper.max_steps - 1
    last = t if flush else t - hyper.n + 1
    finite = True
    for tau in range(max(t - hyper.n + 1, 0), last + 1):
        s, a = states[tau], actions[tau]
        old = Q[s, a]
        target, delta = n_step_sarsa_update(
            Q,
            s,
            a,
            run.rewards[tau : t + 1],
            states[t + 1],
            actions[t + 1],
            not done,
            hyper.alpha,
            hyper.gamma,
        )
        log_control(
            log,
            k,
            s,
            a,
            run.rewards[tau],
            states[t + 1],
            actions[t + 1],
            done,
            old,
            target,
            delta,
            Q[s, a],
            run.trace,
        )
        k += 1
        finite = finite and math.isfinite(delta)
    return k, finite


@loop(inline="always")
def control_episode(
    world: Outcomes, task: Task, hyper: Hyper, run: RunState, log: Log, episode: int
) -> tuple[float, int, bool]:
    """One control episode, updating Q after every step.

    Args:
        world: the world's outcome table.
        task: starts, exploring starts, the behaviour policy.
        hyper: the hyper-parameters; episode e explores with ``epsilon`` or, with a
            half-life, ``epsilon / (1 + e / epsilon_halflife)`` (a GLIE schedule).
        run: the run's arrays, in place; traces are reset first.
        log: rows ``(max_steps, LOG_FIELDS)`` and traces ``(max_steps, n_states,
            n_actions)`` to record each update, or zero rows.
        episode: the episode's number in the run.

    Returns:
        ``(summed reward, steps, finite)``; ``finite`` is False if a TD error became inf
        or NaN (the episode stops there).
    """
    rng, Q, trace = run.rng, run.values, run.trace
    if TRACED:
        for s in range(trace.shape[0]):
            for a in range(trace.shape[1]):
                trace[s, a] = 0.0
    rate = hyper.epsilon
    if hyper.epsilon_halflife > 0.0:
        rate = hyper.epsilon / (1.0 + episode / hyper.epsilon_halflife)
    chooses_first = CHOOSES_FIRST
    state = exploring_start(task.starts, rng)
    if task.random_first_action:
        action = uniform_index(world.n_actions[state], rng)
    else:
        action = behave(world, task, Q, state, rate, rng)
    run.states[0], run.actions[0] = state, action
    total = 0.0
    k = 0
    for t in range(hyper.max_steps):
        next_state, reward, done = sample_transition(world, state, action, rng)
        n_next = world.n_actions[next_state]
        total += reward
        if KEEPS_EPISODE:
            run.states[t + 1], run.rewards[t] = next_state, reward
        next_action = 0
        if chooses_first and not done:
            next_action = behave(world, task, Q, next_state, rate, rng)
        if KEEPS_EPISODE:
            run.actions[t + 1] = next_action
        table = Q  # the table the update writes (Double Q-learning: one of its two)
        logged = False  # whether the branch logged its own updates (n-step: several)
        old = Q[state, action]
        if ALGORITHM == "sarsa":
            target, delta = sarsa_update(
                Q,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                hyper.alpha,
                hyper.gamma,
            )
        elif ALGORITHM == "expected_sarsa":
            target, delta = expected_sarsa_update(
                Q,
                state,
                action,
                reward,
                next_state,
                done,
                hyper.alpha,
                hyper.gamma,
                rate,
                n_next,
            )
        elif ALGORITHM == "q_learning":
            target, delta = q_learning_update(
                Q,
                state,
                action,
                reward,
                next_state,
                done,
                hyper.alpha,
                hyper.gamma,
                n_next,
            )
        elif ALGORITHM == "sarsa_lambda":
            target, delta = sarsa_lambda_update(
                Q,
                trace,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                hyper.alpha,
                hyper.gamma,
                hyper.lam,
                hyper.kind,
            )
        elif ALGORITHM == "watkins_q_lambda":
            target, delta = watkins_q_lambda_update(
                Q,
                trace,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                hyper.alpha,
                hyper.gamma,
                hyper.lam,
                hyper.kind,
                n_next,
            )
        elif ALGORITHM == "n_step_sarsa":
            k, finite = n_step_sarsa_updates(hyper, run, log, t, done, k)
            logged = True
            if not finite:
                return total, t + 1, False
        elif ALGORITHM == "double_q_learning":
            first_table = rng.random() < 0.5  # the fair coin
            table = run.tables[0] if first_table else run.tables[1]
            other = run.tables[1] if first_table else run.tables[0]
            old = table[state, action]
            target, delta = double_q_learning_update(
                table,
                other,
                state,
                action,
                reward,
                next_state,
                done,
                hyper.alpha,
                hyper.gamma,
                n_next,
                rng,
            )
            Q[state, action] = run.tables[0][state, action] + run.tables[1][state, action]
        else:
            raise ValueError("no control loop for this algorithm")
        if not chooses_first and not done:
            next_action = behave(world, task, Q, next_state, rate, rng)
        if not logged:  # one update, of (s, a)
            log_control(
                log,
                k,
                state,
                action,
                reward,
                next_state,
                next_action,
                done,
                old,
                target,
                delta,
                table[state, action],
                trace,
            )
            k += 1
            if not math.isfinite(delta):
                return total, t + 1, False
        if done:
            return total, t + 1, True
        state, action = next_state, next_action
    return total, hyper.max_steps, True


@loop
def control_episodes(
    world: Outcomes, task: Task, hyper: Hyper, run: RunState, log: Log, first: int, last: int
) -> int:
    """Episodes ``first .. last - 1`` of one control run (the engine's inner loop).

    Args:
        world, task, hyper, run: as ``control_episode``; ``record_every``: store Q
            in ``history[(e + 1) // record_every]`` after every ``record_every``-th
            episode e (0: never).
        log: zero-row arrays (bulk runs record nothing; walk-throughs call
            ``control_episode`` with real logs).
        first, last: the episode range; a run is split into such chunks.

    Returns:
        The first episode in which a TD error became inf or NaN, or -1. (A value can
        only become inf through an inf TD error, so checking delta at every step is
        enough.)
    """
    Q = run.values
    for e in range(first, last):
        total, length, finite = control_episode(world, task, hyper, run, log, e)
        run.returns[e] = total
        run.lengths[e] = length
        if not finite:
            return e
        if hyper.record_every > 0 and (e + 1) % hyper.record_every == 0:
            record = (e + 1) // hyper.record_every
            for s in range(Q.shape[0]):
                for a in range(Q.shape[1]):
                    run.history[record, s, a] = Q[s, a]
    return -1


def record_episode(
    env,
    Q: np.ndarray,
    *,
    algorithm: str,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
    epsilon: float | None = None,
    lam: float | None = None,
    n: int | None = None,
    trace: str | None = None,
    behaviour: np.ndarray | None = None,
    exploring_starts: bool = False,
    max_steps: int = 1000,
    rule: Callable | None = None,
) -> tuple[np.ndarray, list[Update]]:
    """One control episode, recording every update (for walk-throughs and widgets).

    The same ``control_episode`` the engine compiles, run uncompiled with a log.

    Args:
        env: a world.
        Q: action values before the episode, shape ``(n_states, n_actions)`` (not modified).
        algorithm: a control algorithm of ``tdlib.algorithms`` (``"sarsa"``,
            ``"expected_sarsa"``, ``"q_learning"``, ``"sarsa_lambda"``,
            ``"watkins_q_lambda"``, ``"n_step_sarsa"``, ``"double_q_learning"``).
        alpha, gamma, epsilon, lam, n, trace: as for ``tdlib.experiments.run``.
        rng: the generator; the same generator state gives the same episode, so a
            walk-through can replay its first k steps with ``max_steps=k``.
        behaviour: a fixed behaviour policy mu (an action per state), else epsilon-greedy on Q.
        exploring_starts: uniform first state and first action.
        max_steps: cap on the episode's length.
        rule: a function with the signature of the algorithm's rule in ``tdlib.rules``,
            used in its place.

    Returns:
        ``(Q_after, updates)``: one ``Update`` per update, with the tuple (s, a, r, s', a')
        (``next_action`` is None after a terminal) and, for the lambda methods, the traces
        after the step, shape ``(n_states, n_actions)``. Double Q-learning starts both
        tables at Q / 2 and returns their sum.
    """
    env = check_world(env)
    entry, hyper = check_hyper(
        algorithm,
        family=CONTROL,
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        lam=lam,
        n=n,
        trace=trace,
        behaviour=behaviour,
        max_steps=max_steps,
    )
    rule = None if rule is None else check_rule(entry, rule)
    episode_with = loops_for(sys.modules[__name__], entry, rule)["control_episode"]
    Q = np.array(Q, dtype=float)
    if Q.shape != (env.n_states, env.n_actions):
        raise ValueError(f"Q must have shape ({env.n_states}, {env.n_actions}), got {Q.shape}")
    task = control_task(env, behaviour, exploring_starts)
    run = run_state(
        env.n_states,
        env.n_actions,
        hyper.max_steps,
        rng,
        double=entry.tables == 2,
    )
    run.values[:] = Q
    run.tables[:] = Q / 2
    table = (env.n_states, env.n_actions)
    log = Log(
        np.zeros((hyper.max_steps, LOG_FIELDS)),
        np.zeros((hyper.max_steps if entry.traced else 0, *table)),
    )
    _, length, _ = episode_with(env.outcomes, task, hyper, run, log, 0)
    updates = [
        logged_update(t + 1, row, log.traces[t].copy() if entry.traced else None)
        for t, row in enumerate(log.rows[:length])
    ]
    return run.values, updates


def control_task(env, behaviour: np.ndarray | None, exploring_starts: bool) -> Task:
    """The ``Task`` of a control run, with ``behaviour`` (mu, an action per state, each
    one the state has) validated."""
    if behaviour is None:
        return Task(
            env.start_candidates(bool(exploring_starts)),
            bool(exploring_starts),
            np.zeros(env.n_states, dtype=np.int64),
            False,
        )
    mu = np.asarray(behaviour)
    if mu.shape != (env.n_states,) or not np.issubdtype(mu.dtype, np.integer):
        raise ValueError(
            f"behaviour must be an action per state, integers of shape ({env.n_states},), "
            f"got {mu.dtype} of shape {mu.shape}"
        )
    states = env.nonterminal_states
    bad = states[(mu[states] < 0) | (mu[states] >= env.n_actions_at[states])]
    if bad.size:
        s = int(bad[0])
        raise ValueError(
            f"behaviour[{s}] = {mu[s]} is not an action of state {s} "
            f"(it has 0 .. {env.n_actions_at[s] - 1})"
        )
    return Task(
        env.start_candidates(bool(exploring_starts)),
        bool(exploring_starts),
        mu.astype(np.int64),
        True,
    )
