"""Build the nbgrader course folder from the course and its worked solutions.

    python tools/assignments.py [FOLDER]        (make assignments; FOLDER: assignments/)

Every lesson in which the learner writes code (a stub that raises NotImplementedError, or
a number checked by ``check_answer``) becomes one nbgrader assignment,
``FOLDER/source/NN_topic/NN_topic.ipynb``: the course notebook, in which

- each stub's ``raise NotImplementedError`` gives way to the worked solution's body
  between ``### BEGIN SOLUTION`` and ``### END SOLUTION``, in a cell marked as an
  autograded answer, and the cell that shows ``check_rule``'s report is followed by a
  locked autograder-test cell that asserts the rule passes (``RULE_POINTS``);
- each answer line ``my_x = None`` gives way to the worked solution's computation of the
  number and ``my_x = ...`` (again a solution region), and each ``check_answer`` call in
  that cell becomes a test cell that prints its feedback and asserts it (``ANSWER_POINTS``);
- the link to the worked solutions goes (the release does not include them).

The solutions are read from ``notebooks/solutions/``, where each is written once. Then
``classroom/nbgrader_config.py`` is copied in and ``nbgrader generate_assignment`` writes
``FOLDER/release/``, which has every solution region replaced by nbgrader's stub.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat

sys.path.insert(0, str(Path(__file__).parent))
from notebook import clean, write  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
RULE_POINTS = 2
ANSWER_POINTS = 1
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
CHECKED_BELOW = "; the test cells below check your answer"


def python_of(cell) -> str:
    """A code cell's source as Python: IPython magics blanked, line numbers kept."""
    return "\n".join("" if line.startswith("%") else line for line in cell.source.splitlines())


def calls_of(tree: ast.AST, function: str) -> list[ast.Call]:
    return [
        node
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == function
    ]


def solution_bodies(solutions) -> dict[str, list[str]]:
    """The worked solutions' functions: name -> the lines of the body after the docstring,
    indented as in the solution."""
    bodies = {}
    for cell in solutions.cells:
        if cell.cell_type != "code":
            continue
        lines = python_of(cell).splitlines()
        for node in ast.walk(ast.parse(python_of(cell))):
            if isinstance(node, ast.FunctionDef) and ast.get_docstring(node) is not None:
                bodies[node.name] = lines[node.body[1].lineno - 1 : node.end_lineno]
    return bodies


def answer_solutions(solutions) -> dict[str, tuple[list[str], str]]:
    """The worked solutions' numeric answers: exercise id -> (the lines of the code cell
    that computes it, the expression it passes to ``check_answer``)."""
    answers = {}
    for cell in solutions.cells:
        if cell.cell_type != "code":
            continue
        code = python_of(cell)
        for call in calls_of(ast.parse(code), "check_answer"):
            exercise_id = ast.literal_eval(call.args[0])
            answers[exercise_id] = (code.splitlines(), ast.get_source_segment(code, call.args[1]))
    return answers


def mark(cell, grade_id: str, *, points: int | None = None) -> None:
    """Mark ``cell`` as an autograded answer (no points) or an autograder test (points)."""
    cell.metadata["nbgrader"] = {
        "grade": points is not None,
        "solution": points is None,
        "locked": points is not None,
        "grade_id": grade_id,
        "schema_version": 3,
        **({"points": points} if points is not None else {}),
    }


def test_cell(source: str, grade_id: str, points: int):
    cell = nbformat.v4.new_code_cell(source)
    mark(cell, grade_id, points=points)
    return cell


def function_name(cell) -> str:
    """The name of the one function a stub cell defines."""
    tree = ast.parse(python_of(cell))
    (function,) = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
    return function.name


def stub_with_solution(cell, bodies: dict[str, list[str]]) -> str | None:
    """The stub cell's source with its raise replaced by the solution region, or None when
    the cell is not a stub."""
    if "NotImplementedError" not in cell.source:
        return None
    name = function_name(cell)
    if name not in bodies:
        raise SystemExit(f"the worked solutions do not write {name}")
    lines = cell.source.splitlines()
    (place,) = [i for i, line in enumerate(lines) if "raise NotImplementedError" in line]
    indent = lines[place][: len(lines[place]) - len(lines[place].lstrip())]
    region = [indent + BEGIN, *bodies[name], indent + END]
    return "\n".join(lines[:place] + region + lines[place + 1 :])


def answers_with_solution(cell, answers) -> tuple[str, list[tuple[str, str]]] | None:
    """For an answer cell (``my_x = None`` lines and ``check_answer`` calls): its source with
    the answer lines replaced by one solution region, and the (exercise id, variable) pairs
    it checks. None for any other cell."""
    code = python_of(cell)
    checked = [
        (ast.literal_eval(call.args[0]), ast.get_source_segment(code, call.args[1]))
        for call in calls_of(ast.parse(code), "check_answer")
    ]
    if not checked:
        return None
    computed, named = [], []
    for exercise_id, variable in checked:
        if exercise_id not in answers:
            raise SystemExit(f"the worked solutions do not check_answer({exercise_id!r}, ...)")
        lines, expression = answers[exercise_id]
        if lines not in computed:  # one solution cell may compute several answers
            computed.append(lines)
        named.append(f"{variable} = {expression}")
    region = [BEGIN, *(line for lines in computed for line in lines), *named, END]
    comments = [
        re.sub(r" and run the cell; it says whether (it is|they are) right", CHECKED_BELOW, x)
        for x in cell.source.splitlines()
        if x.startswith("#")
    ]
    return "\n".join(comments + region), checked


def without_solutions_link(source: str) -> str:
    return "\n".join(line for line in source.splitlines() if "](solutions/" not in line)


def answer_tests(checked: list[tuple[str, str]]) -> list:
    """A test cell per ``check_answer`` of an answer cell: prints the feedback, asserts it."""
    return [
        test_cell(
            f'feedback = check_answer("{exercise_id}", {variable})\nprint(feedback)\n'
            "assert feedback, 'not right yet: the hint above says where to look'",
            f"check_{variable}",
            ANSWER_POINTS,
        )
        for exercise_id, variable in checked
    ]


def rule_tests(cell) -> list:
    """A test cell per ``check_rule`` call of a check cell: asserts the rule passes."""
    code = python_of(cell)
    tests = []
    for call in calls_of(ast.parse(code), "check_rule"):
        name = ast.get_source_segment(code, call.args[0])
        tests.append(
            test_cell(
                f"assert {ast.get_source_segment(code, call)}, (\n    '{name} does not pass its "
                "check yet: the report above names the case and gives a hint'\n)",
                f"check_{name}",
                RULE_POINTS,
            )
        )
    return tests


def source_cells(cell, bodies, answers) -> list:
    """What one code cell of a course notebook becomes in the source version: a stub with
    its solution region (marked as an answer), an answer cell with its region and a test
    per number, a check cell followed by its test, or the cell itself."""
    stub = stub_with_solution(cell, bodies)
    if stub is not None:
        cell.source = stub
        mark(cell, f"write_{function_name(cell)}")
        return [cell]
    answered = answers_with_solution(cell, answers)
    if answered is not None:
        cell.source, checked = answered
        mark(cell, "answer_" + "_".join(v for _, v in checked))
        return [cell, *answer_tests(checked)]
    return [cell, *rule_tests(cell)]


def source_notebook(course, solutions):
    """The nbgrader source version of a course notebook, or None if nothing in it is
    written by the learner."""
    bodies, answers = solution_bodies(solutions), answer_solutions(solutions)
    nb = nbformat.v4.new_notebook(metadata=dict(course.metadata))
    for cell in course.cells:
        cell = nbformat.from_dict(dict(cell))
        if cell.cell_type == "markdown":
            cell.source = without_solutions_link(cell.source)
            nb.cells.append(cell)
        else:
            nb.cells += source_cells(cell, bodies, answers)
    graded = any("nbgrader" in c.metadata for c in nb.cells)
    return clean(nb) if graded else None


def build_sources(folder: Path) -> list[str]:
    """Write ``folder/source/<assignment>/`` for each lesson with written parts; return the
    assignments' names."""
    names = []
    shutil.rmtree(folder / "source", ignore_errors=True)
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        course = nbformat.read(path, as_version=4)
        solutions = nbformat.read(NOTEBOOKS / "solutions" / f"{path.stem}_solutions.ipynb", 4)
        nb = source_notebook(course, solutions)
        if nb is None:
            continue
        (folder / "source" / path.stem).mkdir(parents=True)
        write(nb, folder / "source" / path.stem / path.name)
        names.append(path.stem)
    return names


def nbgrader(*args: str, folder: Path) -> None:
    """Run ``nbgrader ARGS`` in ``folder`` with the environment this script runs in (the
    classroom's) first on PATH: nbgrader runs its database migrations as ``alembic``."""
    bin_folder = Path(sys.executable).parent
    if not (bin_folder / "nbgrader").exists():
        raise SystemExit("nbgrader is not installed here: run `make assignments`")
    path = f"{bin_folder}{os.pathsep}{os.environ.get('PATH', '')}"
    command = [str(bin_folder / "nbgrader"), *args, "--log-level=WARN"]
    subprocess.run(command, cwd=folder, check=True, env={**os.environ, "PATH": path})


def generate(folder: Path) -> None:
    """Run ``nbgrader generate_assignment`` on every assignment: ``folder/release/``."""
    shutil.copy(ROOT / "classroom" / "nbgrader_config.py", folder / "nbgrader_config.py")
    nbgrader("generate_assignment", "*", "--force", folder=folder)


def main(argv: list[str]) -> None:
    folder = Path(argv[0] if argv else ROOT / "assignments").resolve()
    folder.mkdir(parents=True, exist_ok=True)
    names = build_sources(folder)
    generate(folder)
    print(f"{len(names)} assignments in {folder}/release: {', '.join(names)}")


if __name__ == "__main__":
    main(sys.argv[1:])
