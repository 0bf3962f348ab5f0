"""Episode loops that estimate U for a fixed policy: TD(0), TD(lambda) and Monte Carlo.

A prediction episode is sampled first and learned from second: the policy does not
depend on U, so this gives exactly the numbers of an interleaved loop, and the same
learning loop replays a given trajectory (the post's worked episode) or a sampled one.
The loops (``sample_into``, ``learn_*``, ``prediction_episodes``) take arrays, scalars and
a generator only; ``tdlib.experiments`` compiles ``prediction_episodes`` with numba for
bulk runs, and the walk-throughs call the same functions uncompiled, with a log array
that records every update. The other functions are learner-facing wrappers that
validate their input and build ``Update`` records.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numba.extending import register_jitable

from tdlib.dp import policy_probabilities
from tdlib.policies import sample_action
from tdlib.rules import (
    LOG_FIELDS,
    Update,
    check_algorithm,
    logged_update,
    mc_update,
    td0_update,
    td_lambda_update,
    write_log,
)
from tdlib.validation import (
    all_finite,
    check_alpha,
    check_gamma,
    check_positive_int,
)
from tdlib.worlds import exploring_start, sample_transition

TD0, TD_LAMBDA, MC = 0, 1, 2
ALGORITHMS = {"td0": TD0, "td_lambda": TD_LAMBDA, "mc": MC}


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

    def first(self, k: int) -> Episode:
        """The episode cut after its first ``k`` transitions (terminated only if the cut
        keeps the terminal)."""
        actions = None if self.actions is None else self.actions[:k]
        return Episode(
            self.states[: k + 1], self.rewards[:k], actions, self.terminated and k >= len(self)
        )


@register_jitable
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


@register_jitable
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
        log: shape ``(T, LOG_FIELDS)`` to record each update (columns ``LOG_*``), or zero
            rows to record nothing.
    """
    for t in range(length):
        done = terminated and t == length - 1
        old = U[states[t]]
        target, delta = td0_update(U, states[t], rewards[t], states[t + 1], done, alpha, gamma)
        if log.shape[0] > 0:
            write_log(
                log,
                t,
                states[t],
                -1,
                rewards[t],
                states[t + 1],
                -1,
                done,
                old,
                target,
                delta,
                U[states[t]],
            )


@register_jitable
def learn_td_lambda(
    U: np.ndarray,
    trace: np.ndarray,
    states: np.ndarray,
    rewards: np.ndarray,
    length: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    lam: float,
    kind: int,
    log: np.ndarray,
    trace_log: np.ndarray,
) -> None:
    """Apply TD(lambda) at each transition of one episode; traces start at zero.

    Args:
        U, trace: shape ``(n_states,)``, in place (``trace`` is reset first: the
            original code's missing reset between episodes is a bug).
        states, rewards, length, terminated: the episode.
        alpha, gamma, lam: step size, discount, trace decay.
        kind: trace kind (``tdlib.rules.ACCUMULATING``, ``REPLACING``, ``DUTCH``).
        log: as in ``learn_td0``; ``LOG_OLD`` / ``LOG_NEW`` are U(s_t) before and after.
        trace_log: shape ``(T, n_states)`` for the traces after each update, or zero rows.
    """
    for s in range(trace.shape[0]):
        trace[s] = 0.0
    for t in range(length):
        done = terminated and t == length - 1
        old = U[states[t]]
        target, delta = td_lambda_update(
            U, trace, states[t], rewards[t], states[t + 1], done, alpha, gamma, lam, kind
        )
        if log.shape[0] > 0:
            write_log(
                log,
                t,
                states[t],
                -1,
                rewards[t],
                states[t + 1],
                -1,
                done,
                old,
                target,
                delta,
                U[states[t]],
            )
        if trace_log.shape[0] > 0:
            for s in range(trace.shape[0]):
                trace_log[t, s] = trace[s]


@register_jitable
def learn_mc(
    U: np.ndarray,
    states: np.ndarray,
    rewards: np.ndarray,
    length: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    log: np.ndarray,
) -> None:
    """Constant-alpha every-visit Monte Carlo at the end of one episode.

    The return is accumulated backwards, ``G_t = r_{t+1} + gamma G_{t+1}``, and every
    visit is moved towards its own return, latest first (Sutton & Barto 2018, eq. 6.1).
    A truncated episode's returns lack what would have followed; that is MC's price.

    Args:
        as ``learn_td0``; log row ``k`` records the k-th update, that of ``t = T - 1 - k``.
    """
    ret = 0.0
    for k in range(length):
        t = length - 1 - k
        ret = rewards[t] + gamma * ret
        old = U[states[t]]
        delta = mc_update(U, states[t], ret, alpha)
        if log.shape[0] > 0:
            done = terminated and t == length - 1
            write_log(
                log,
                k,
                states[t],
                -1,
                rewards[t],
                states[t + 1],
                -1,
                done,
                old,
                ret,
                delta,
                U[states[t]],
            )


@register_jitable
def prediction_episodes(
    algorithm: int,
    outcome_prob: np.ndarray,
    outcome_next: np.ndarray,
    outcome_reward: np.ndarray,
    outcome_terminated: np.ndarray,
    probs: np.ndarray,
    starts: np.ndarray,
    alpha: float,
    gamma: float,
    lam: float,
    kind: int,
    first: int,
    last: int,
    record_every: int,
    rng: np.random.Generator,
    U: np.ndarray,
    trace: np.ndarray,
    returns: np.ndarray,
    lengths: np.ndarray,
    history: np.ndarray,
    states: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
    log: np.ndarray,
    trace_log: np.ndarray,
) -> int:
    """Episodes ``first .. last - 1`` of one prediction run (the engine's inner loop).

    Args:
        algorithm: ``TD0``, ``TD_LAMBDA`` or ``MC``.
        outcome_*: the world's outcome arrays, shape ``(n_states, n_actions, n_outcomes)``.
        probs: the policy's action probabilities, shape ``(n_states, n_actions)``.
        starts: the start states to draw from uniformly (one entry: a fixed start, no draw).
        alpha, gamma, lam, kind: the rule's parameters (lam and kind used by TD(lambda)).
        first, last: the episode range; a run is split into such chunks.
        record_every: store U in ``history[(e + 1) // record_every]`` after every
            ``record_every``-th episode e; 0 for never.
        rng: the run's generator.
        U, trace: shape ``(n_states,)``, carried across chunks, in place.
        returns, lengths: shape ``(episodes,)``: each episode's summed reward and steps.
        history: shape ``(n_records, n_states)``.
        states, actions, rewards: episode buffers, shapes ``(max_steps + 1,)``,
            ``(max_steps,)``, ``(max_steps,)``: their length caps each episode.
        log, trace_log: zero-row arrays (bulk runs record nothing).

    Returns:
        The first episode after which U held inf or NaN, or -1.
    """
    for episode in range(first, last):
        start = exploring_start(starts, rng)
        length, terminated = sample_into(
            outcome_prob,
            outcome_next,
            outcome_reward,
            outcome_terminated,
            probs,
            start,
            rng,
            states,
            actions,
            rewards,
        )
        if algorithm == TD0:
            learn_td0(U, states, rewards, length, terminated, alpha, gamma, log)
        elif algorithm == TD_LAMBDA:
            learn_td_lambda(
                U,
                trace,
                states,
                rewards,
                length,
                terminated,
                alpha,
                gamma,
                lam,
                kind,
                log,
                trace_log,
            )
        else:
            learn_mc(U, states, rewards, length, terminated, alpha, gamma, log)
        total = 0.0
        for t in range(length):
            total += rewards[t]
        returns[episode] = total
        lengths[episode] = length
        if not all_finite(U):
            return episode
        if record_every > 0 and (episode + 1) % record_every == 0:
            for s in range(U.shape[0]):
                history[(episode + 1) // record_every, s] = U[s]
    return -1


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
        s0 = int(exploring_start(env.nonterminal_states, rng))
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


def learn_episode(
    U: np.ndarray,
    episode: Episode,
    *,
    alpha: float,
    gamma: float,
    algorithm: str = "td0",
    lam: float | None = None,
    trace: str = "accumulating",
) -> tuple[np.ndarray, list[Update]]:
    """Learn from one episode, recording every update (for walk-throughs and widgets).

    Args:
        U: utilities before the episode, shape ``(n_states,)`` (not modified).
        episode: from ``episode_from_cells`` or ``sample_episode``.
        alpha: step size in (0, 1].
        gamma: discount factor in [0, 1].
        algorithm: ``"td0"``, ``"td_lambda"`` or ``"mc"``.
        lam: trace decay in [0, 1], for ``"td_lambda"`` only.
        trace: ``"accumulating"``, ``"replacing"`` or ``"dutch"``, for ``"td_lambda"``.

    Returns:
        ``(U_after, updates)``: the utilities after the episode and one ``Update`` per
        transition, ``k = 1 .. T`` in the order the updates were made (MC: last first);
        TD(lambda) updates carry the traces after the update, shape ``(n_states,)``.
    """
    code, lam, kind = check_prediction_algorithm(algorithm, lam, trace)
    alpha, gamma = check_alpha(alpha), check_gamma(gamma)
    U = np.array(U, dtype=float)
    T = len(episode)
    log = np.zeros((T, LOG_FIELDS))
    traces = np.zeros((T if code == TD_LAMBDA else 0, U.shape[0]))
    args = (episode.states, episode.rewards, T, episode.terminated, alpha, gamma)
    if code == TD0:
        learn_td0(U, *args, log)
    elif code == TD_LAMBDA:
        learn_td_lambda(U, np.zeros_like(U), *args[:-2], alpha, gamma, lam, kind, log, traces)
    else:
        learn_mc(U, *args, log)
    updates = []
    for k, row in enumerate(log):
        update = logged_update(k + 1, row, traces[k].copy() if code == TD_LAMBDA else None)
        if episode.actions is not None:  # the loops see states only; the episode has actions
            t = T - 1 - k if code == MC else k
            update = replace(update, action=int(episode.actions[t]))
        updates.append(update)
    return U, updates


def check_prediction_algorithm(
    algorithm: str, lam: float | None, trace: str
) -> tuple[int, float, int]:
    """Validate a prediction algorithm's name, lam and trace kind (``rules.check_algorithm``).

    Returns:
        ``(algorithm code, lam as float (0 when unused), trace kind code)``.
    """
    return check_algorithm(algorithm, ALGORITHMS, ("td_lambda",), lam, trace)
