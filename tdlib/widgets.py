"""Step-through and parameter panels, with ipywidgets only, built on ``tdlib.plotting``.

The widgets replay update records produced by the same loops as the bulk runs
(``tdlib.prediction``); they never compute an update themselves. Figures are drawn once
with matplotlib's object API and re-rendered to PNG into an ``ipywidgets.Image`` on every
move, so nothing is printed into output areas and a redraw stays fast.
"""

from __future__ import annotations

import html
import io

import ipywidgets as widgets
import numpy as np
from matplotlib.figure import Figure

from tdlib.plotting import GridView
from tdlib.prediction import Episode, learn_episode
from tdlib.rules import Update


def format_number(x: float) -> str:
    """A number as a learner writes it: ``-0.0079924``, ``0.1``, ``0.0`` (at most 10
    decimals, no float noise such as ``-0.007992400000000001``)."""
    return np.format_float_positional(round(float(x), 10) + 0.0, trim="0")


def _term(x: float) -> str:
    """A number inside an expression: negative numbers in parentheses."""
    return f"({format_number(x)})" if x < 0 else format_number(x)


def td0_arithmetic(env, update: Update, alpha: float, gamma: float, next_value: float) -> str:
    """The TD(0) update written out with its numbers, in the post's form.

    ``U(1,2) <- -0.004 + 0.1 * (-0.04 + 0.9 * (-0.00436) - (-0.004)) = -0.0079924``

    Args:
        env: the world (for the cell names).
        update: the record of the update.
        alpha, gamma: the step size and discount it used.
        next_value: ``U(s')`` as it was when the update was made (0 after a terminal).
    """
    x, y = env.to_cell(update.state)
    bootstrap = 0.0 if update.terminated else next_value
    return (
        f"U({x},{y}) <- {format_number(update.old_value)} + {format_number(alpha)} * "
        f"({format_number(update.reward)} + {format_number(gamma)} * {_term(bootstrap)} "
        f"- {_term(update.old_value)}) = {format_number(update.new_value)}"
    )


def _cell_name(env, state: int) -> str:
    x, y = env.to_cell(state)
    return f"({x},{y})"


class TD0StepThrough(widgets.VBox):
    """Step through the TD(0) updates of one episode on the grid.

    Step, Back and Reset move between updates ``k = 0 .. T`` (k = 0 is before the first
    update); Play runs through them at the chosen speed; the slider jumps to any k. Each
    position shows the utilities after update k with the updated cell framed in red, the
    trajectory so far, the states TD(0) has already left behind greyed out, and the
    update's arithmetic with its numbers. Changing alpha or gamma replays the episode
    with the new values.

    Args:
        env: the world.
        episode: the trajectory (``tdlib.prediction.episode_from_cells`` or ``sample_episode``).
        alpha: initial step size in (0, 1].
        gamma: initial discount in [0, 1].
        U0: utilities before the episode, shape ``(n_states,)``; default zeros.
        decimals: digits printed in each cell.

    Attributes:
        step_button, back_button, reset_button, play, speed, k_slider, alpha_slider,
        gamma_slider: the controls.
        image: the grid picture (PNG bytes in ``image.value``).
        arithmetic: HTML with the current update written out.
        status: HTML with the transition and the trajectory so far.
        updates: the current ``Update`` records, ``values``: U after each k,
            shape ``(T + 1, n_states)``.
    """

    def __init__(
        self,
        env,
        episode: Episode,
        *,
        alpha: float = 0.1,
        gamma: float = 0.9,
        U0: np.ndarray | None = None,
        decimals: int = 5,
    ) -> None:
        self.env, self.episode = env, episode
        self.U0 = np.zeros(env.n_states) if U0 is None else np.array(U0, dtype=float)
        T = len(episode)
        self.step_button = widgets.Button(
            description="Step", icon="step-forward", tooltip="apply the next update"
        )
        self.back_button = widgets.Button(
            description="Back", icon="step-backward", tooltip="undo the last update"
        )
        self.reset_button = widgets.Button(
            description="Reset", icon="undo", tooltip="back to k = 0"
        )
        self.k_slider = widgets.IntSlider(value=0, min=0, max=T, description="update k")
        self.play = widgets.Play(value=0, min=0, max=T, interval=800, description="Play")
        self.speed = widgets.IntSlider(
            value=800, min=100, max=2000, step=100, description="ms / step"
        )
        self.alpha_slider = widgets.FloatSlider(
            value=alpha, min=0.01, max=1.0, step=0.01, description="alpha"
        )
        self.gamma_slider = widgets.FloatSlider(
            value=gamma, min=0.0, max=1.0, step=0.01, description="gamma"
        )
        self.image = widgets.Image(format="png")
        self.arithmetic = widgets.HTML()
        self.status = widgets.HTML()
        widgets.link((self.play, "value"), (self.k_slider, "value"))
        widgets.link((self.speed, "value"), (self.play, "interval"))
        self.step_button.on_click(lambda _: self._go(self.k_slider.value + 1))
        self.back_button.on_click(lambda _: self._go(self.k_slider.value - 1))
        self.reset_button.on_click(self._reset)
        self.k_slider.observe(lambda change: self._show(), names="value")
        for slider in (self.alpha_slider, self.gamma_slider):
            slider.observe(lambda change: self._replay(), names="value")

        self.figure = Figure(figsize=(1.6 * env.n_cols + 0.8, 1.4 * env.n_rows + 0.6), dpi=80)
        self.view = GridView(env, self.figure.add_subplot(), decimals=decimals)
        self._title = self.view.ax.set_title("")
        self.figure.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.9)

        super().__init__(
            [
                widgets.HBox(
                    [self.reset_button, self.back_button, self.step_button, self.play, self.speed]
                ),
                self.k_slider,
                widgets.HBox([self.alpha_slider, self.gamma_slider]),
                self.arithmetic,
                self.image,
                self.status,
            ]
        )
        self._replay()

    @property
    def k(self) -> int:
        """The current position: the number of updates applied."""
        return self.k_slider.value

    def _go(self, k: int) -> None:
        self.k_slider.value = min(max(k, 0), self.k_slider.max)

    def _reset(self, _button=None) -> None:
        self.play.playing = False
        self._go(0)

    def _replay(self) -> None:
        """Recompute the records with the sliders' alpha and gamma, then redraw."""
        self.alpha, self.gamma = self.alpha_slider.value, self.gamma_slider.value
        _, self.updates = learn_episode(self.U0, self.episode, alpha=self.alpha, gamma=self.gamma)
        values = [self.U0.copy()]
        for update in self.updates:
            U = values[-1].copy()
            U[update.state] = update.new_value
            values.append(U)
        self.values = np.array(values)
        self.view.limit = max(1e-9, float(np.abs(self.values).max()))
        self._show()

    def _show(self) -> None:
        env, k, states = self.env, self.k, self.episode.states
        T = len(self.updates)
        if k == 0:
            self.view.update(self.values[0], path=states[:1])
            self._title.set_text(f"k = 0 of {T}: before the first update")
            self.arithmetic.value = (
                "<b>Press Step</b> to apply the first update, "
                "U(s) &larr; U(s) + &alpha; (r + &gamma; U(s') &minus; U(s))."
            )
        else:
            update = self.updates[k - 1]
            left_behind = set(states[: k - 1].tolist()) - {update.state, update.next_state}
            self.view.update(
                self.values[k], highlight=update.state, shaded=left_behind, path=states[: k + 1]
            )
            self._title.set_text(f"k = {k} of {T}: U{_cell_name(env, update.state)} updated")
            next_value = self.values[k - 1][update.next_state]
            line = td0_arithmetic(env, update, self.alpha, self.gamma, next_value)
            end = " (terminal: nothing to bootstrap)" if update.terminated else ""
            self.arithmetic.value = (
                f"<code style='font-size:110%'>{html.escape(line)}</code><br>"
                f"target = {format_number(update.target)}{end}, "
                f"TD error &delta; = target &minus; U(s) = {format_number(update.delta)}"
            )
        self.status.value = self._status_html(k)
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format="png")
        self.image.value = buffer.getvalue()

    def _status_html(self, k: int) -> str:
        env, states = self.env, self.episode.states
        trajectory = " &rarr; ".join(_cell_name(env, s) for s in states[: k + 1])
        rows = "".join(
            f"<tr><td>{u.k}</td>"
            f"<td>{_cell_name(env, u.state)} &rarr; {_cell_name(env, u.next_state)}</td>"
            f"<td>{format_number(u.reward)}</td><td>{format_number(u.new_value)}</td></tr>"
            for u in self.updates[:k]
        )
        return (
            f"<b>Trajectory so far:</b> {trajectory}<br>"
            "<table><tr><th>k</th><th>move</th><th>reward</th><th>new U(s)</th></tr>"
            f"{rows}</table>"
        )
