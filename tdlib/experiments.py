"""Many seeded runs at once, fast: the one entry point for bulk experiments.

``run`` drives the episode loops of ``tdlib.prediction`` and ``tdlib.control`` for many
independent runs. The loops are compiled once with numba (``cache=True``); the same
functions run uncompiled with ``compiled=False`` and give the same numbers bit for bit.
Run i draws from its own generator, spawned from ``seed``, so its result does not depend
on how many runs the call has. Independent runs share the machine's cores.

Results are arrays with a leading runs axis. ``episodes_to_policy``, ``rms_error`` and
``mean_band`` are the measures the notebooks report.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import wait as wait_for
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numba
import numpy as np
from tqdm.auto import tqdm

from tdlib import control, prediction
from tdlib.control import check_control_algorithm
from tdlib.dp import policy_probabilities
from tdlib.policies import check_epsilon
from tdlib.prediction import check_prediction_algorithm
from tdlib.rules import LOG_FIELDS
from tdlib.validation import check_alpha, check_gamma, check_in_range, check_positive_int

PREDICTION_ALGORITHMS = tuple(prediction.ALGORITHMS)
CONTROL_ALGORITHMS = tuple(control.ALGORITHMS)
ALGORITHMS = PREDICTION_ALGORITHMS + CONTROL_ALGORITHMS


class DivergenceError(FloatingPointError):
    """The values became inf or NaN (usually: alpha far too large)."""


@dataclass
class Result:
    """What ``run`` measured.

    Attributes:
        algorithm: the algorithm's name.
        values: final U, shape ``(runs, n_states)`` (prediction), or Q, shape
            ``(runs, n_states, n_actions)`` (control).
        returns: summed reward of each episode, shape ``(runs, episodes)``, float32 (the
            post's heaviest experiment has 70 million episodes); NaN for episodes not run
            (after an interrupt).
        lengths: steps of each episode, shape ``(runs, episodes)``, int32; 0 for episodes
            not run.
        steps: total environment steps of the call.
        history: with ``record_every=k``, the values after episodes 0 (initial), k, 2k, ...,
            shape ``(runs, n_records, ...)``; else None.
        record_every: k, or None.
        params: the arguments it ran with (the seed included).
        completed: episodes finished per run, shape ``(runs,)``.
        interrupted: whether a keyboard interrupt stopped it early.
        seconds: wall-clock time of the call.
    """

    algorithm: str
    values: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    steps: int
    history: np.ndarray | None
    record_every: int | None
    params: dict[str, Any]
    completed: np.ndarray
    interrupted: bool
    seconds: float
    env: Any = field(repr=False)

    @property
    def record_episodes(self) -> np.ndarray:
        """Episode number of each history record, shape ``(n_records,)``: 0, k, 2k, ..."""
        return np.arange(self.kept_history().shape[1]) * self.record_every

    def kept_history(self) -> np.ndarray:
        """``history``, or a ValueError saying how to keep one."""
        if self.history is None:
            raise ValueError("this run kept no history; pass record_every=k to run()")
        return self.history


def _cache_dir() -> str:
    """A numba cache folder keyed by tdlib's source: numba's own cache checks only the
    timestamp of the file holding the compiled function, not the rules it calls."""
    source = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        source.update(path.read_bytes())
    name = f"numba-{numba.__version__}-{source.hexdigest()[:16]}"
    for base in (
        Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")),
        Path(tempfile.gettempdir()),
    ):
        folder = base / "tdlib" / name
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(folder, os.W_OK):
            return str(folder)
    return str(folder)


def _compile(function):
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = os.environ.get("NUMBA_CACHE_DIR") or _cache_dir()
    try:
        return numba.njit(cache=True, nogil=True, _nrt=False)(function)
    finally:
        numba.config.CACHE_DIR = previous


_COMPILED = {
    "prediction": _compile(prediction.prediction_episodes),
    "control": _compile(control.control_episodes),
}


def run(
    algorithm: str,
    env,
    *,
    episodes: int,
    runs: int = 1,
    seed: int | None = 0,
    alpha: float,
    gamma: float,
    lam: float | None = None,
    epsilon: float = 0.0,
    epsilon_halflife: float | None = None,
    trace: str = "accumulating",
    policy: np.ndarray | None = None,
    behaviour: np.ndarray | None = None,
    exploring_starts: bool = False,
    init: float | np.ndarray = 0.0,
    max_steps: int = 1000,
    record_every: int | None = None,
    compiled: bool = True,
    workers: int | None = None,
    progress: bool = True,
) -> Result:
    """Run ``algorithm`` on ``env`` for ``runs`` independent seeded runs.

    Args:
        algorithm: prediction ``"td0"``, ``"td_lambda"``, ``"mc"`` (constant-alpha
            every-visit Monte Carlo); control ``"sarsa"``, ``"expected_sarsa"``,
            ``"q_learning"``, ``"sarsa_lambda"``, ``"watkins_q_lambda"``.
        env: a world (``tdlib.worlds.GridWorld``).
        episodes: episodes per run, >= 1.
        runs: independent runs, >= 1.
        seed: run i uses ``np.random.SeedSequence(seed).spawn(runs)[i]``; None draws fresh
            entropy (recorded in ``params["seed"]`` so the call can be repeated).
        alpha: step size in (0, 1].
        gamma: discount in [0, 1].
        lam: trace decay in [0, 1]; required by the lambda algorithms, else None.
        epsilon: exploration rate in [0, 1] (control).
        epsilon_halflife: None for a constant epsilon; else episode e explores with
            ``epsilon / (1 + e / epsilon_halflife)`` (a GLIE schedule, Sutton & Barto
            2018, section 5.4), halving after ``epsilon_halflife`` episodes.
        trace: ``"accumulating"``, ``"replacing"`` or ``"dutch"`` (lambda algorithms).
        policy: the policy to evaluate (prediction): an action per state ``(n_states,)`` or
            action probabilities ``(n_states, n_actions)``.
        behaviour: a fixed behaviour policy mu, an action per state (control); the agent
            follows it with epsilon exploration instead of acting on its own Q.
        exploring_starts: draw each episode's first state uniformly among non-terminal
            states and, for control, its first action uniformly.
        init: initial value of every non-terminal entry (terminals stay 0); or a table to
            continue from, such as an earlier ``Result.values``: shape ``(n_states,)``
            (prediction) or ``(n_states, n_actions)`` (control) for every run, or that
            shape with a leading ``runs`` axis, one table per run. Entries at terminal
            and blocked states must be 0. To continue a run, pass a new ``seed`` as well,
            or the new episodes replay the first ones' random draws.
        max_steps: cap on each episode's length (the post uses 1000).
        record_every: keep the values every k episodes in ``history``.
        compiled: False runs the same loops uncompiled (slow; for tests and reading).
        workers: threads for independent runs (default: all cores).
        progress: show a progress bar when the call takes more than 2 seconds.

    Returns:
        A ``Result``. A keyboard interrupt (Ctrl-C, kernel interrupt) stops every run at
        the end of its current chunk of episodes and returns what was finished, with
        ``interrupted=True`` and a warning.

    Raises:
        ValueError: for an unknown algorithm or an argument outside its range.
        DivergenceError: when the values become inf or NaN, naming the algorithm, the
            run, the episode and the parameters.
    """
    started = time.perf_counter()
    setup = _prepare(
        algorithm,
        env,
        episodes=episodes,
        runs=runs,
        seed=seed,
        alpha=alpha,
        gamma=gamma,
        lam=lam,
        epsilon=epsilon,
        epsilon_halflife=epsilon_halflife,
        trace=trace,
        policy=policy,
        behaviour=behaviour,
        exploring_starts=exploring_starts,
        init=init,
        max_steps=max_steps,
        record_every=record_every,
    )
    family = setup["family"]
    kernel = (
        _COMPILED[family]
        if compiled
        else getattr(prediction if family == "prediction" else control, f"{family}_episodes")
    )
    completed, diverged, interrupted = _execute(
        kernel,
        setup,
        workers=workers if compiled else 1,
        progress=progress,
        chunk=20_000 if compiled else 50,
    )
    params = setup["params"]
    for i, episode in enumerate(diverged):
        if episode >= 0:
            raise DivergenceError(
                f"{algorithm} diverged in run {i}, episode {episode}: a value became inf or NaN "
                f"(alpha={params['alpha']}, gamma={params['gamma']}, lam={params['lam']}, "
                f"epsilon={params['epsilon']}); try a smaller alpha"
            )
    lengths = setup["lengths"]
    returns = setup["returns"]
    for i, done in enumerate(completed):
        returns[i, done:] = np.nan
    if interrupted:
        warnings.warn(
            f"{algorithm} interrupted: {int(completed.sum())} of {runs * episodes} episodes "
            "finished; "
            "the result holds what was finished",
            stacklevel=2,
        )
    return Result(
        algorithm=algorithm,
        values=setup["values"],
        returns=returns,
        lengths=lengths,
        steps=int(lengths.sum()),
        history=setup["history"] if record_every is not None else None,
        record_every=setup["record_every"] or None,
        params=params,
        completed=completed,
        interrupted=interrupted,
        seconds=time.perf_counter() - started,
        env=env,
    )


def initial_values(env, init, runs: int, table_shape: tuple[int, ...]) -> np.ndarray:
    """The tables the runs start from, shape ``(runs, *table_shape)``, from ``run``'s ``init``.

    Args:
        env: the world; its terminal and blocked states' entries are 0.
        init: a number for every non-terminal entry, or a table of shape ``table_shape``
            (the same for every run) or ``(runs, *table_shape)`` (one per run).
        runs: number of runs.
        table_shape: ``(n_states,)`` or ``(n_states, n_actions)``.

    Raises:
        ValueError: for a number outside [-1e9, 1e9], a table of another shape, a
            non-finite entry or a non-zero entry at a terminal or blocked state.
    """
    values = np.zeros((runs, *table_shape))
    if np.ndim(init) == 0:
        values[:, env.nonterminal] = check_in_range("init", init, -1e9, 1e9)
        return values
    table = np.asarray(init, dtype=float)
    if table.shape not in (table_shape, (runs, *table_shape)):
        raise ValueError(
            f"init must be a number or a table of shape {table_shape} or {(runs, *table_shape)} "
            f"(for example an earlier Result.values), got shape {table.shape}"
        )
    if not np.isfinite(table).all():
        raise ValueError("init must be finite everywhere; the table holds inf or NaN")
    if table.reshape(-1, *table_shape)[:, ~env.nonterminal].any():
        raise ValueError(
            "init must be 0 at the terminal and blocked (obstacle, cliff) states, "
            "which are never updated"
        )
    values[:] = table
    return values


def _prepare(algorithm: str, env, **kw) -> dict[str, Any]:
    """Validate ``run``'s arguments and allocate every array the loops write."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {list(ALGORITHMS)!r}, got {algorithm!r}")
    episodes = check_positive_int("episodes", kw["episodes"])
    runs = check_positive_int("runs", kw["runs"])
    max_steps = check_positive_int("max_steps", kw["max_steps"])
    record_every = (
        0 if kw["record_every"] is None else check_positive_int("record_every", kw["record_every"])
    )
    alpha, gamma = check_alpha(kw["alpha"]), check_gamma(kw["gamma"])
    epsilon = check_epsilon(kw["epsilon"])
    halflife = kw["epsilon_halflife"]
    if halflife is not None:
        halflife = check_in_range(
            "epsilon_halflife", halflife, 0.0, np.inf, low_open=True, high_open=True
        )
    family = "prediction" if algorithm in PREDICTION_ALGORITHMS else "control"
    lam, trace = kw["lam"], kw["trace"]
    if family == "prediction":
        code, lam_value, kind = check_prediction_algorithm(algorithm, lam, trace)
        if kw["policy"] is None:
            raise ValueError(f"{algorithm!r} evaluates a fixed policy: pass policy=")
        if kw["behaviour"] is not None:
            raise ValueError(f"behaviour is for control algorithms, not {algorithm!r}; use policy=")
        probs = policy_probabilities(env, kw["policy"])
        if halflife is not None:
            raise ValueError(f"epsilon_halflife is for control algorithms, not {algorithm!r}")
    else:
        code, lam_value, kind = check_control_algorithm(algorithm, lam, trace)
        if kw["policy"] is not None:
            raise ValueError(
                f"{algorithm!r} learns its own policy; a fixed policy to follow is behaviour="
            )
    if trace != "accumulating" and algorithm not in ("td_lambda", *control.LAMBDA_ALGORITHMS):
        raise ValueError(f"trace is used only by the lambda algorithms, not by {algorithm!r}")
    behaviour = kw["behaviour"]
    if behaviour is not None:
        behaviour = np.asarray(behaviour)
        if behaviour.shape != (env.n_states,):
            raise ValueError(
                f"behaviour must be an action per state, shape ({env.n_states},), "
                f"got {behaviour.shape}"
            )
        policy_probabilities(env, behaviour)  # validates the actions
        behaviour = behaviour.astype(np.int64)

    sequence = np.random.SeedSequence(kw["seed"])
    rngs = [np.random.default_rng(child) for child in sequence.spawn(runs)]
    table_shape = (env.n_states,) if family == "prediction" else (env.n_states, env.n_actions)
    values = initial_values(env, kw["init"], runs, table_shape)
    init = float(kw["init"]) if np.ndim(kw["init"]) == 0 else values.copy()
    n_records = episodes // record_every + 1 if record_every else 0
    history = np.zeros((runs, n_records, *table_shape))
    if n_records:
        history[:, 0] = values
    starts = env.start_candidates(bool(kw["exploring_starts"]))
    params = {
        "algorithm": algorithm,
        "episodes": episodes,
        "runs": runs,
        "seed": sequence.entropy,
        "alpha": alpha,
        "gamma": gamma,
        "lam": lam,
        "epsilon": epsilon,
        "epsilon_halflife": halflife,
        "trace": trace,
        "policy": kw["policy"],
        "behaviour": behaviour,
        "exploring_starts": bool(kw["exploring_starts"]),
        "init": init,
        "max_steps": max_steps,
        "record_every": kw["record_every"],
    }
    return {
        "family": family,
        "code": code,
        "kind": kind,
        "lam": lam_value,
        "alpha": alpha,
        "gamma": gamma,
        "epsilon": epsilon,
        "epsilon_halflife": 0.0 if halflife is None else halflife,
        "episodes": episodes,
        "runs": runs,
        "max_steps": max_steps,
        "record_every": record_every,
        "rngs": rngs,
        "values": values,
        "history": history,
        "traces": np.zeros((runs, *table_shape)),
        "returns": np.zeros((runs, episodes), dtype=np.float32),
        "lengths": np.zeros((runs, episodes), dtype=np.int32),
        "starts": starts,
        "env": env,
        "params": params,
        "probs": probs if family == "prediction" else None,
        "behaviour": behaviour if behaviour is not None else np.zeros(env.n_states, dtype=np.int64),
        "use_behaviour": behaviour is not None,
        "exploring_starts": bool(kw["exploring_starts"]),
    }


def _kernel_args(setup: dict[str, Any], i: int, first: int, last: int) -> tuple:
    """The loop's arguments for run ``i``, episodes ``first .. last - 1``."""
    env = setup["env"]
    world = (env.outcome_prob, env.outcome_next, env.outcome_reward, env.outcome_terminated)
    state = (
        setup["rngs"][i],
        setup["values"][i],
        setup["traces"][i],
        setup["returns"][i],
        setup["lengths"][i],
        setup["history"][i],
    )
    max_steps, table = setup["max_steps"], setup["values"].shape[1:]
    if setup["family"] == "prediction":
        buffers = (
            np.zeros(max_steps + 1, dtype=np.int64),
            np.zeros(max_steps, dtype=np.int64),
            np.zeros(max_steps),
            np.zeros((0, LOG_FIELDS)),
            np.zeros((0, *table)),
        )
        return (
            setup["code"],
            *world,
            setup["probs"],
            setup["starts"],
            setup["alpha"],
            setup["gamma"],
            setup["lam"],
            setup["kind"],
            first,
            last,
            setup["record_every"],
            *state,
            *buffers,
        )
    return (
        setup["code"],
        *world,
        setup["starts"],
        setup["exploring_starts"],
        setup["behaviour"],
        setup["use_behaviour"],
        setup["alpha"],
        setup["gamma"],
        setup["lam"],
        setup["epsilon"],
        setup["epsilon_halflife"],
        setup["kind"],
        first,
        last,
        setup["record_every"],
        *state,
        max_steps,
        np.zeros((0, LOG_FIELDS)),
        np.zeros((0, *table)),
    )


def _execute(kernel, setup: dict[str, Any], *, workers: int | None, progress: bool, chunk: int):
    """Run every run in chunks of episodes on a thread pool; stop cleanly on Ctrl-C.

    Returns:
        ``(completed, diverged, interrupted)``: episodes finished per run, the diverging
        episode per run (-1 for none), and whether an interrupt stopped the call.
    """
    runs, episodes = setup["runs"], setup["episodes"]
    completed = np.zeros(runs, dtype=np.int64)
    diverged = np.full(runs, -1, dtype=np.int64)
    stop = threading.Event()
    lock = threading.Lock()
    finished = [0]

    def work(i: int) -> None:
        try:
            for first in range(0, episodes, chunk):
                if stop.is_set():
                    return
                last = min(first + chunk, episodes)
                bad = kernel(*_kernel_args(setup, i, first, last))
                if bad >= 0:
                    diverged[i], completed[i] = bad, bad
                    stop.set()
                    return
                completed[i] = last
                with lock:
                    finished[0] += last - first
        except BaseException:
            stop.set()
            raise

    interrupted = False
    workers = max(1, min(workers or os.cpu_count() or 1, runs))
    bar = tqdm(total=runs * episodes, unit="episode", delay=2.0, disable=not progress, leave=False)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(work, i) for i in range(runs)]
        pending = set(futures)
        while pending:
            try:
                _, pending = wait_for(pending, timeout=0.25)
                bar.update(finished[0] - bar.n)
            except KeyboardInterrupt:
                interrupted = True
                stop.set()
        for future in futures:
            future.result()
    bar.close()
    return completed, diverged, interrupted


def greedy_matches(Q: np.ndarray, target_policy: np.ndarray, nonterminal: np.ndarray) -> np.ndarray:
    """Whether the greedy policy of ``Q`` is ``target_policy`` on every non-terminal state.

    The target action must be strictly best: a tie, which a random tie-break could
    resolve either way, does not count.

    Args:
        Q: action values, shape ``(..., n_states, n_actions)``.
        target_policy: an action per state, shape ``(n_states,)``.
        nonterminal: mask of the states that count, shape ``(n_states,)``.

    Returns:
        Booleans of shape ``Q.shape[:-2]``.
    """
    states = np.flatnonzero(nonterminal)
    values = np.asarray(Q)[..., states, :]
    target = np.eye(values.shape[-1], dtype=bool)[np.asarray(target_policy)[states]]
    chosen = np.where(target, values, -np.inf).max(axis=-1)
    others = np.where(target, -np.inf, values).max(axis=-1)
    return (chosen > others).all(axis=-1)


def episodes_to_policy(
    result_or_history,
    target_policy: np.ndarray,
    *,
    nonterminal: np.ndarray | None = None,
    record_every: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """When the greedy policy first equals ``target_policy``, and whether it stays.

    Args:
        result_or_history: a control ``Result`` with history, or a Q history of shape
            ``(runs, n_records, n_states, n_actions)`` (then give ``nonterminal`` and
            ``record_every``).
        target_policy: an action per state, shape ``(n_states,)``.

    Returns:
        ``(episodes, stay)``, each shape ``(runs,)``: the first recorded episode at which
        the greedy policy equals the target on every non-terminal state (NaN where
        never), and the fraction of the later records at which it is still equal (NaN
        where there is none). With a constant alpha it can flip back.
    """
    history, nonterminal, record_every = _history_of(result_or_history, nonterminal, record_every)
    matches = greedy_matches(history, target_policy, nonterminal)
    hit = matches.any(axis=1)
    first = np.where(hit, matches.argmax(axis=1), -1)
    episodes = np.where(hit, first * record_every, np.nan).astype(float)
    stay = np.full(matches.shape[0], np.nan)
    for i, f in enumerate(first):
        later = matches[i, f + 1 :]
        if f >= 0 and later.size:
            stay[i] = later.mean()
    return episodes, stay


def rms_error(
    result_or_history, true_values: np.ndarray, *, mask: np.ndarray | None = None
) -> np.ndarray:
    """Root-mean-square error of each recorded estimate against ``true_values``.

    Args:
        result_or_history: a prediction ``Result`` with history (its world's non-terminal
            states are averaged over), or a history of shape ``(runs, n_records, n_states)``.
        true_values: shape ``(n_states,)``.
        mask: the states to average over (default: the Result's non-terminal states, or
            all states for a bare history).

    Returns:
        Shape ``(runs, n_records)``.
    """
    if isinstance(result_or_history, Result):
        history = result_or_history.kept_history()
        mask = result_or_history.env.nonterminal if mask is None else mask
    else:
        history = np.asarray(result_or_history)
    mask = np.ones(history.shape[-1], dtype=bool) if mask is None else np.asarray(mask)
    error = history[..., mask] - np.asarray(true_values)[mask]
    with np.errstate(over="ignore"):  # an estimate that has blown up has an infinite error
        return np.sqrt((error**2).mean(axis=-1))


def mean_band(
    x: np.ndarray, *, axis: int = 0, level: float = 0.95
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mean over runs and a confidence interval for it.

    ``mean +- z * std / sqrt(n)`` with the normal quantile z (1.96 for 95%); for 20 runs
    and more this is within 7% of Student's t interval. NaNs (unfinished runs, runs that
    never reached a policy) are left out.

    Args:
        x: values with runs along ``axis``.
        level: 0.90, 0.95 or 0.99.

    Returns:
        ``(mean, low, high)``, each of ``x``'s shape without ``axis``.
    """
    z = {0.90: 1.6449, 0.95: 1.96, 0.99: 2.5758}
    if level not in z:
        raise ValueError(f"level must be one of {sorted(z)!r}, got {level!r}")
    x = np.asarray(x, dtype=float)
    n = np.sum(~np.isnan(x), axis=axis)
    mean = np.nanmean(x, axis=axis)
    half = (
        z[level] * np.nanstd(x, axis=axis, ddof=1) / np.sqrt(n)
        if np.all(n > 1)
        else np.zeros_like(mean)
    )
    return mean, mean - half, mean + half


def _history_of(result_or_history, nonterminal, record_every):
    if isinstance(result_or_history, Result):
        return (
            result_or_history.kept_history(),
            result_or_history.env.nonterminal,
            result_or_history.record_every,
        )
    if nonterminal is None or record_every is None:
        raise ValueError("with a bare history, give nonterminal= (mask) and record_every=")
    return np.asarray(result_or_history), np.asarray(nonterminal), int(record_every)
