"""``make html``: the static edition has a page per notebook, in order, with the numbers
its check cells print."""

import html
import re
from pathlib import Path

import nbformat
import pytest

from tdlib.site import build_site

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    build_site(out)
    return out


def check_outputs(path: Path) -> list[str]:
    nb = nbformat.read(path, as_version=4)
    return [
        output.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code" and cell.source.startswith("# NBVAL_CHECK_OUTPUT")
        for output in cell.outputs
    ]


def test_index_lists_the_course_in_order(site):
    index = (site / "index.html").read_text()
    links = re.findall(r'href="([^"]+)\.html"', index)
    assert links == [p.stem for p in NOTEBOOKS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_each_page_shows_its_check_numbers(site, path):
    page = (site / f"{path.stem}.html").read_text()
    text = html.unescape(re.sub(r"<[^>]+>", "", page))
    for output in check_outputs(path):
        for line in output.strip().splitlines():
            assert line.strip() in text, f"{path.stem}: {line!r} not on the page"
    assert "data:image/png;base64" in page  # the figures are in the page
    if "from tdlib.widgets import" in path.read_text():
        assert "application/vnd.jupyter.widget-state+json" in page
