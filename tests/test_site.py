"""``make html``: the static edition has a page per notebook and per solution notebook, in
order, with the numbers their check cells print, and links between them that work."""

import html
import re
from pathlib import Path

import nbformat
import pytest
from nbconvert import HTMLExporter

from tdlib import site as site_module
from tdlib.site import build_page, build_site

FOLDER = Path(__file__).parent.parent / "notebooks"
NOTEBOOKS = sorted(FOLDER.glob("*.ipynb"))
SOLUTIONS = sorted((FOLDER / "solutions").glob("*.ipynb"))
PAGES = [(p, p.stem) for p in NOTEBOOKS] + [(p, f"solutions/{p.stem}") for p in SOLUTIONS]


@pytest.fixture(scope="module")
def site(tmp_path_factory, executed):
    """The site built from the executions nbval made in this session (tests/notebook_runs)."""
    out = tmp_path_factory.mktemp("site")
    build_site(out, executed=lambda path: executed(path).nb)
    return out


def check_outputs(path: Path) -> list[str]:
    nb = nbformat.read(path, as_version=4)
    return [
        output.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code" and cell.source.startswith("# NBVAL_CHECK_OUTPUT")
        for output in cell.outputs
    ]


def test_index_lists_the_course_then_the_solutions_in_order(site):
    index = (site / "index.html").read_text()
    links = re.findall(r'href="([^"]+)\.html"', index)
    assert links == [page for _, page in PAGES]
    assert len(SOLUTIONS) == len(NOTEBOOKS)


@pytest.mark.parametrize(("path", "name"), PAGES, ids=[name for _, name in PAGES])
def test_each_page_shows_its_check_numbers_and_links_to_pages(site, path, name):
    page = (site / f"{name}.html").read_text()
    text = html.unescape(re.sub(r"<[^>]+>", "", page))
    for output in check_outputs(path):
        for line in output.strip().splitlines():
            assert line.strip() in text, f"{path.stem}: {line!r} not on the page"
    if draws_figures(path):
        assert "data:image/png;base64" in page  # the figures are in the page
    if "from tdlib.widgets import" in path.read_text():
        assert "application/vnd.jupyter.widget-state+json" in page
    links = re.findall(r'href="(?![a-z]+://)([^"#]+)', page)
    assert not [link for link in links if link.endswith(".ipynb")]
    for link in links:
        if link.endswith(".html"):
            assert (site / name).parent.joinpath(link).resolve().exists(), link


def test_a_students_edition_leaves_the_solutions_out(tmp_path, monkeypatch):
    built = []  # executing the notebooks is test_each_page's job; here only what is built

    def build_page(path, out, solutions, executed):
        assert not solutions
        built.append(path)
        return path.stem

    monkeypatch.setattr(site_module, "build_page", build_page)
    pages = site_module.build_site(tmp_path, solutions=False)
    assert built == NOTEBOOKS and pages == [tmp_path / f"{p.stem}.html" for p in NOTEBOOKS]
    assert "solutions" not in (tmp_path / "index.html").read_text()


def test_a_students_edition_has_no_links_to_the_solutions():
    for path in NOTEBOOKS:
        body, _ = HTMLExporter(template_name="lab").from_notebook_node(nbformat.read(path, 4))
        assert 'href="solutions/' in body
        students = site_module.without_solution_links(body)
        assert 'href="solutions/' not in students and "Worked solutions" not in students
        assert '<h2 id="Exercises">' in students and students.count("<p>") == body.count("<p>") - 1


def draws_figures(path: Path) -> bool:
    return bool(re.search(r"plt\.|plot_\w+\(", path.read_text()))


@pytest.mark.parametrize(("path", "name"), PAGES, ids=[name for _, name in PAGES])
def test_a_notebook_that_draws_chooses_the_inline_backend_first(path, name):
    """Headless servers often set MPLBACKEND=Agg, under which a kernel shows no figure; the
    notebook's first code cell picks the inline backend itself."""
    nb = nbformat.read(path, as_version=4)
    first = next(cell for cell in nb.cells if cell.cell_type == "code")
    assert not draws_figures(path) or first.source.startswith("%matplotlib inline\n")


def test_a_page_has_its_figures_when_the_environment_says_agg(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")  # the kernel inherits it
    build_page(FOLDER / "00_gridworld.ipynb", tmp_path)
    page = (tmp_path / "00_gridworld.html").read_text()
    assert page.count("data:image/png;base64") >= 3
