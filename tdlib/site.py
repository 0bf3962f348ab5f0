"""Static HTML edition of the course: ``python -m tdlib.site [folder]`` (``make html``).

Executes every notebook in a fresh kernel, in course order, and writes one page per
notebook with its outputs and the widgets' state embedded (figures are PNGs in the page;
widgets render from their saved state, without a kernel), plus an index page. For
handouts and a course web page.
"""

from __future__ import annotations

import argparse
import html
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbconvert import HTMLExporter

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"


def title_of(nb) -> str:
    """The notebook's first heading, without the leading '#'."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return "untitled"


def build_page(path: Path, out: Path, timeout: int = 600) -> str:
    """Execute ``path`` in a fresh kernel and write it as HTML into ``out``; returns its title."""
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    ).execute()
    body, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    (out / f"{path.stem}.html").write_text(body)
    return title_of(nb)


def build_site(out: Path) -> list[Path]:
    """Build every page and the index into ``out``; returns the pages written."""
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        entries.append((path.stem, build_page(path, out)))
        print(f"built {path.stem}.html", flush=True)
    items = "\n".join(
        f'<li><a href="{stem}.html">{html.escape(title)}</a></li>' for stem, title in entries
    )
    (out / "index.html").write_text(
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
        "<title>Temporal-Difference learning, by doing it</title>"
        "<style>body{font-family:sans-serif;max-width:46em;margin:3em auto;line-height:1.5}"
        "</style></head>"
        "<body><h1>Temporal-Difference learning, by doing it</h1>"
        "<p>The course's notebooks, executed, with their figures. To step through the updates "
        "and turn the knobs yourself, run them in JupyterLab (<code>make lab</code>).</p>"
        f"<ol>\n{items}\n</ol></body></html>\n"
    )
    return [out / f"{stem}.html" for stem, _ in entries]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "folder", nargs="?", default=str(ROOT / "site"), help="where to write (default site/)"
    )
    build_site(Path(parser.parse_args().folder))


if __name__ == "__main__":
    main()
