"""A served explorer, as a room gets it, and how a test talks to its pages.

One ``panel serve`` per test module, on a free port of 127.0.0.1, with the options of
the README's room command; only the unused-session lifetime is short, so that a closed
tab's session is cleaned up within about 3 s instead of the room's 15 to 20 s. The
server's log is kept in a file: the explorer logs every session it opens and closes,
with the number of explorers still alive.
"""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app"

#: ms: how long a closed tab's session lives, and how often the server looks.
TEST_SESSION_LIFETIME, TEST_CHECK_EVERY = 2000, 500
#: bytes: the room's limit on one message from a browser (a slider move is under 1 kB).
MAX_MESSAGE_BYTES = 1_000_000
WAIT_MS = 60_000  # the longest wait for a page to answer, on a busy 2-core machine


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def serve_command(port: int, lifetime_ms: int, check_ms: int) -> list[str]:
    """``panel serve`` of the explorer as the README serves it to a room, on ``port``."""
    return [sys.executable, "-m", "panel", "serve", str(APP), "--port", str(port),
            "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}",
            "--unused-session-lifetime", str(lifetime_ms),
            "--check-unused-sessions", str(check_ms),
            "--websocket-max-message-size", str(MAX_MESSAGE_BYTES)]


@dataclass
class Server:
    """A running ``panel serve`` and its log."""

    process: subprocess.Popen
    port: int
    log_path: Path

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/{APP.name}"

    def log(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def wait_for_log(self, pattern: str, after: int = 0, timeout: float = 60.0) -> re.Match:
        """The first match of ``pattern`` in the log past character ``after``."""
        deadline = time.monotonic() + timeout
        while True:
            match = re.compile(pattern).search(self.log(), after)
            if match is not None:
                return match
            if time.monotonic() > deadline:
                raise AssertionError(f"no {pattern!r} in the server log:\n{self.log()[-3000:]}")
            time.sleep(0.1)


    def wait_for_closed(self, after: int = 0) -> int:
        """Explorers alive after the next session clean-up logged past ``after``."""
        found = self.wait_for_log(r"session \S+ closed; (\d+) explorer\(s\) alive", after)
        return int(found.group(1))

    def wait_until_idle(self, timeout: float = 60.0) -> None:
        """Wait until every session opened so far has been cleaned up."""
        deadline = time.monotonic() + timeout
        while True:
            log = self.log()
            opened = len(re.findall(r"granpack: session \S+ opened", log))
            if opened == len(re.findall(r"granpack: session \S+ closed", log)):
                return
            if time.monotonic() > deadline:
                raise AssertionError(f"{opened} sessions opened, not all closed:\n{log[-3000:]}")
            time.sleep(0.1)


def start_server(log_path: Path, lifetime_ms: int = TEST_SESSION_LIFETIME,
                 check_ms: int = TEST_CHECK_EVERY) -> Server:
    """Start the explorer's server and wait until it answers."""
    port = free_port()
    log = log_path.open("w", encoding="utf-8")
    process = subprocess.Popen(serve_command(port, lifetime_ms, check_ms), cwd=ROOT,
                               stdout=log, stderr=subprocess.STDOUT)
    log.close()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"panel serve stopped:\n{log_path.read_text()[-3000:]}")
        try:  # a static file: asking for the app would open a session
            urllib.request.urlopen(f"http://127.0.0.1:{port}/static/js/bokeh.min.js",
                                   timeout=2).close()
            return Server(process, port, log_path)
        except OSError:
            time.sleep(0.3)
    process.kill()
    raise RuntimeError("panel serve did not answer within 60 s")


def stop_server(server: Server) -> None:
    server.process.terminate()
    try:
        server.process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        server.process.kill()
        server.process.wait()


# -- the page, read and driven through BokehJS -------------------------------------------

#: The status source, which holds the scene on screen as a URL query.
DRAWN = """
() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents.some(doc => {
  const status = doc.get_model_by_name("status");
  return status != null && status.data.text[0].startsWith("Computed in");
})
"""
QUERY = "() => Bokeh.documents[0].get_model_by_name('status').data.query[0]"
STATUS = "() => Bokeh.documents[0].get_model_by_name('status').data.text[0]"
#: The id of the first model of a type inside the control of a parameter.
FIND = """
([name, type]) => {
  for (const model of Bokeh.documents[0].all_models) {
    if (!(model.css_classes || []).includes("control-" + name)) continue;
    const stack = [model];
    while (stack.length) {
      const m = stack.pop();
      if (m.type === type) return m.id;
      stack.push(...(m.children || []));
    }
  }
  return null;
}
"""
#: Set a property of a model in the browser: BokehJS sends it over the websocket as
#: the widget would, but with no widget to stop it.
SEND = """
([id, attr, value]) => { Bokeh.documents[0].get_model_by_id(id)[attr] = value; }
"""
GET = "([id, attr]) => Bokeh.documents[0].get_model_by_id(id)[attr]"


def open_explorer(browser, server: Server, query: str = ""):
    """A new browser context (a student of its own) with the explorer drawn."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(server.url + query)
    page.wait_for_function(DRAWN, timeout=WAIT_MS)
    return context, page


def scene(page) -> dict[str, str]:
    """The scene the page shows, as the status source's query says."""
    return dict(pair.split("=", 1) for pair in page.evaluate(QUERY).split("&"))


def wait_for_scene(page, **expected: str) -> None:
    checks = " && ".join(f"q.get({k!r}) === {v!r}" for k, v in expected.items())
    page.wait_for_function(
        f"() => {{ const q = new URLSearchParams({QUERY[6:]}); return {checks}; }}",
        timeout=WAIT_MS)
