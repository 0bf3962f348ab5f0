"""The static edition (``make html``) in a real Chromium, opened from disk (``file://``)
with every network request refused, as on a school network without the CDNs: each page
shows its equations typeset by MathJax and its widgets' pictures drawn by the widgets'
HTML manager, loads nothing from outside ``site/``, and axe-core (from
``tools/site-assets``) finds no serious or critical accessibility violation in it.

Each page is opened once (``opened``); the offline and the accessibility tests read what
that visit found. The site is built from nbval's executions (tests/notebook_runs.py).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
AXE = ROOT / "tools" / "site-assets" / "node_modules" / "axe-core" / "axe.min.js"
NOTEBOOKS = ROOT / "notebooks"
PAGES = ["index"] + [p.stem for p in sorted(NOTEBOOKS.glob("*.ipynb"))]
PAGES += [f"solutions/{p.stem}" for p in sorted((NOTEBOOKS / "solutions").glob("*.ipynb"))]
SERIOUS = ("serious", "critical")

# In the page, once MathJax has typeset and the widgets have rendered: what it shows.
LOOK = """async () => {
  if (window.MathJax && MathJax.Hub) {
    await new Promise(done => MathJax.Hub.Queue(done));
  }
  const pictures = Array.from(document.querySelectorAll("img.widget-image"));
  return {
    math: document.querySelectorAll(".MathJax_CHTML").length,
    mathErrors: document.querySelectorAll(".MathJax_CHTML merror, .mjx-merror").length,
    pictures: pictures.filter(img => img.complete && img.naturalWidth > 0).length,
    pictureTitles: pictures.map(img => img.title),
    brokenWidgets: document.querySelectorAll(".jupyter-widgets-error-widget").length,
    text: document.body.innerText,
  };
}"""


def wait_for_widgets(page, expected: bool) -> None:
    """The HTML manager renders after the load event; wait until its views are there."""
    if expected:
        page.wait_for_function(
            "document.querySelectorAll('img.widget-image').length > 0 && Array.from("
            "document.querySelectorAll('img.widget-image')).every(i => i.complete)"
            " || document.querySelector('.jupyter-widgets-error-widget') !== null",
            timeout=60_000,
        )


@pytest.fixture(scope="module")
def offline(browser):
    """A browser context in which every request that is not to a file is refused."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    refused: list[str] = []

    def route(route):
        if route.request.url.startswith(("file://", "data:", "blob:")):
            route.continue_()
        else:
            refused.append(route.request.url)
            route.abort()

    context.route("**/*", route)
    yield context, refused
    context.close()


@pytest.fixture(scope="module")
def opened(site, offline):
    """``opened(name)``: what the page showed and what axe-core found, visiting it once."""
    context, refused = offline
    seen: dict[str, dict] = {}

    def visit(name: str) -> dict:
        if name not in seen:
            page = context.new_page()
            errors: list[str] = []
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.on(
                "console",
                lambda message: errors.append(message.text) if message.type == "error" else None,
            )
            refused.clear()
            source = (site / f"{name}.html").read_text()
            page.goto((site / f"{name}.html").as_uri(), wait_until="load")
            wait_for_widgets(page, "ImageModel" in source)
            shown = page.evaluate(LOOK)
            page.add_script_tag(path=str(AXE))
            found = page.evaluate("() => axe.run(document, {resultTypes: ['violations']})")
            seen[name] = {
                **shown,
                "source": source,
                "refused": list(refused),
                "errors": errors,
                "violations": found["violations"],
            }
            page.close()
        return seen[name]

    return visit


def has_math(source: str) -> bool:
    """Whether a page's markdown holds TeX (``$...$`` or ``$$...$$``)."""
    text = re.sub(r"<(script|style|pre)\b.*?</\1>", "", source, flags=re.S)
    return bool(re.search(r"\$[^$<>\n]+\$", text))


@pytest.mark.parametrize("name", PAGES)
def test_a_page_opened_from_disk_offline_shows_its_math_and_widget_pictures(opened, name):
    shown = opened(name)
    assert shown["refused"] == [], f"{name} asked the network for {shown['refused']}"
    assert shown["errors"] == [], shown["errors"]
    if has_math(shown["source"]):
        assert shown["math"] > 0, f"{name}: its TeX was not typeset"
        assert shown["mathErrors"] == 0
        assert not re.search(r"\$[^$\n]{1,60}\$", shown["text"]), "raw TeX left on the page"
    if "ImageModel" in shown["source"]:
        assert shown["brokenWidgets"] == 0, f"{name}: a widget view failed to render"
        assert shown["pictures"] > 0, f"{name}: no widget picture drawn"


@pytest.mark.parametrize("name", PAGES)
def test_axe_core_finds_no_serious_accessibility_violation(opened, name):
    serious = [
        f"{v['impact']} {v['id']}: {v['help']} ({len(v['nodes'])}x, first at "
        f"{v['nodes'][0]['target']}: {v['nodes'][0]['failureSummary'][:200]})"
        for v in opened(name)["violations"]
        if v["impact"] in SERIOUS
    ]
    assert serious == [], "\n".join(serious)


def test_the_step_through_arithmetic_is_text_and_its_picture_has_the_cells_as_text(opened):
    """01's step-through, in the static page: the update written out is text a screen
    reader reads, and the grid's picture carries the cells' values as its title."""
    shown = opened("01_td0_walkthrough")
    assert "Press Step" in shown["text"]  # the arithmetic panel, as text
    first = shown["pictureTitles"][0]
    assert re.match(r"k = 0 of \d+: before the first update\. y=3: \(1,3\) 0\.0+, ", first), first
