"""Committed notebooks carry no outputs except their deliberate check cells, which must
carry the outputs nbval compares against."""

from pathlib import Path

import nbformat
import pytest

FOLDER = Path(__file__).parent.parent / "notebooks"
NOTEBOOKS = sorted(  # the course and its solutions, not JupyterLab's .ipynb_checkpoints
    p
    for p in FOLDER.rglob("*.ipynb")
    if not any(part.startswith(".") for part in p.relative_to(FOLDER).parts)
)
CHECK_MARK = "# NBVAL_CHECK_OUTPUT"


def problems(nb) -> list[str]:
    found = []
    if nb.nbformat != 4:
        found.append(f"nbformat {nb.nbformat}, expected 4")
    if nb.metadata.get("kernelspec", {}).get("name") != "python3":
        found.append("kernelspec name is not python3")
    if "widgets" in nb.metadata:
        found.append("saved widget state in the metadata (python tools/notebook.py clean)")
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        is_check = cell.source.lstrip().startswith(CHECK_MARK)
        if is_check and not cell.outputs:
            found.append(
                f"cell {i} is a check cell without stored outputs (nbval would compare nothing)"
            )
        if is_check and cell.execution_count is None:
            found.append(f"cell {i} is a check cell without an execution count (nbval refuses it)")
        if not is_check and cell.outputs:
            found.append(f"cell {i} has outputs")
        if not is_check and cell.execution_count is not None:
            found.append(f"cell {i} has an execution count")
    return found


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS][:2] == ["00_gridworld.ipynb", "01_td0_walkthrough.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_committed_clean(path):
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    nbformat.validate(nb)
    assert problems(nb) == []
    assert any(c.source.lstrip().startswith(CHECK_MARK) for c in nb.cells), "no check cell"


def test_the_check_catches_stray_outputs():
    nb = nbformat.v4.new_notebook(
        metadata={"kernelspec": {"name": "python3", "display_name": "Python 3"}}
    )
    stray = nbformat.v4.new_code_cell("1 + 1", execution_count=3)
    stray.outputs = [
        nbformat.v4.new_output("execute_result", {"text/plain": "2"}, execution_count=3)
    ]
    nb.cells = [stray, nbformat.v4.new_code_cell(CHECK_MARK + "\nprint(1)")]
    assert problems(nb) == [
        "cell 0 has outputs",
        "cell 0 has an execution count",
        "cell 1 is a check cell without stored outputs (nbval would compare nothing)",
        "cell 1 is a check cell without an execution count (nbval refuses it)",
    ]
