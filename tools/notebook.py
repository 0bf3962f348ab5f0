"""Author the course's notebooks as plain text and commit them clean.

    python tools/notebook.py to-py notebooks/05_td_vs_mc.ipynb > /tmp/05.py
    python tools/notebook.py from-py /tmp/05.py notebooks/05_td_vs_mc.ipynb
    python tools/notebook.py checks notebooks/05_td_vs_mc.ipynb    # run it, keep check outputs
    python tools/notebook.py clean notebooks/*.ipynb notebooks/solutions/*.ipynb

The text form is the "percent" format: a line ``# %%`` starts a code cell and
``# %% [markdown]`` a markdown cell whose lines are commented with ``# ``. ``from-py``
keeps the stored outputs of check cells (``# NBVAL_CHECK_OUTPUT``) whose source did not
change; ``checks`` executes the notebook in its folder and stores the outputs of its check
cells only. ``clean`` removes every other output and execution count (a check cell keeps
one: nbval needs it) and saved widget state.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat

CHECK_MARK = "# NBVAL_CHECK_OUTPUT"
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}


def is_check(cell) -> bool:
    return cell.cell_type == "code" and cell.source.lstrip().startswith(CHECK_MARK)


def to_py(nb) -> str:
    parts = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            body = "\n".join(f"# {line}" if line else "#" for line in cell.source.splitlines())
            parts.append(f"# %% [markdown]\n{body}")
        else:
            parts.append(f"# %%\n{cell.source}")
    return "\n\n".join(parts) + "\n"


def from_py(text: str, old=None):
    nb = nbformat.v4.new_notebook(metadata=dict(old.metadata) if old else {})
    old_cells = old.cells if old else []
    kept = {c.source: c.outputs for c in old_cells if is_check(c)}
    for chunk in text.split("# %%")[1:]:
        header, _, body = chunk.partition("\n")
        body = body.strip("\n")
        if header.strip() == "[markdown]":
            lines = [
                line[2:] if line.startswith("# ") else line.lstrip("#")
                for line in body.splitlines()
            ]
            nb.cells.append(nbformat.v4.new_markdown_cell("\n".join(lines)))
        else:
            cell = nbformat.v4.new_code_cell(body)
            cell.outputs = kept.get(body, []) if is_check(cell) else []
            nb.cells.append(cell)
    keep_ids(nb.cells, old_cells)
    return nb


def keep_ids(cells: list, old_cells: list) -> None:
    """Give each cell the id of the old cell with the same text, else that of the old cell
    at its place if no other cell took it, so that diffs stay small."""
    by_source = {}
    for c in old_cells:
        by_source.setdefault(c.source, c.id)
    taken = set()
    for cell in cells:
        if cell.source in by_source and by_source[cell.source] not in taken:
            cell.id = by_source[cell.source]
            taken.add(cell.id)
    for place, cell in enumerate(cells):
        if cell.source not in by_source and place < len(old_cells):
            if old_cells[place].id not in taken:
                cell.id = old_cells[place].id
                taken.add(cell.id)


def clean(nb):
    nb.metadata.pop("widgets", None)
    nb.metadata["kernelspec"] = KERNELSPEC
    code_cells = [cell for cell in nb.cells if cell.cell_type == "code"]
    for number, cell in enumerate(code_cells, start=1):
        if is_check(cell):  # nbval refuses a reference cell with outputs but no count
            cell.execution_count = cell.execution_count or number
        else:
            cell.execution_count = None
            cell.outputs = []
    for cell in nb.cells:
        if cell.cell_type == "code":
            for output in cell.outputs:
                if output.output_type == "execute_result":
                    output.execution_count = cell.execution_count
        cell.metadata.pop("execution", None)
    return nb


def fill_checks(path: Path):
    """``path`` with the outputs of its check cells from a run in a fresh kernel (the
    static edition's ``tdlib.site.execute``)."""
    from tdlib.site import execute

    nb = nbformat.read(path, as_version=4)
    for cell, done in zip(nb.cells, execute(path).cells, strict=True):
        if is_check(cell):
            cell.outputs, cell.execution_count = done.outputs, done.execution_count
    return clean(nb)


def write(nb, path: Path) -> None:
    nbformat.validate(nb)
    nbformat.write(nb, path)


def main(argv: list[str]) -> None:
    command, *args = argv
    if command == "to-py":
        sys.stdout.write(to_py(nbformat.read(args[0], as_version=4)))
    elif command == "from-py":
        source, target = Path(args[0]), Path(args[1])
        old = nbformat.read(target, as_version=4) if target.exists() else None
        write(clean(from_py(source.read_text(), old)), target)
    elif command == "checks":
        for path in map(Path, args):
            write(fill_checks(path), path)
    elif command == "clean":
        for path in map(Path, args):
            write(clean(nbformat.read(path, as_version=4)), path)
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
