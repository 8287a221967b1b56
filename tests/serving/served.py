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

import asyncio
import json
import re
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
from dataclasses import dataclass
from pathlib import Path

from tornado.httpclient import AsyncHTTPClient
from tornado.websocket import WebSocketClientConnection, websocket_connect

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app"

#: ms: how long a closed tab's session lives, and how often the server looks.
TEST_SESSION_LIFETIME, TEST_CHECK_EVERY = 2000, 500
#: Sessions 127.0.0.1 may hold in the tests that do not test the cap itself.
TEST_PER_CLIENT = 12
WAIT_MS = 60_000  # the longest wait for a page to answer, on a busy 2-core machine


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def serve_command(port: int, lifetime_ms: int, check_ms: int,
                  per_client: int = TEST_PER_CLIENT) -> list[str]:
    """The README's room command for the explorer, on ``port`` of 127.0.0.1."""
    return [sys.executable, "-m", "app.room", "--address", "127.0.0.1", "--port", str(port),
            "--unused-session-lifetime", str(lifetime_ms),
            "--check-unused-sessions", str(check_ms), "--max-per-client", str(per_client)]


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
                 check_ms: int = TEST_CHECK_EVERY, per_client: int = TEST_PER_CLIENT) -> Server:
    """Start the explorer's server and wait until it answers."""
    port = free_port()
    log = log_path.open("w", encoding="utf-8")
    process = subprocess.Popen(serve_command(port, lifetime_ms, check_ms, per_client), cwd=ROOT,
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


# -- a hand-made client: Bokeh's websocket protocol, spoken directly ---------------------------

class Client:
    """One session as a hand-made client sees it: a page load, then the websocket.

    A Bokeh message is three text frames (header, metadata, content), then a text frame
    and a binary frame for each buffer the header announces; :meth:`frames` sends any
    frames at all.
    """

    def __init__(self, socket: WebSocketClientConnection, token: str) -> None:
        self.socket, self.token = socket, token

    @staticmethod
    async def token(url: str) -> str:
        page = await AsyncHTTPClient().fetch(url, request_timeout=WAIT_MS / 1e3)
        return re.search(r'"token":\s*"([^"]+)"', page.body.decode()).group(1)

    @classmethod
    async def open(cls, server: Server, query: str = "") -> Client:
        token = await cls.token(server.url + query)
        ws = server.url.replace("http://", "ws://") + "/ws"
        client = cls(await websocket_connect(ws, subprotocols=["bokeh", token],
                                             max_message_size=1 << 28), token)
        header, _ = await client.receive()
        assert header["msgtype"] == "ACK", header
        return client

    async def receive(self, timeout: float = WAIT_MS / 1e3) -> tuple[dict, str]:
        """The next message: its header and its content as text."""
        header = json.loads(await self._frame(timeout))
        await self._frame(timeout)
        content = await self._frame(timeout)
        for _ in range(2 * header.get("num_buffers", 0)):
            await self._frame(timeout)
        return header, content

    async def _frame(self, timeout: float) -> str | bytes:
        frame = await asyncio.wait_for(self.socket.read_message(), timeout)
        if frame is None:
            raise ConnectionError("the server closed the websocket")
        return frame

    async def frames(self, *frames: str | bytes) -> None:
        for frame in frames:
            await self.socket.write_message(frame, binary=isinstance(frame, bytes))

    async def send(self, msgtype: str, content: dict, **header: object) -> str:
        msgid = uuid.uuid4().hex
        await self.frames(json.dumps({"msgid": msgid, "msgtype": msgtype, **header}), "{}",
                          json.dumps(content))
        return msgid

    async def patch(self, *events: dict) -> None:
        await self.send("PATCH-DOC", {"events": list(events)})

    async def document(self) -> dict[str, dict]:
        """Every model of the session's document, by id; then says the page is drawn."""
        await self.send("PULL-DOC-REQ", {})
        while True:
            header, content = await self.receive()
            if header["msgtype"] == "PULL-DOC-REPLY":
                break
        models: dict[str, dict] = {}

        def walk(node: object) -> None:
            if isinstance(node, dict):
                if node.get("type") == "object" and "id" in node:
                    models[node["id"]] = node
                for value in node.values():
                    walk(value)
            elif isinstance(node, list):
                for value in node:
                    walk(value)
        walk(json.loads(content))
        await self.patch({"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": {
            "type": "event", "name": "document_ready", "values": {"type": "map"}}})
        return models

    async def ping(self, timeout: float = WAIT_MS / 1e3) -> float:
        """Seconds for a SERVER-INFO-REQ to be answered: how long the loop was busy."""
        start = time.perf_counter()
        msgid = await self.send("SERVER-INFO-REQ", {})
        while True:
            header, _ = await self.receive(timeout)
            if header.get("reqid") == msgid:
                return time.perf_counter() - start

    async def wait_for(self, text: str, timeout: float = WAIT_MS / 1e3) -> str:
        """The content of the next patch that contains ``text``."""
        async def until() -> str:
            while True:
                header, content = await self.receive(timeout)
                if header["msgtype"] == "PATCH-DOC" and text in content:
                    return content
        return await asyncio.wait_for(until(), timeout)

    async def closed(self, timeout: float = 30.0) -> int | None:
        """Wait until the server closes the websocket; its close code."""
        async def drain() -> None:
            while await self.socket.read_message() is not None:
                pass
        try:
            await asyncio.wait_for(drain(), timeout)
            return self.socket.close_code
        finally:
            self.socket.close()  # and its stream, or its socket is left to the collector

    def close(self) -> None:
        self.socket.close()


def model_in(models: dict[str, dict], control: str, name: str) -> str:
    """The id of the first model called ``name`` (its type) in the control of ``control``."""
    root = next(m for m in models.values()
                if f"control-{control}" in m.get("attributes", {}).get("css_classes", []))
    stack = [root]
    while stack:
        m = models.get(stack.pop()["id"], {})
        if m.get("name") == name:
            return m["id"]
        stack.extend(m.get("attributes", {}).get("children", []))
    raise KeyError(f"no {name} in the control of {control}")


def models_named(models: dict[str, dict], name: str) -> list[str]:
    return [i for i, m in models.items() if m.get("name") == name]


def memory_mb(pid: int, field: str = "VmRSS") -> float:
    """A memory figure of process ``pid`` from /proc, MB (VmHWM: its peak)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise KeyError(field)


def reset_peak(pid: int) -> None:
    """Start VmHWM again from the resident memory now (Linux: clear_refs 5)."""
    Path(f"/proc/{pid}/clear_refs").write_text("5")
