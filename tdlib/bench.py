"""Benchmark: ``python -m tdlib.bench`` (``make bench``).

For each algorithm on the 4x3 world it measures, in one process, the env-steps per
second of ``tdlib.experiments.run`` on one core and of a plain per-step Python loop of
the same algorithm written here the way a learner would (Gymnasium-style ``env.step``,
numpy updates, one generator draw per random decision), and prints their ratio. Then it
times the post's heaviest experiment on all cores and the step-through widget's redraw.
The table is written into README.md between the ``bench`` markers.

The plain loops below are the benchmark's baseline, deliberately independent of
``tdlib.rules``; nothing in the course uses them.
"""

from __future__ import annotations

import argparse
import os
import re
import time
from pathlib import Path

import numpy as np

from tdlib.experiments import ALGORITHMS, PREDICTION_ALGORITHMS, run
from tdlib.policies import adversarial_policy, optimal_policy
from tdlib.worlds import cleaning_robot

GAMMA, ALPHA, EPSILON, LAM = 0.999, 0.001, 0.1, 0.5
README = Path(__file__).resolve().parent.parent / "README.md"
MARKERS = ("<!-- bench:start -->", "<!-- bench:end -->")


def plain_prediction(
    algorithm: str, env, policy: np.ndarray, episodes: int, rng: np.random.Generator
) -> int:
    """TD(0), TD(lambda) or every-visit MC as a plain loop; returns the env steps taken."""
    U = np.zeros(env.n_states)
    steps = 0
    starts = np.flatnonzero(env.nonterminal)
    env.reset(seed=int(rng.integers(2**31)))
    for _ in range(episodes):
        state, _ = env.reset(options={"start": env.to_cell(rng.choice(starts))})
        trace = np.zeros(env.n_states)
        visited, rewards = [], []
        done = truncated = False
        while not (done or truncated):
            next_state, reward, done, truncated, _ = env.step(policy[state])
            steps += 1
            if algorithm == "mc":
                visited.append(state)
                rewards.append(reward)
            else:
                delta = reward + GAMMA * (not done) * U[next_state] - U[state]
                if algorithm == "td0":
                    U[state] += ALPHA * delta
                else:
                    trace *= GAMMA * LAM
                    trace[state] += 1.0
                    U += ALPHA * delta * trace
            state = next_state
        ret = 0.0
        for s, r in zip(reversed(visited), reversed(rewards), strict=True):
            ret = r + GAMMA * ret
            U[s] += ALPHA * (ret - U[s])
    return steps


def plain_control(algorithm: str, env, episodes: int, rng: np.random.Generator) -> int:
    """The five control algorithms as a plain loop, epsilon-greedy, exploring starts."""
    Q = np.zeros((env.n_states, env.n_actions))
    steps = 0
    starts = np.flatnonzero(env.nonterminal)
    env.reset(seed=int(rng.integers(2**31)))

    def act(state: int) -> int:
        if rng.random() < EPSILON:
            return int(rng.integers(env.n_actions))
        return int(rng.choice(np.flatnonzero(Q[state] == Q[state].max())))

    for _ in range(episodes):
        state, _ = env.reset(options={"start": env.to_cell(rng.choice(starts))})
        action = int(rng.integers(env.n_actions))
        trace = np.zeros_like(Q)
        done = truncated = False
        while not (done or truncated):
            next_state, reward, done, truncated, _ = env.step(action)
            steps += 1
            next_action = act(next_state)
            if algorithm in ("sarsa", "sarsa_lambda"):
                bootstrap = Q[next_state, next_action]
            elif algorithm == "expected_sarsa":
                probs = np.full(env.n_actions, EPSILON / env.n_actions)
                best = Q[next_state] == Q[next_state].max()
                probs[best] += (1 - EPSILON) / best.sum()
                bootstrap = probs @ Q[next_state]
            else:
                bootstrap = Q[next_state].max()
            delta = reward + GAMMA * (not done) * bootstrap - Q[state, action]
            if algorithm in ("sarsa_lambda", "watkins_q_lambda"):
                trace *= GAMMA * LAM
                trace[state, action] += 1.0
                Q += ALPHA * delta * trace
                if (
                    algorithm == "watkins_q_lambda"
                    and Q[next_state, next_action] < Q[next_state].max()
                ):
                    trace[:] = 0.0
            else:
                Q[state, action] += ALPHA * delta
            state, action = next_state, next_action
    return steps


def steps_per_second(function, repeats: int = 3) -> float:
    """Best of ``repeats`` calls of ``function() -> steps`` (the machine is shared)."""
    best = 0.0
    for _ in range(repeats):
        started = time.perf_counter()
        steps = function()
        best = max(best, steps / (time.perf_counter() - started))
    return best


def measure_algorithm(
    algorithm: str, env, episodes: int, plain_episodes: int
) -> tuple[float, float]:
    """(compiled steps/s on one core, plain-loop steps/s) for one algorithm."""
    policy = optimal_policy(env)
    kw = {"alpha": ALPHA, "gamma": GAMMA, "exploring_starts": True, "workers": 1, "progress": False}
    if algorithm in PREDICTION_ALGORITHMS:
        kw["policy"] = policy
    else:
        kw["epsilon"] = EPSILON
    if "lambda" in algorithm:
        kw["lam"] = LAM
    run(algorithm, env, episodes=10, **kw)  # compile (or load the cache) outside the timing
    compiled = steps_per_second(lambda: run(algorithm, env, episodes=episodes, **kw).steps)
    rng = np.random.default_rng(0)
    if algorithm in PREDICTION_ALGORITHMS:
        plain = steps_per_second(
            lambda: plain_prediction(algorithm, env, policy, plain_episodes, rng)
        )
    else:
        plain = steps_per_second(lambda: plain_control(algorithm, env, plain_episodes, rng))
    return compiled, plain


def heaviest_experiment(env, runs: int, episodes: int) -> tuple[float, int]:
    """Seconds and env steps for the post's Q-learning with the adversarial mu."""
    kw = {
        "alpha": ALPHA,
        "gamma": GAMMA,
        "epsilon": EPSILON,
        "behaviour": adversarial_policy(env),
        "exploring_starts": True,
        "progress": False,
    }
    run("q_learning", env, episodes=10, **kw)
    started = time.perf_counter()
    result = run("q_learning", env, episodes=episodes, runs=runs, record_every=1000, **kw)
    return time.perf_counter() - started, result.steps


def widget_redraw_ms(repeats: int = 30) -> float:
    """Median in-kernel time of one Step click of the TD(0) step-through widget."""
    from tdlib.prediction import episode_from_cells
    from tdlib.widgets import PredictionStepThrough

    env = cleaning_robot()
    cells = [(1, 1), (1, 2), (1, 3), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3)]
    widget = PredictionStepThrough(env, episode_from_cells(env, cells))
    times = []
    for _ in range(repeats):
        widget.reset_button.click()
        started = time.perf_counter()
        widget.step_button.click()
        times.append(time.perf_counter() - started)
    return 1000 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke test")
    parser.add_argument(
        "--no-readme", action="store_true", help="print only, leave README.md alone"
    )
    args = parser.parse_args()
    env = cleaning_robot()
    episodes, plain_episodes = (20_000, 300) if args.quick else (400_000, 4_000)
    heavy_runs, heavy_episodes = (4, 20_000) if args.quick else (100, 700_000)

    rows = [
        "| algorithm | run(): env-steps/s, 1 core | plain Python loop: env-steps/s | ratio |",
        "|---|---:|---:|---:|",
    ]
    for algorithm in ALGORITHMS:
        compiled, plain = measure_algorithm(algorithm, env, episodes, plain_episodes)
        ratio = compiled / plain
        rows.append(
            f"| {algorithm} | {compiled / 1e6:.1f} M | {plain / 1e3:.0f} k | {ratio:.0f}x |"
        )
        print(rows[-1], flush=True)
    seconds, steps = heaviest_experiment(env, heavy_runs, heavy_episodes)
    redraw = widget_redraw_ms()
    lines = [
        *rows,
        "",
        f"Q-learning with the adversarial mu, {heavy_runs} runs x {heavy_episodes:,} episodes "
        f"({steps / 1e6:.0f} M env steps, {os.cpu_count()} cores): {seconds:.1f} s "
        f"({steps / seconds / 1e6:.1f} M env-steps/s).",
        f"TD(0) step-through widget, one Step click redrawn in the kernel: {redraw:.0f} ms "
        "(median).",
        "",
        f"Settings: gamma={GAMMA}, alpha={ALPHA}, epsilon={EPSILON}, lambda={LAM}, "
        "exploring starts; best of 3 timings; numbers from `make bench` on the machine that "
        "last ran it.",
    ]
    print("\n".join(lines[len(rows) :]))
    if not args.quick and not args.no_readme:
        write_readme("\n".join(lines))


def write_readme(table: str) -> None:
    """Replace the text between the bench markers in README.md with ``table``."""
    text = README.read_text()
    start, end = MARKERS
    block = f"{start}\n{table}\n{end}"
    if start in text:
        text = re.sub(re.escape(start) + ".*?" + re.escape(end), lambda _: block, text, flags=re.S)
    else:
        text += f"\n## Speed\n\n{block}\n"
    README.write_text(text)


if __name__ == "__main__":
    main()
