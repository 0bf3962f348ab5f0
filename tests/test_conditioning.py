"""Rescorla-Wagner and the TD model of conditioning: the rules by hand, the classic
effects as measured facts, and the errors a learner gets for bad designs."""

import numpy as np
import pytest

from tdlib.conditioning import (
    TrialDesign,
    csc_features,
    phases,
    rescorla_wagner,
    single_cs,
    td_model,
)
from tdlib.rules import linear_td_lambda_update, rescorla_wagner_update


def test_rescorla_wagner_update_by_hand():
    V = np.array([0.2, 0.3, 0.7])
    prediction, delta = rescorla_wagner_update(
        V, np.array([1.0, 1.0, 0.0]), 1.0, np.array([0.1, 0.2, 0.5]), 1.0
    )
    # 0.2 + 0.3 predicted (the absent third CS counts for nothing), 1 - 0.5 to learn
    assert (prediction, delta) == pytest.approx((0.5, 0.5))
    assert V == pytest.approx([0.25, 0.4, 0.7])


def test_linear_td_lambda_update_by_hand():
    w, z = np.array([0.5, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    x, x_next = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    v, v_next, delta = linear_td_lambda_update(w, z, x, x_next, 1.0, 0.5, 0.9, 0.5)
    # z = 0.45 * [1, 0, 0] + x; delta = 1 + 0.9 * 0 - 0
    assert (v, v_next, delta) == pytest.approx((0.0, 0.0, 1.0))
    assert z == pytest.approx([0.45, 1.0, 0.0])
    assert w == pytest.approx([0.5 + 0.5 * 0.45, 0.5, 0.0])


def test_acquisition_then_extinction_follow_the_geometric_curve():
    stimuli, us = phases((20, (1,), 1.0), (20, (1,), 0.0))
    V = rescorla_wagner(stimuli, us, 0.2)[:, 0]
    assert V.shape == (41,)
    assert V[20] == pytest.approx(1 - 0.8**20)
    assert V[40] == pytest.approx((1 - 0.8**20) * 0.8**20)


def test_blocking_and_overshadowing_in_rescorla_wagner():
    stimuli, us = phases((100, (1, 0), 1.0), (100, (1, 1), 1.0))
    blocked = rescorla_wagner(stimuli, us, 0.2)[-1, 1]
    control = rescorla_wagner(*phases((100, (1, 1), 1.0)), 0.2)[-1, 1]
    assert blocked < 0.001 and control == pytest.approx(0.5)
    # overshadowing: a compound shares lambda in proportion to salience
    shared = rescorla_wagner(*phases((300, (1, 1), 1.0)), [0.3, 0.1])[-1]
    assert shared == pytest.approx([0.75, 0.25], abs=1e-6)


def test_csc_features_one_per_step_since_onset_while_the_cs_is_on():
    design = TrialDesign(6, (1, 3), (2, 3), 5)
    x = csc_features(design, np.array([1.0, 1.0]))
    assert x.shape == (7, 12)
    on = sorted(zip(*np.nonzero(x), strict=True))
    # CS 0 at steps 1, 2 (features 0, 1); CS 1 at steps 3, 4, 5 (features 6, 7, 8)
    assert on == [(1, 0), (2, 1), (3, 6), (4, 7), (5, 8)]
    assert not csc_features(design, np.array([0.0, 1.0]))[:, :6].any()


def test_td_model_learns_the_anticipation_ramp_weighted_by_imminence():
    gamma, isi = 0.9, 5
    run = td_model(np.ones((400, 1)), np.ones(400), single_cs(isi), alpha=0.2, gamma=gamma, lam=0.9)
    # a prediction made k steps before the US discounts it by gamma^(k - 1)
    assert run.weights[-1, 0, :isi] == pytest.approx(gamma ** np.arange(isi - 1, -1, -1), abs=1e-4)
    assert run.onset_strength()[-1] == pytest.approx(gamma ** (isi - 1), abs=1e-4)
    # the TD error at the US moves to the CS's onset as trials go by
    assert run.deltas[0].argmax() == single_cs(isi).us_time - 1
    assert abs(run.deltas[-1, single_cs(isi).us_time - 1]) < 1e-3


def test_trace_conditioning_needs_traces():
    design = single_cs(6, trace_interval=2)
    trials = (np.ones((300, 1)), np.ones(300))
    assert td_model(*trials, design, lam=0.0).onset_strength()[-1] == 0.0
    with_traces = td_model(*trials, design, lam=0.9).onset_strength()[-1]
    delay = td_model(*trials, single_cs(6), lam=0.9).onset_strength()[-1]
    assert 0.0 < with_traces < delay


def test_second_order_conditioning_td_model_yes_rescorla_wagner_no():
    design = TrialDesign(14, (2, 6), (4, 4), 10)  # B (column 0) just before A
    stimuli, us = phases((100, (0, 1), 1.0), (30, (1, 1), 0.0))
    td = td_model(stimuli, us, design, alpha=0.1, gamma=0.9, lam=0.9)
    assert td.onset_strength(0)[:101].max() == 0.0 and td.onset_strength(0)[-1] > 0.02
    rw = rescorla_wagner(stimuli, us, 0.1)
    assert rw[-1, 0] < 0.0  # Rescorla-Wagner makes B an inhibitor instead


def test_blocking_in_the_td_model():
    design = TrialDesign(12, (2, 2), (5, 5), 7)
    blocked = td_model(*phases((100, (1, 0), 1.0), (100, (1, 1), 1.0)), design)
    control = td_model(*phases((100, (1, 1), 1.0)), design)
    assert blocked.onset_strength(1)[-1] < 0.01 < 0.2 < control.onset_strength(1)[-1]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: rescorla_wagner([[1, 2]], [1], 0.1), "only 0"),
        (lambda: rescorla_wagner([1, 0], [1], 0.1), r"shape \(trials, n_cs\)"),
        (lambda: rescorla_wagner([[1, 0]], [1, 1], 0.1), r"us must have shape"),
        (lambda: rescorla_wagner([[1, 0]], [1], [0.1, 0.2, 0.3]), "one salience per CS"),
        (lambda: rescorla_wagner([[1, 0]], [1], 1.5), r"alpha must be in \(0, 1\]"),
        (lambda: rescorla_wagner([[1]], [1], 0.1, lambda_max=-1), "lambda_max"),
        (lambda: single_cs(0), "isi must be an integer >= 1"),
        (lambda: single_cs(4, trace_interval=4), r"trace_interval must be .* \[0, 4\)"),
        (lambda: td_model([[1]], [1], TrialDesign(5, (3,), (4,), 4)), "inside the trial"),
        (lambda: td_model([[1]], [1], TrialDesign(5, (1,), (2,), 9)), "us_time"),
        (lambda: td_model([[1, 1]], [1], single_cs(3)), "2 CS columns but the design has 1"),
        (lambda: td_model([[1]], [1], single_cs(3), lam=2), "lam must be in"),
        (lambda: phases(), "at least one"),
    ],
)
def test_bad_input_is_named(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_rescorla_wagner_runs_a_learners_rule_in_place_of_its_own():
    stimuli, us = phases((30, (1, 0), 1.0), (30, (1, 1), 1.0))
    seen = []

    def mine(V, present, us, alpha, lambda_max):
        seen.append(present.copy())
        return rescorla_wagner_update(V, present, us, alpha, lambda_max)

    np.testing.assert_array_equal(
        rescorla_wagner(stimuli, us, 0.2, rule=mine), rescorla_wagner(stimuli, us, 0.2)
    )
    assert len(seen) == 60

    def halved(V, present, us, alpha, lambda_max):
        return rescorla_wagner_update(V, present, us, alpha / 2, lambda_max)

    assert not np.array_equal(
        rescorla_wagner(stimuli, us, 0.2, rule=halved), rescorla_wagner(stimuli, us, 0.2)
    )
