"""The explorer served by ``panel serve app`` and opened in Debian's Chromium.

One server per test session, on a free port of 127.0.0.1, started from the repository
root exactly as the README starts it; one Chromium (``tests/conftest.py``), one fresh
page per test.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page

ROOT = Path(__file__).resolve().parents[2]

#: A projector's 16:9.
VIEWPORT = {"width": 1600, "height": 900}
WAIT_MS = 60_000  # the longest wait for the page to answer, on a busy 2-core machine

#: Drawn: the status bar's source counts the pictures drawn.
DRAWN = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
         "Bokeh.documents[0].get_model_by_name('status').data.redraw[0] > 0")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``panel serve app`` on a free port; yields the page's URL."""
    port = free_port()
    log = tmp_path_factory.mktemp("browser")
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
