import numpy as np
import pytest

from tdlib.rules import td0_update


def test_td0_first_update_of_the_worked_episode():
    U = np.zeros(12)
    target, delta = td0_update(U, 8, -0.04, 4, False, 0.1, 0.9)
    assert (target, delta) == pytest.approx((-0.04, -0.04))
    assert U[8] == pytest.approx(-0.004)
    assert np.count_nonzero(U) == 1


def test_td0_bootstraps_on_the_next_state():
    # k = 4 of the post's episode: U(1,2) = -0.004, U(1,3) = -0.00436.
    U = np.zeros(12)
    U[4], U[0] = -0.004, -0.00436
    target, delta = td0_update(U, 4, -0.04, 0, False, 0.1, 0.9)
    assert target == pytest.approx(-0.04 + 0.9 * -0.00436)
    assert delta == pytest.approx(-0.043924 + 0.004)
    assert U[4] == pytest.approx(-0.0079924, abs=1e-15)


def test_td0_does_not_bootstrap_from_a_terminal():
    U = np.zeros(3)
    U[2] = 5.0  # whatever is stored for the terminal must not count
    target, _ = td0_update(U, 1, 1.0, 2, True, 0.5, 0.9)
    assert target == 1.0 and U[1] == 0.5


def test_td0_self_loop_uses_the_old_value():
    U = np.array([1.0])
    td0_update(U, 0, 0.0, 0, False, 0.5, 1.0)
    assert U[0] == 1.0
