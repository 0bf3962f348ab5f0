"""Static HTML edition of the course: ``python -m tdlib.site [folder]`` (``make html``).

Executes every notebook in a fresh kernel, in course order, and writes one page per
notebook with its outputs and the widgets' state embedded (figures are PNGs in the page;
widgets render from their saved state, without a kernel), plus an index page. The worked
solutions (``notebooks/solutions/``) go to ``solutions/`` beside the pages, unless
``--no-solutions`` asks for a students' edition. For handouts and a course web page.

The pages work offline (opened from disk, on a school network without the CDNs, printed):
MathJax 2 and the widgets' HTML manager are copied into ``_static/`` from
``tools/site-assets`` (npm packages, versions pinned by its lock file; ``make html`` runs
``npm ci`` there), and the page template (``tdlib/templates/course``) loads them from
there. Each figure's alt text is the description its kernel attached (``tdlib.alt_text``).
"""

from __future__ import annotations

import argparse
import html
import re
import shutil
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbconvert import HTMLExporter

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
SOLUTIONS = NOTEBOOKS / "solutions"
TEMPLATES = Path(__file__).resolve().parent / "templates"
ASSETS = ROOT / "tools" / "site-assets" / "node_modules"
STATIC = "_static"
# What a page loads offline: (in ASSETS, in _static). MathJax 2, whose API nbconvert's page
# configures and the widgets' HTML manager typesets with: its CommonHTML TeX configuration,
# the TeX input, CommonHTML output and TeX web fonts, and its extensions (accessibility
# included); the HTML manager's standalone embed.js with its icon fonts (not the source maps,
# not the require.js builds).
ASSET_FILES = (
    ("mathjax/LICENSE", "mathjax/LICENSE"),
    ("mathjax/MathJax.js", "mathjax/MathJax.js"),
    ("mathjax/config/TeX-AMS_CHTML-full.js", "mathjax/config/TeX-AMS_CHTML-full.js"),
    ("mathjax/config/Safe.js", "mathjax/config/Safe.js"),
    ("mathjax/extensions", "mathjax/extensions"),
    ("mathjax/jax/input/TeX", "mathjax/jax/input/TeX"),
    ("mathjax/jax/element", "mathjax/jax/element"),
    ("mathjax/jax/output/CommonHTML", "mathjax/jax/output/CommonHTML"),
    ("mathjax/fonts/HTML-CSS/TeX/woff", "mathjax/fonts/HTML-CSS/TeX/woff"),
    ("@jupyter-widgets/html-manager/dist", "html-manager"),
)
MATHJAX_URL = "mathjax/MathJax.js?config=TeX-AMS_CHTML-full,Safe"
LEFT_OUT = ("*.map", "*-amd.js")


def copy_assets(out: Path, assets: Path = ASSETS) -> None:
    """Copy what the pages load (``ASSET_FILES``) from ``assets`` into ``out/_static``."""
    missing = [source for source, _ in ASSET_FILES if not (assets / source).exists()]
    if missing:
        raise FileNotFoundError(
            f"{missing[0]} is not in {assets}: run `make html`, which installs MathJax and "
            "the widgets' HTML manager (npm ci in tools/site-assets)"
        )
    for source, target in ASSET_FILES:
        source, target = assets / source, out / STATIC / target
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            ignore = shutil.ignore_patterns(*LEFT_OUT)
            shutil.copytree(source, target, ignore=ignore, dirs_exist_ok=True)
        else:
            shutil.copy2(source, target)


def title_of(nb) -> str:
    """The notebook's first heading, without the leading '#'."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return "untitled"


def execute(path: Path, timeout: int = 600):
    """``path`` executed in a fresh kernel, with its outputs and the widgets' state."""
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    ).execute()
    return nb


def build_page(
    path: Path, out: Path, solutions: bool = True, executed=execute, static: str = STATIC
) -> str:
    """Write notebook ``path``, executed by ``executed(path)`` (default: in a fresh kernel),
    as HTML into ``out``, loading MathJax and the widgets from ``static`` (a path relative
    to the page); returns its title. With ``solutions=False`` the paragraphs that link to
    the solutions are left out."""
    nb = executed(path)
    exporter = HTMLExporter(
        template_name="course",
        extra_template_basedirs=[str(TEMPLATES)],
        mathjax_url=f"{static}/{MATHJAX_URL}",
    )
    body, _ = exporter.from_notebook_node(nb, resources={"static": static})
    if not solutions:
        body = without_solution_links(body)
    (out / f"{path.stem}.html").write_text(local_links_to_pages(body))
    return title_of(nb)


def without_solution_links(body: str) -> str:
    """The page without the paragraphs that link into ``solutions/`` (a students' edition)."""
    return re.sub(r'<p>(?:(?!</p>).)*href="solutions/(?:(?!</p>).)*</p>', "", body, flags=re.S)


def local_links_to_pages(body: str) -> str:
    """Point links between the notebooks (``href="solutions/x.ipynb"``, ``"../x.ipynb"``) at
    their pages (``.html``); links to other sites are left alone."""
    return re.sub(r'href="(?![a-z]+://)([^"#]*)\.ipynb(#[^"]*)?"', r'href="\1.html\2"', body)


def build_site(out: Path, solutions: bool = True, executed=execute) -> list[Path]:
    """Build every page and the index into ``out`` (the solutions into ``out/solutions``
    unless ``solutions`` is False); returns the pages written, in the index's order.
    ``executed(path)`` gives each notebook executed (default: in a fresh kernel; the tests
    pass the executions nbval made)."""
    out.mkdir(parents=True, exist_ok=True)
    copy_assets(out)
    entries = []
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        entries.append((path.stem, build_page(path, out, solutions, executed)))
        print(f"built {path.stem}.html", flush=True)
    solved = []
    if solutions:
        (out / "solutions").mkdir(exist_ok=True)
        for path in sorted(SOLUTIONS.glob("*.ipynb")):
            page = build_page(path, out / "solutions", True, executed, f"../{STATIC}")
            solved.append((f"solutions/{path.stem}", page))
            print(f"built solutions/{path.stem}.html", flush=True)
    items = "\n".join(
        f'<li><a href="{stem}.html">{html.escape(title)}</a></li>' for stem, title in entries
    )
    solution_items = "\n".join(
        f'<li><a href="{stem}.html">{html.escape(title)}</a></li>' for stem, title in solved
    )
    solution_section = (
        "<h2>Worked solutions</h2><p>Every exercise, answered with measured numbers. Try "
        f"the exercises first.</p><ul>\n{solution_items}\n</ul>"
        if solved
        else ""
    )
    (out / "index.html").write_text(
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<title>Temporal-Difference learning, by doing it</title>"
        # the titles' TeX (such as $\lambda$), typeset as on the pages
        '<script type="text/x-mathjax-config">MathJax.Hub.Config({tex2jax: {inlineMath: '
        "[['$','$'], ['\\\\(','\\\\)']], processEscapes: true}, messageStyle: 'none'});"
        f'</script><script src="{STATIC}/{MATHJAX_URL}"></script>'
        "<style>body{font-family:sans-serif;max-width:46em;margin:3em auto;line-height:1.5}"
        "</style></head>"
        "<body><main><h1>Temporal-Difference learning, by doing it</h1>"
        "<p>The course's notebooks, executed, with their figures. To step through the updates "
        "and turn the knobs yourself, run them in JupyterLab (<code>make lab</code>).</p>"
        f"<ul>\n{items}\n</ul>{solution_section}</main></body></html>\n"
    )
    return [out / f"{stem}.html" for stem, _ in entries + solved]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "folder", nargs="?", default=str(ROOT / "site"), help="where to write (default site/)"
    )
    parser.add_argument(
        "--no-solutions",
        action="store_true",
        help="leave out the worked solutions (an edition to hand to students)",
    )
    args = parser.parse_args()
    build_site(Path(args.folder), solutions=not args.no_solutions)


if __name__ == "__main__":
    main()
