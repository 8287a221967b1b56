"""A served explorer, as a room gets it, and how a test talks to its pages.

One server per test module, on a free port of 127.0.0.1, started by the README's room
command (``python -m app.room``: signed sessions, the Host check, the caps, the message
guard); only the unused-session lifetime is short, so that a closed tab's session is
cleaned up within about 3 s instead of the room's 15 to 20 s, and the cap per address is
higher, since every test's client comes from 127.0.0.1 and closed sessions linger those
3 s. The server's log is kept in a file: the explorer logs every session it opens and
closes, with the number of explorers still alive.
"""

from __future__ import annotations

import re
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from tests.harness import (  # re-exported: the serving tests import them from here
    ROOT,
    WAIT_MS,
    free_port,
    memory_mb,
    model_in,
    models_named,
    room_command,
    start_served,
    stop_served,
)
from tests.harness import BokehClient as Client

__all__ = ["APP", "DRAWN", "FIND", "GET", "QUERY", "ROOT", "SEND", "STATUS", "TEST_CHECK_EVERY",
           "TEST_PER_CLIENT", "TEST_SESSION_LIFETIME", "WAIT_MS", "Client", "Server",
           "free_port", "memory_mb", "model_in", "models_named", "open_explorer", "reset_peak",
           "scene", "serve_command", "start_server", "stop_server", "wait_for_scene"]

APP = ROOT / "app"

#: ms: how long a closed tab's session lives, and how often the server looks.
TEST_SESSION_LIFETIME, TEST_CHECK_EVERY = 2000, 500
#: Sessions 127.0.0.1 may hold in the tests that do not test the cap itself.
TEST_PER_CLIENT = 12


def serve_command(port: int, lifetime_ms: int, check_ms: int,
                  per_client: int = TEST_PER_CLIENT) -> list[str]:
    """The README's room command for the explorer, on ``port`` of 127.0.0.1."""
    return room_command(port, "--unused-session-lifetime", str(lifetime_ms),
                        "--check-unused-sessions", str(check_ms),
                        "--max-per-client", str(per_client))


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
                 check_ms: int = TEST_CHECK_EVERY, per_client: int = TEST_PER_CLIENT,
                 env: dict[str, str] | None = None) -> Server:
    """Start the explorer's server (``env``: variables added to its environment) and
    wait until it answers."""
    port = free_port()
    process = start_served(serve_command(port, lifetime_ms, check_ms, per_client), port,
                           log_path, env=env)
    return Server(process, port, log_path)


def stop_server(server: Server) -> None:
    stop_served(server.process)


# -- the page, read and driven through BokehJS -------------------------------------------

#: The status source, which holds the scene on screen as a URL query.
DRAWN = r"""
() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents.some(doc => {
  const status = doc.get_model_by_name("status");
  return status != null && /^\d+ ms/.test(status.data.text[0]);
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


def reset_peak(pid: int) -> None:
    """Start VmHWM again from the resident memory now (Linux: clear_refs 5)."""
    Path(f"/proc/{pid}/clear_refs").write_text("5")
