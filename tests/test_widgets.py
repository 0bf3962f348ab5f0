import html

import numpy as np
import pytest

from tdlib.prediction import episode_from_cells
from tdlib.widgets import TD0StepThrough, format_number
from tdlib.worlds import cleaning_robot

POST_EPISODE = [(1, 1), (1, 2), (1, 3), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3)]


@pytest.fixture
def widget():
    env = cleaning_robot()
    return TD0StepThrough(env, episode_from_cells(env, POST_EPISODE), alpha=0.1, gamma=0.9)


def shown(widget):
    return html.unescape(widget.arithmetic.value)


def test_step_shows_the_posts_arithmetic(widget):
    assert widget.k == 0 and "Press Step" in shown(widget)
    for _ in range(3):
        widget.step_button.click()
    assert widget.k == 3
    assert "U(1,3) <- 0.0 + 0.1 * (-0.04 + 0.9 * (-0.004) - 0.0) = -0.00436" in shown(widget)
    widget.step_button.click()
    assert "U(1,2) <- -0.004 + 0.1 * (-0.04 + 0.9 * (-0.00436) - (-0.004)) = -0.0079924" in shown(
        widget
    )
    assert "(1,1) &rarr; (1,2) &rarr; (1,3) &rarr; (1,2) &rarr; (1,3)" in widget.status.value


def test_back_reset_and_the_end(widget):
    for _ in range(3):
        widget.step_button.click()
    image_at_3 = widget.image.value
    widget.back_button.click()
    assert widget.k == 2 and "U(1,2) <- 0.0 + 0.1 * (-0.04 + 0.9 * 0.0 - 0.0) = -0.004" in shown(
        widget
    )
    assert widget.image.value != image_at_3 and widget.image.value[:4] == b"\x89PNG"
    widget.reset_button.click()
    assert widget.k == 0
    widget.back_button.click()
    assert widget.k == 0
    for _ in range(10):
        widget.step_button.click()
    assert widget.k == 7
    assert "U(3,3) <- 0.0 + 0.1 * (1.0 + 0.9 * 0.0 - 0.0) = 0.1" in shown(widget)
    assert "terminal" in shown(widget)


def test_slider_and_play_jump_to_k(widget):
    widget.k_slider.value = 4
    assert "= -0.0079924" in shown(widget)
    widget.play.value = 1
    assert widget.k == 1 and "U(1,1) <-" in shown(widget)
    widget.speed.value = 300
    assert widget.play.interval == 300


def test_alpha_and_gamma_sliders_replay_the_episode(widget):
    widget.k_slider.value = 1
    widget.alpha_slider.value = 0.5
    assert "U(1,1) <- 0.0 + 0.5 * (-0.04 + 0.9 * 0.0 - 0.0) = -0.02" in shown(widget)
    assert widget.k == 1
    widget.k_slider.value = 3
    widget.gamma_slider.value = 1.0
    # U(1,2) = -0.02 after k = 2, so k = 3 reads 0.0 + 0.5 * (-0.04 + 1.0 * (-0.02) - 0.0).
    assert "U(1,3) <- 0.0 + 0.5 * (-0.04 + 1.0 * (-0.02) - 0.0) = -0.03" in shown(widget)
    np.testing.assert_allclose(widget.values[3][[8, 4, 0]], [-0.02, -0.02, -0.03])


@pytest.mark.parametrize(
    ("x", "text"),
    [
        (-0.007992400000000001, "-0.0079924"),
        (0.0, "0.0"),
        (-0.0, "0.0"),
        (1, "1.0"),
        (-0.04, "-0.04"),
    ],
)
def test_format_number(x, text):
    assert format_number(x) == text
