"""A learner in JupyterLab writes the TD(0) rule of notebook 01's exercise 4, wrong first:
the check under it names the mistake; fixed, the check says correct and the learner's
learning curve appears on top of tdlib's."""

from __future__ import annotations

from pathlib import Path

import nbformat
from test_course_in_browser import cell_index, click_when_still

NOTEBOOK = "01_td0_walkthrough.ipynb"
FOLDER = Path(__file__).resolve().parents[2] / "notebooks"

WRONG = """def my_td0_update(U, state, reward, next_state, terminated, alpha, gamma):
    target = reward + gamma * U[next_state]
    delta = target - U[state]
    U[state] += alpha * delta
    return target, delta"""

RIGHT = """def my_td0_update(U, state, reward, next_state, terminated, alpha, gamma):
    target = reward + gamma * (1.0 - terminated) * U[next_state]
    delta = target - U[state]
    U[state] += alpha * delta
    return target, delta"""


def type_into(panel, index: int, code: str) -> None:
    """Replace cell ``index``'s code as a learner does: click into it, select all, type."""
    editor = panel.locator(".jp-Cell").nth(index).locator(".cm-content").first
    click_when_still(editor)
    panel.page.keyboard.press("Control+a")
    panel.page.keyboard.insert_text(code)  # text, not keys: the editor's auto-closing stays out


def run_cells(panel, first: int, last: int) -> None:
    """Run cells first .. last with Shift+Enter, as a learner steps down the notebook."""
    cells = panel.locator(".jp-Cell")
    click_when_still(cells.nth(first).locator(".jp-InputPrompt").first)
    for _ in range(first, last + 1):
        panel.page.keyboard.press("Shift+Enter")
    prompt = cells.nth(last).locator(".jp-InputPrompt").first
    panel.page.wait_for_function(
        "(p) => /\\[\\d+\\]/.test(p.innerText)", arg=prompt.element_handle(), timeout=120_000
    )


def test_a_learner_writes_td0_wrong_then_right(notebook_page, artifacts):
    cells = nbformat.read(FOLDER / NOTEBOOK, as_version=4).cells
    stub = cell_index(NOTEBOOK, "def my_td0_update")
    check, curve = stub + 1, stub + 2
    assert "check_rule(my_td0_update" in cells[check].source and "if report:" in cells[curve].source
    panel, errors = notebook_page(NOTEBOOK, run=True)
    output = panel.locator(".jp-Cell").nth(check).locator(".jp-OutputArea")
    output.get_by_text("not written yet").first.wait_for(timeout=30_000)

    type_into(panel, stub, WRONG)
    run_cells(panel, stub, check)
    output.get_by_text("a transition into a terminal").first.wait_for(timeout=30_000)
    output.get_by_text("nothing to bootstrap on").first.wait_for(timeout=5_000)

    type_into(panel, stub, RIGHT)
    run_cells(panel, stub, curve)
    output.get_by_text("correct").first.wait_for(timeout=30_000)
    figure = panel.locator(".jp-Cell").nth(curve).locator(".jp-OutputArea img").first
    figure.wait_for(timeout=120_000)
    figure.screenshot(path=str(artifacts / "screenshots" / "01_learner_curve.png"))
    assert errors == [], f"browser console errors: {errors}"
