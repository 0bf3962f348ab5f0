"""A JupyterLab server on a copy of the notebooks and Debian's Chromium driven by
playwright, both started as processes of their own and stopped by process id.

Without a ``chromium`` on PATH the browser tests are skipped, unless
``TDLIB_REQUIRE_BROWSER=1`` (set by ``.ci/run``) turns that into a failure.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = Path(os.environ.get("TDLIB_ARTIFACTS", ROOT / "test-artifacts"))
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(url: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.25)
    raise TimeoutError(f"nothing answered at {url} within {seconds} s")


def stop(process: subprocess.Popen) -> None:
    """Stop a process and its children by process-group id, whatever state it is in."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


@pytest.fixture(scope="session")
def artifacts() -> Path:
    """Where screenshots and the redraw timing go (``TDLIB_ARTIFACTS``, default
    ``test-artifacts/``, which git ignores and CI keeps)."""
    (ARTIFACTS / "screenshots").mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def chromium() -> str:
    path = shutil.which("chromium")
    if path is None:
        message = "Debian's chromium is not installed (apt-get install -y chromium)"
        if os.environ.get("TDLIB_REQUIRE_BROWSER") == "1":
            pytest.fail(message + " and TDLIB_REQUIRE_BROWSER=1")
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def lab(tmp_path_factory, chromium):
    """(base url, token, folder) of a JupyterLab server on a temporary copy of notebooks/,
    so that autosave never writes outputs into the repository."""
    folder = tmp_path_factory.mktemp("course")
    shutil.copytree(ROOT / "notebooks", folder / "notebooks")
    token, port = secrets.token_hex(16), free_port()
    log = open(folder / "jupyterlab.log", "w")  # noqa: SIM115 - closed below
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "jupyterlab",
            "--no-browser",
            "--allow-root",
            "--ip=127.0.0.1",
            f"--port={port}",
            f"--IdentityProvider.token={token}",
            f"--ServerApp.root_dir={folder / 'notebooks'}",
            f"--LabApp.workspaces_dir={folder / 'workspaces'}",
            f"--LabApp.user_settings_dir={folder / 'settings'}",
            "--LabApp.news_url=",
            "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        wait_for(f"{base}/api/status?token={token}", 60)
        yield base, token, folder
    finally:
        stop(server)
        log.close()


@pytest.fixture(scope="session")
def browser(chromium, tmp_path_factory):
    """A playwright Browser connected over CDP to a Chromium process we started."""
    from playwright.sync_api import sync_playwright

    port = free_port()
    profile = tmp_path_factory.mktemp("chromium-profile")
    process = subprocess.Popen(
        [
            chromium,
            *CHROMIUM_FLAGS,
            f"--remote-debugging-port={port}",
            f"--user-data-dir={profile}",
            "about:blank",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        wait_for(f"http://127.0.0.1:{port}/json/version", 30)
        with sync_playwright() as playwright:
            connected = playwright.chromium.connect_over_cdp(f"http://127.0.0.1:{port}")
            try:
                yield connected
            finally:
                connected.close()
    finally:
        stop(process)


@pytest.fixture
def notebook_page(lab, browser):
    """Open a notebook in JupyterLab and (unless ``run=False``) run all cells, or with
    ``through=i`` cells 0 to i, and wait until done.

    Yields a function ``open_and_run(name, run=True, through=None) -> (panel, errors)``:
    the notebook's panel (a playwright Locator) and the browser console errors so far.

    Kernels are shut down afterwards.
    """
    base, token, _ = lab
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    errors: list[str] = []
    page.on(
        "console", lambda message: errors.append(message.text) if message.type == "error" else None
    )
    page.on("pageerror", lambda error: errors.append(str(error)))

    def open_and_run(name: str, run: bool = True, through: int | None = None):
        page.goto(f"{base}/lab/tree/{name}?token={token}&reset")
        page.wait_for_selector(f"{ACTIVE} .jp-Cell", timeout=60_000, state="attached")
        wait_idle(page)
        dismiss_news(page)
        if not run:
            return page.locator(ACTIVE), errors
        return run_cells(page, through), errors

    try:
        yield open_and_run
    finally:
        context.close()
        for kernel in running_kernels(base, token):
            urllib.request.urlopen(
                urllib.request.Request(
                    f"{base}/api/kernels/{kernel['id']}?token={token}", method="DELETE"
                ),
                timeout=10,
            )


def running_kernels(base: str, token: str) -> list[dict]:
    """The server's kernels. A kernel the page started just before it closed may still be
    starting, and jupyter_server answers the list with a 500 until it has (its
    ``last_activity`` is not set yet): ask again for up to 10 s."""
    request = urllib.request.Request(f"{base}/api/kernels?token={token}")
    for attempt in range(20):
        try:
            with urllib.request.urlopen(request, timeout=10) as response:
                return json.load(response)
        except urllib.error.HTTPError as error:
            if error.code != 500 or attempt == 19:
                raise
            time.sleep(0.5)
    raise AssertionError("unreachable: the last attempt returns or raises")


# The notebook in front (JupyterLab hides the other tabs with lm-mod-hidden).
ACTIVE = ".jp-NotebookPanel:not(.lm-mod-hidden)"
# Every code cell up to cell ``last`` has run: no "[*]" (running) and no "[ ]" (not yet
# run) prompt left among them.
CELLS_RUN = f"""(last) => [...document.querySelectorAll('{ACTIVE} .jp-Cell')].slice(0, last + 1)
    .filter(c => c.classList.contains('jp-CodeCell'))
    .map(c => c.querySelector('.jp-InputPrompt'))
    .every(p => !p.innerText.includes('*') && p.innerText.trim() !== '[ ]:')"""
KERNEL_IDLE = """() => {
    const bar = document.querySelector('#jp-main-statusbar');
    return bar && bar.innerText.includes('Idle');
}"""


@pytest.fixture(scope="session")
def lab_tools():
    """The helpers that drive JupyterLab, for tests that open it elsewhere (on a hub)."""
    import types

    return types.SimpleNamespace(
        ACTIVE=ACTIVE,
        dismiss_news=dismiss_news,
        free_port=free_port,
        run_cells=run_cells,
        wait_idle=wait_idle,
    )


def run_cells(page, through: int | None = None):
    """Run the notebook in front from JupyterLab's Run menu, all of it or cells 0 to
    ``through``, and wait until they ran; its panel."""
    cells = page.locator(f"{ACTIVE} .jp-Cell")
    if through is not None:  # select the next cell: the menu runs everything above it
        cells.nth(through + 1).locator(".jp-InputPrompt").first.click()
    page.click("li.lm-MenuBar-item:has-text('Run')")
    item = "Run All Cells" if through is None else "Run All Above Selected Cell"
    page.click(f"li.lm-Menu-item:has-text('{item}')")
    last = cells.count() - 1 if through is None else through
    page.wait_for_function(CELLS_RUN, arg=last, timeout=240_000)
    wait_idle(page)
    return page.locator(ACTIVE)


def dismiss_news(page) -> None:
    """Answer JupyterLab's first-start question about news, if it asks, so it covers nothing."""
    no = page.locator(".jp-toast-button:has-text('No'), .Toastify button:has-text('No')").first
    try:
        no.click(timeout=3_000)
    except Exception:  # noqa: BLE001 - the question is optional; not asked is fine
        pass


def wait_idle(page) -> None:
    page.wait_for_function(KERNEL_IDLE, timeout=120_000)
