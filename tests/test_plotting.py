"""Figures as text (``describe_figure``): what a screen reader reads for each picture, the
static edition's alt text and the step-throughs' tooltip; and the Q picture's triangles
on the side their action moves to, whatever the world's action order."""

import gymnasium
import matplotlib
import numpy as np
import pytest
from IPython.core.interactiveshell import InteractiveShell
from IPython.core.pylabtools import select_figure_formats

matplotlib.use("Agg")  # noqa: E402 - before pyplot
import matplotlib.pyplot as plt  # noqa: E402

from tdlib import dp  # noqa: E402
from tdlib.alt_text import describe_shown_figures  # noqa: E402
from tdlib.plotting import (  # noqa: E402
    QView,
    describe_figure,
    plot_mean_band,
    plot_policy,
    plot_q,
    plot_values,
)
from tdlib.prediction import episode_from_cells  # noqa: E402
from tdlib.widgets import PredictionStepThrough  # noqa: E402
from tdlib.worlds import cleaning_robot, from_gymnasium  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def exact():
    env = cleaning_robot()
    return env, dp.value_iteration(env, 1.0)


def test_a_value_grid_reads_as_its_cells_row_by_row_from_the_top(exact):
    env, U = exact
    ax = plot_values(env, U, title="exact utilities", highlight=env.to_state((1, 1)))
    text = describe_figure(ax.figure)
    assert text.startswith("exact utilities. y=3: (1,3) 0.812, (2,3) 0.868, (3,3) 0.918, ")
    assert "(4,3) terminal +1 1.000; y=2: (1,2) 0.762, (2,2) obstacle, (3,2) 0.660" in text
    assert "y=1: (1,1) 0.705, (2,1) 0.655, (3,1) 0.611, (4,1) 0.388; framed: (1,1)." in text


def test_a_value_grid_says_which_states_are_greyed_out_and_the_path(exact):
    env, U = exact
    path = [env.to_state((1, 1)), env.to_state((1, 2))]
    ax = plot_values(env, U, shaded=[env.to_state((3, 1))], path=path)
    text = describe_figure(ax.figure)
    assert "(3,1) 0.611 (greyed out)" in text and "path: (1,1), (1,2)." in text
    assert "framed" not in text


def test_a_policy_reads_as_each_cells_action(exact):
    env, U = exact
    ax = plot_policy(env, dp.greedy_policy(env, U, 1.0))
    text = describe_figure(ax.figure)
    assert "y=1: (1,1) up, (2,1) left, (3,1) left, (4,1) left" in text
    assert "(4,3) terminal +1" in text and "(2,2) obstacle" in text


def test_q_reads_as_each_actions_value_and_the_greedy_one(exact):
    env, U = exact
    Q = dp.action_values(env, U, 1.0)
    text = describe_figure(plot_q(env, Q, decimals=3).figure)
    s = env.to_state((3, 2))
    values = ", ".join(f"{name.lower()} {Q[s, a]:.3f}" for a, name in enumerate(env.action_names))
    assert f"(3,2) {values} (greedy {env.action_names[int(np.argmax(Q[s]))].lower()})" in text
    tied = plot_q(env, np.zeros_like(Q)).figure  # no arrow is drawn where values tie
    assert "(1,1) up 0.00, right 0.00, down 0.00, left 0.00, (2,1)" in describe_figure(tied)


def test_traces_drawn_without_arrows_read_without_a_greedy_action():
    env = cleaning_robot()
    fig, ax = plt.subplots()
    view = QView(env, ax, arrows=False)
    E = np.zeros((env.n_states, env.n_actions))
    s = env.to_state((1, 1))
    E[s, 2] = 1.0
    view.update(E, highlight=s, action=2)
    text = describe_figure(fig)
    assert "(1,1) up 0.00, right 0.00, down 1.00, left 0.00, (2,1)" in text
    assert "greedy" not in text and text.endswith("framed: (1,1), action down.")


def test_a_chart_reads_as_its_axes_lines_rules_and_bars():
    fig, ax = plt.subplots()
    x = np.arange(1, 11)
    plot_mean_band(
        ax, x, np.vstack([np.linspace(1, 0.1, 10), np.linspace(0.8, 0.3, 10)]), label="TD"
    )
    ax.axhline(0.25, color="k", label="optimum")
    ax.bar([1, 2], [3.0, 4.5], label="counts")
    ax.set(title="Errors", xlabel="episode", ylabel="RMS error", yscale="log")
    fig.suptitle("Figure 6.2")
    text = describe_figure(fig)
    assert text.startswith("Figure 6.2. Errors. x: episode; y: RMS error. (linear x, log y)")
    assert "TD (2 runs): 10 points, 0.9 at x = 1 to 0.2 at x = 10, lowest 0.2 at x = 10" in text
    assert "optimum: a rule at y = 0.25." in text
    assert "counts (centre: height): 1: 3, 2: 4.5." in text


def test_categories_on_the_x_axis_read_as_their_names():
    """Example 6.2's values by state letter, and bars over named actions."""
    fig, (left, right) = plt.subplots(1, 2)
    left.plot(list("ABCDE"), [0.2, 0.35, 0.5, 0.65, 0.8], "o-", label="TD")
    right.bar(["left", "right"], [0.6, 0.4])
    text = describe_figure(fig)
    assert "TD: 5 points, 0.2 at x = A to 0.8 at x = E, lowest 0.2 at x = A" in text
    assert "bars (centre: height): left: 0.6, right: 0.4." in text


def test_a_figure_that_cannot_be_described_is_still_shown(monkeypatch):
    import tdlib.plotting

    shell = InteractiveShell.instance()
    try:
        select_figure_formats(shell, {"png"})
        describe_shown_figures()
        monkeypatch.setattr(tdlib.plotting, "describe_figure", lambda figure: 1 / 0)
        fig, ax = plt.subplots()
        ax.plot([1, 2])
        data, metadata = shell.display_formatter.format(fig)
        assert data["image/png"] and "image/png" not in metadata  # no alt, still a picture
    finally:
        InteractiveShell.clear_instance()


def test_the_q_picture_puts_each_actions_triangle_on_the_side_it_moves_to():
    """FrozenLake numbers its actions LEFT, DOWN, RIGHT, UP, tdlib UP, RIGHT, DOWN, LEFT."""
    for env in (cleaning_robot(), from_gymnasium(gymnasium.make("FrozenLake-v1"))):
        Q = np.zeros((env.n_states, env.n_actions))
        s = int(np.flatnonzero(env.nonterminal)[0])
        right = env.action_xy.index((1, 0))
        Q[s, right] = 1.0
        ax = plot_q(env, Q)
        x, y = env.to_cell(s)
        texts = [t for t in ax.texts if t.get_text() == "1.00"]
        assert len(texts) == 1 and texts[0].get_position()[0] > x  # right of the centre
        arrow = ax.collections[-1]  # the greedy arrows (quiver)
        assert arrow.U[0] > 0 and arrow.V[0] == 0
        assert f"({x},{y}) " in describe_figure(ax.figure) and "(greedy right)" in (
            describe_figure(ax.figure)
        )


def test_a_step_through_picture_has_its_cells_as_tooltip():
    env = cleaning_robot()
    cells = [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3)]
    widget = PredictionStepThrough(env, episode_from_cells(env, cells), alpha=0.1, gamma=0.9)
    assert "(1,1) 0.00000" in widget.image.tooltip and "framed" not in widget.image.tooltip
    for _ in range(5):
        widget.step_button.click()
    assert "(3,3) 0.10000" in widget.image.tooltip  # -> the +1 terminal: 0 + 0.1 * (1 - 0)
    # its view sets the title from the tooltip only with a description (empty) in the
    # model's state, also in a state saved without defaults (as tests/notebook_runs saves)
    assert widget.image.get_state(drop_defaults=True)["description"] == ""


def test_a_kernel_that_imports_tdlib_shows_each_figure_with_its_description(exact):
    shell = InteractiveShell.instance()
    try:
        select_figure_formats(shell, {"png"})  # what %matplotlib inline registers
        describe_shown_figures()
        describe_shown_figures()  # once is enough; twice changes nothing
        select_figure_formats(shell, {"png"})  # as when %matplotlib inline runs again
        env, U = exact
        ax = plot_values(env, U, title="exact utilities")
        data, metadata = shell.display_formatter.format(ax.figure)
        assert data["image/png"] and metadata["image/png"]["alt"] == describe_figure(ax.figure)
        assert shell.display_formatter.format(np.arange(3))[1] == {}  # anything else: as before
    finally:
        InteractiveShell.clear_instance()
