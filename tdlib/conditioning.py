"""The models of classical conditioning the post opens with: Rescorla-Wagner and the TD model.

In a conditioning experiment an animal meets conditioned stimuli (CSs: a tone, a light)
and an unconditioned stimulus (US: food, a puff of air). Both models learn an
associative strength, the animal's prediction of the US. Rescorla-Wagner updates once
per trial; the TD model (Sutton & Barto 1990) runs linear TD(lambda) through the time
steps of each trial, so it also learns *when* the US comes.

A trial of the TD model is ``n_steps`` time steps, ``t = 0 .. n_steps - 1``. CS ``i`` is
on from ``onsets[i]`` for ``durations[i]`` steps; the US arrives as the reward on the
step into ``us_time`` (``R_{us_time}``), and the trial ends after its last step. Each
CS is a complete serial compound (CSC): one feature per time step since its onset, on
only at that step and only while the CS is on. In trace conditioning the CS goes off
before the US, and the gap is bridged only by the eligibility traces.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from tdlib.rules import linear_td_lambda_update, rescorla_wagner_update
from tdlib.validation import check_alpha, check_gamma, check_in_range, check_positive_int


def _check_trials(stimuli, us) -> tuple[np.ndarray, np.ndarray]:
    """``stimuli`` as a (trials, n_cs) float array of 0/1 and ``us`` as (trials,), or a
    ValueError naming what is wrong."""
    stimuli = np.asarray(stimuli, dtype=float)
    if stimuli.ndim != 2 or stimuli.shape[1] < 1:
        raise ValueError(f"stimuli must have shape (trials, n_cs), got shape {stimuli.shape}")
    if not np.isin(stimuli, (0.0, 1.0)).all():
        raise ValueError("stimuli must hold only 0 (CS absent) and 1 (CS present)")
    us = np.asarray(us, dtype=float)
    if us.shape != (stimuli.shape[0],):
        raise ValueError(
            f"us must have shape (trials,) = ({stimuli.shape[0]},) like stimuli, got {us.shape}"
        )
    if not np.isfinite(us).all():
        raise ValueError("us must be finite")
    return stimuli, us


def _check_saliences(alpha, n_cs: int) -> np.ndarray:
    """One salience per CS, each in (0, 1], from a number or a sequence of ``n_cs``."""
    try:
        saliences = np.asarray(alpha, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a number or one salience per CS, got {alpha!r}") from None
    if saliences.ndim == 0:
        saliences = np.full(n_cs, float(saliences))
    if saliences.shape != (n_cs,):
        raise ValueError(
            f"alpha must be a number or one salience per CS ({n_cs}), got shape {saliences.shape}"
        )
    for value in saliences:
        check_alpha(value)
    return saliences


def rescorla_wagner(stimuli, us, alpha, lambda_max: float = 1.0, *, rule=None) -> np.ndarray:
    """The Rescorla-Wagner model over a sequence of trials.

    Args:
        stimuli: which CSs are present on each trial, 0/1, shape ``(trials, n_cs)``.
        us: the US on each trial (1 when it came, 0 when not), shape ``(trials,)``.
        alpha: the salience of the CSs: one number, or one per CS, each in (0, 1].
        lambda_max: the asymptote the US supports (lambda), a number >= 0.
        rule: a learner's function with the signature of
            ``tdlib.rules.rescorla_wagner_update``, used in its place.

    Returns:
        The associative strengths before the first trial and after every trial, shape
        ``(trials + 1, n_cs)``, starting from 0 (Rescorla & Wagner 1972; Sutton & Barto
        2018, section 14.2.1).
    """
    stimuli, us = _check_trials(stimuli, us)
    saliences = _check_saliences(alpha, stimuli.shape[1])
    lambda_max = check_in_range("lambda_max", lambda_max, 0.0, np.inf)
    V = np.zeros(stimuli.shape[1])
    strengths = np.zeros((stimuli.shape[0] + 1, stimuli.shape[1]))
    update = rescorla_wagner_update if rule is None else rule
    for trial, (present, outcome) in enumerate(zip(stimuli, us, strict=True)):
        update(V, present, outcome, saliences, lambda_max)
        strengths[trial + 1] = V
    return strengths


class TrialDesign(NamedTuple):
    """The time course of one trial of the TD model.

    Attributes:
        n_steps: time steps per trial.
        onsets: the step at which each CS comes on, shape ``(n_cs,)``.
        durations: for how many steps each CS stays on, shape ``(n_cs,)``.
        us_time: the step the US arrives on (as the reward for entering it).
    """

    n_steps: int
    onsets: tuple[int, ...]
    durations: tuple[int, ...]
    us_time: int

    @property
    def n_cs(self) -> int:
        return len(self.onsets)


def single_cs(isi: int, trace_interval: int = 0, *, onset: int = 2, after: int = 4) -> TrialDesign:
    """One CS followed by the US ``isi`` steps after its onset (the interstimulus interval).

    Delay conditioning (``trace_interval=0``): the CS stays on until the US. Trace
    conditioning: it goes off ``trace_interval`` steps before the US.

    Args:
        isi: steps from CS onset to the US, >= 1.
        trace_interval: steps between CS offset and the US, in ``[0, isi)``.
        onset: the CS's onset step; after: steps of the trial after the US.
    """
    isi = check_positive_int("isi", isi)
    if not isinstance(trace_interval, (int, np.integer)) or not 0 <= trace_interval < isi:
        raise ValueError(
            f"trace_interval must be an integer in [0, isi) = [0, {isi}), got {trace_interval!r}"
        )
    return check_design(
        TrialDesign(onset + isi + after, (onset,), (isi - trace_interval,), onset + isi)
    )


def check_design(design: TrialDesign) -> TrialDesign:
    """``design`` if every CS and the US fall inside the trial, else a ValueError."""
    n_steps = check_positive_int("n_steps", design.n_steps)
    if len(design.onsets) != len(design.durations) or not design.onsets:
        raise ValueError("onsets and durations must have one entry per CS")
    for i, (onset, duration) in enumerate(zip(design.onsets, design.durations, strict=True)):
        if not 0 <= onset or check_positive_int(f"durations[{i}]", duration) + onset > n_steps:
            raise ValueError(
                f"CS {i} (onset {onset}, duration {duration}) must lie inside the trial's "
                f"{n_steps} steps"
            )
    if not 1 <= design.us_time <= n_steps:
        raise ValueError(f"us_time must be in [1, {n_steps}], got {design.us_time!r}")
    return design


def csc_features(design: TrialDesign, present: np.ndarray) -> np.ndarray:
    """The complete-serial-compound features of every time step of one trial.

    Feature ``i * n_steps + k`` is 1 at step ``onsets[i] + k`` while CS i is on (and
    present on this trial), 0 otherwise.

    Args:
        design: the trial's time course.
        present: which CSs are presented on this trial, 0/1, shape ``(n_cs,)``.

    Returns:
        Shape ``(n_steps + 1, n_cs * n_steps)``: row t for time step t, and a last row of
        zeros for the end of the trial (nothing more is predicted).
    """
    x = np.zeros((design.n_steps + 1, design.n_cs * design.n_steps))
    for i, (onset, duration) in enumerate(zip(design.onsets, design.durations, strict=True)):
        if present[i]:
            for k in range(duration):
                x[onset + k, i * design.n_steps + k] = 1.0
    return x


class TDModelRun(NamedTuple):
    """What the TD model learned, trial by trial.

    Attributes:
        weights: the weights before the first trial and after every trial, shape
            ``(trials + 1, n_cs, n_steps)``: ``weights[j, i, k]`` is the strength of CS i's
            k-th time step since onset after j trials.
        predictions: ``w.x_t`` at every time step of every trial as the model made it
            (before that step's update), shape ``(trials, n_steps)``.
        deltas: the TD error of every time step, shape ``(trials, n_steps)``.
        design: the trial's time course.
    """

    weights: np.ndarray
    predictions: np.ndarray
    deltas: np.ndarray
    design: TrialDesign

    def onset_strength(self, cs: int = 0) -> np.ndarray:
        """CS ``cs``'s associative strength: its first feature's weight, the prediction the
        CS makes the moment it comes on, after every trial, shape ``(trials + 1,)``."""
        return self.weights[:, cs, 0]


def td_model(
    stimuli,
    us,
    design: TrialDesign,
    *,
    alpha: float = 0.1,
    gamma: float = 0.95,
    lam: float = 0.9,
) -> TDModelRun:
    """The TD model of classical conditioning: linear TD(lambda) over CSC features.

    Every trial starts with zero traces (a long gap between trials) and runs its time
    steps in order; the reward is the US (its size on the step into ``design.us_time``,
    0 elsewhere). Weights start at 0 (Sutton & Barto 1990; Sutton & Barto 2018, section
    14.2.2).

    Args:
        stimuli: which CSs are presented on each trial, 0/1, shape ``(trials, n_cs)``.
        us: the US's size on each trial (0 for none), shape ``(trials,)``.
        design: the time course of a trial, with ``n_cs`` CSs.
        alpha: step size in (0, 1]; gamma: discount in [0, 1]; lam: trace decay in [0, 1].
    """
    stimuli, us = _check_trials(stimuli, us)
    design = check_design(design)
    if stimuli.shape[1] != design.n_cs:
        raise ValueError(
            f"stimuli has {stimuli.shape[1]} CS columns but the design has {design.n_cs} CSs"
        )
    alpha, gamma = check_alpha(alpha), check_gamma(gamma)
    lam = check_in_range("lam", lam, 0.0, 1.0)
    trials, steps = stimuli.shape[0], design.n_steps
    w = np.zeros(design.n_cs * steps)
    weights = np.zeros((trials + 1, design.n_cs, steps))
    predictions = np.zeros((trials, steps))
    deltas = np.zeros((trials, steps))
    for trial in range(trials):
        x = csc_features(design, stimuli[trial])
        z = np.zeros_like(w)
        for t in range(steps):
            reward = us[trial] if t + 1 == design.us_time else 0.0
            v, _, delta = linear_td_lambda_update(w, z, x[t], x[t + 1], reward, alpha, gamma, lam)
            predictions[trial, t], deltas[trial, t] = v, delta
        weights[trial + 1] = w.reshape(design.n_cs, steps)
    return TDModelRun(weights, predictions, deltas, design)


def phases(*blocks: tuple[int, tuple[int, ...], float]) -> tuple[np.ndarray, np.ndarray]:
    """Trials of an experiment in phases: ``(trials, present, us)`` per phase.

    ``phases((50, (1, 0), 1.0), (50, (1, 1), 1.0))`` is blocking's design: 50 trials of
    CS A with the US, then 50 of A and B together with the US.

    Returns:
        ``(stimuli, us)`` of shapes ``(trials, n_cs)`` and ``(trials,)``.
    """
    if not blocks:
        raise ValueError("phases needs at least one (trials, present, us) block")
    stimuli = np.concatenate(
        [
            np.tile(np.asarray(p, dtype=float), (check_positive_int("trials", n), 1))
            for n, p, _ in blocks
        ]
    )
    us = np.concatenate([np.full(n, float(u)) for n, _, u in blocks])
    return stimuli, us
