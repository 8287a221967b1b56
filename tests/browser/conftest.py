"""The explorer served by ``panel serve app`` and opened in Debian's Chromium.

One server per test session, on a free port of 127.0.0.1, started from the repository
root exactly as the README starts it; one Chromium, one fresh page per test.
"""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, sync_playwright

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app"
if str(APP) not in sys.path:  # the app's modules import each other by name, as served
    sys.path.insert(0, str(APP))

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking"]
#: A projector's 16:9.
VIEWPORT = {"width": 1600, "height": 900}
WAIT_MS = 60_000  # the longest wait for the page to answer, on a busy 2-core machine

# What the browser holds: the data behind the plots and the status bar's text.
STATUS = "Bokeh.documents[0].get_model_by_name('status').data"
DATA = """(name) => {
  // A ColumnDataSource's columns as plain arrays (the browser keeps typed arrays).
  const plain = (v) => ArrayBuffer.isView(v) ? Array.from(v)
                     : Array.isArray(v) ? v.map(plain) : v;
  const data = Bokeh.documents[0].get_model_by_name(name).data;
  return Object.fromEntries(Object.entries(data).map(([k, v]) => [k, plain(v)]));
}"""
# Width and height of each figure's canvas, by the figure's name.
FIGURES = """() => {
  const out = {}, todo = [...Bokeh.index.roots];
  while (todo.length) {
    const view = todo.pop();
    if (view.model.type === "Figure") {
      const {width, height} = view.canvas_view.bbox;
      out[view.model.name] = [width, height];
    }
    todo.push(...(view.child_views ?? []));
  }
  return out;
}"""
DRAWN = f"() => window.Bokeh && Bokeh.documents.length > 0 && {STATUS}.redraw[0] > 0"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture(scope="session")
def server() -> Iterator[str]:
    """``panel serve app`` on a free port; yields the page's URL."""
    port = free_port()
    log = (ROOT / ".pytest_cache").resolve()
    log.mkdir(exist_ok=True)
    with open(log / "panel-serve.log", "wb") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "panel", "serve", "app", "--port", str(port),
             "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}"],
            cwd=ROOT, stdout=out, stderr=subprocess.STDOUT,
        )
        try:
            deadline = time.monotonic() + WAIT_MS / 1000
            while True:
                if process.poll() is not None:
                    pytest.fail(f"panel serve stopped: see {log / 'panel-serve.log'}")
                try:
                    urllib.request.urlopen(f"http://127.0.0.1:{port}/app", timeout=5).close()
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        pytest.fail("panel serve did not answer in time")
                    time.sleep(0.3)
            yield f"http://127.0.0.1:{port}/app"
        finally:
            process.terminate()
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@pytest.fixture(scope="session")
def browser() -> Iterator[Browser]:
    chromium = shutil.which("chromium")
    assert chromium, "Debian's chromium is needed (scripts/test installs it)"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def open_page(browser: Browser, server: str) -> Iterator:
    """``open_page("?query")``: a fresh page on the explorer, once it has drawn."""
    contexts = []

    def open_(query: str = "") -> Page:
        context = browser.new_context(viewport=VIEWPORT)
        contexts.append(context)
        page = context.new_page()
        page.set_default_timeout(WAIT_MS)
        page.goto(server + query)
        page.wait_for_function(DRAWN, timeout=WAIT_MS)
        return page

    yield open_
    for context in contexts:
        context.close()
