"""Drive the widgets of the executed notebooks, as a learner would: the notebook runs in
a fresh kernel, then a probe cell in the same kernel clicks and moves its widgets and
prints what they show."""

import textwrap
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).parent.parent / "notebooks"

FIND = """
import html
import ipywidgets
from tdlib.widgets import LivePlot, PredictionStepThrough
shown = [v for v in Out.values() if isinstance(v, ipywidgets.Widget)]
def first(kind, skip=0):
    return [w for w in shown if isinstance(w, kind)][skip]
"""


def run_with_probe(name: str, probe: str) -> str:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(FIND + textwrap.dedent(probe)))
    client = NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
    )
    client.execute()
    outputs = nb.cells[-1].outputs
    return "".join(o.get("text", "") for o in outputs if o.output_type == "stream")


def test_01_step_back_and_alpha():
    text = run_with_probe(
        "01_td0_walkthrough.ipynb",
        """
        w = first(PredictionStepThrough)
        for _ in range(3):
            w.step_button.click()
        image_3 = w.image.value
        print("k3:", html.unescape(w.arithmetic.value))
        w.back_button.click()
        print("k2:", html.unescape(w.arithmetic.value))
        print("image changed:", w.image.value != image_3)
        w.alpha_slider.value = 0.5
        print("alpha:", html.unescape(w.arithmetic.value))
        """,
    )
    assert (
        "k3: <code style='font-size:110%'>"
        "U(1,3) <- 0.0 + 0.1 * (-0.04 + 0.9 * (-0.004) - 0.0) = -0.00436" in text
    )
    assert (
        "k2: <code style='font-size:110%'>U(1,2) <- 0.0 + 0.1 * (-0.04 + 0.9 * 0.0 - 0.0) = -0.004"
        in text
    )
    assert "image changed: True" in text
    assert "U(1,2) <- 0.0 + 0.5 * (-0.04 + 0.9 * 0.0 - 0.0) = -0.02" in text


@pytest.mark.parametrize(
    ("name", "control", "value"),
    [("02_td0_prediction.ipynb", "alpha", 0.01), ("03_eligibility_traces.ipynb", "lam", 0.9)],
)
def test_live_plots_redraw(name, control, value):
    text = run_with_probe(
        name,
        f"""
        plot = first(LivePlot)
        before = plot.image.value
        plot.controls["{control}"].value = {value}
        print("redrawn:", plot.image.value != before, plot.values["{control}"])
        """,
    )
    assert f"redrawn: True {value}" in text


def test_03_and_04_step_throughs():
    text = run_with_probe(
        "03_eligibility_traces.ipynb",
        """
        w = first(PredictionStepThrough)
        w.step_button.click(); w.step_button.click()
        print(html.unescape(w.arithmetic.value).count("<code>"), "states moved")
        """,
    )
    assert "2 states moved" in text
    text = run_with_probe(
        "04_td_lambda.ipynb",
        """
        pair = [w for w in shown if isinstance(w, ipywidgets.VBox) and len(w.children) == 2
                and all(isinstance(c, PredictionStepThrough) for c in w.children)][0]
        td0, td_lambda = pair.children
        for _ in range(5):
            td0.step_button.click()
        print("linked k:", td_lambda.k)
        changed = [int((w.values[5] != 0).sum()) for w in (td0, td_lambda)]
        print("td0 changed:", changed[0], "td_lambda changed:", changed[1])
        """,
    )
    assert "linked k: 5" in text
    assert "td0 changed: 1 td_lambda changed: 5" in text


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("06_sarsa.ipynb", "Q((1,1),RIGHT) <- 0.0 + 0.5 * (-0.04 + 0.9 * Q((2,1),UP)=0.0"),
        ("08_q_learning.ipynb", "mu takes a' ="),
    ],
)
def test_control_step_throughs_change_q(name, expected):
    text = run_with_probe(
        name,
        """
        from tdlib.widgets import ControlStepThrough
        w = first(ControlStepThrough)
        before = w.image.value
        for _ in range(3):
            w.step_button.click()
        changed = bool((w.values[w.k] != w.values[0]).any())
        print("Q changed:", changed, "image changed:", w.image.value != before)
        w.back_button.click(); w.back_button.click()
        print(html.unescape(w.arithmetic.value))
        """,
    )
    assert "Q changed: True image changed: True" in text
    assert expected in text
