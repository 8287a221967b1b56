"""What the serving and browser tests, the benchmarks and the screenshots share.

* a free port and a served explorer, waited on until it answers;
* Debian's Chromium, launched headless through Playwright;
* a hand-made client speaking Bokeh's websocket protocol to a served session;
* a JavaScript snippet that finds an element through the page's shadow roots;
* the hypothesis strategy of a valid column and its top load.

The benchmarks and ``scripts/screenshots.py`` import it as ``tests.harness`` after putting
the repository root on ``sys.path``. Playwright and hypothesis are imported only where
they are used, so that ``benchmarks/load.py`` needs neither.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
import uuid
from collections.abc import Coroutine, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Protocol

from tornado.httpclient import AsyncHTTPClient, HTTPRequest
from tornado.websocket import WebSocketClientConnection, websocket_connect

if TYPE_CHECKING:
    from hypothesis.strategies import SearchStrategy
    from playwright.sync_api import Browser, Playwright

ROOT = Path(__file__).resolve().parents[1]
WAIT_MS = 60_000  # the longest wait for a page or a server to answer, on a busy 2-core machine


# -- a served explorer --------------------------------------------------------------------

def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def panel_serve_command(port: int, *extra: str) -> list[str]:
    """``panel serve app`` on ``port`` of 127.0.0.1, as the README starts it for one person."""
    return [sys.executable, "-m", "panel", "serve", "app", "--port", str(port),
            "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}", *extra]


def room_command(port: int, *extra: str) -> list[str]:
    """The README's room command (``python -m app.room``) on ``port`` of 127.0.0.1."""
    return [sys.executable, "-m", "app.room", "--address", "127.0.0.1", "--port", str(port),
            *extra]


def start_served(command: list[str], port: int, log: Path | IO[bytes],
                 probe: str = "/static/js/bokeh.min.js",
                 timeout: float = WAIT_MS / 1e3,
                 env: dict[str, str] | None = None) -> subprocess.Popen:
    """Run ``command`` from the repository root and wait until ``probe`` answers on ``port``.

    The probe is a static file by default: asking for the app would open a session. The
    output goes to ``log`` (a path, or an open binary file: a pipe nobody reads would fill
    up and stall the server). ``timeout`` in s; past it, or if the server stops, the
    server is killed and RuntimeError names the log's end. ``env``: variables added to
    this process's environment for the server.
    """
    env = {**os.environ, **env} if env else None
    with log.open("wb") if isinstance(log, Path) else contextlib.nullcontext(log) as out:
        process = subprocess.Popen(command, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT,
                                   env=env)
    deadline = time.monotonic() + timeout
    while True:
        if process.poll() is not None:
            raise RuntimeError(f"{' '.join(command[1:4])} stopped:\n{_tail(log)}")
        try:
            # A page (not a static file) may take seconds on a busy machine: wait for it.
            wait = max(1.0, deadline - time.monotonic())
            urllib.request.urlopen(f"http://127.0.0.1:{port}{probe}", timeout=wait).close()
            return process
        except OSError:
            if time.monotonic() > deadline:
                stop_served(process)
                raise RuntimeError(f"{' '.join(command[1:4])} did not answer within "
                                   f"{timeout:g} s:\n{_tail(log)}") from None
            time.sleep(0.3)


def _tail(log: Path | IO[bytes], chars: int = 3000) -> str:
    if isinstance(log, Path):
        return log.read_text(encoding="utf-8", errors="replace")[-chars:]
    log.seek(0)
    return log.read().decode(errors="replace")[-chars:]


def stop_served(process: subprocess.Popen, timeout: float = 30.0) -> None:
    """Stop a served explorer: terminate, and kill it if it is still there after ``timeout`` s."""
    process.terminate()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@contextlib.contextmanager
def logs_folder(prefix: str, keep: bool = False) -> Iterator[Path]:
    """A temporary folder for a benchmark's or script's server logs. It is removed at
    the end, unless ``keep`` or the run failed: then its path is printed (to stderr), for
    the logs to be read."""
    folder = Path(tempfile.mkdtemp(prefix=prefix))
    try:
        yield folder
    except BaseException:
        keep = True
        raise
    finally:
        if keep:
            print(f"the servers' logs are in {folder}", file=sys.stderr, flush=True)
        else:
            shutil.rmtree(folder, ignore_errors=True)


def memory_mb(pid: int, field: str = "VmRSS") -> float:
    """A memory figure of process ``pid`` from /proc, MB (VmHWM: its peak)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise KeyError(field)


# -- Debian's Chromium --------------------------------------------------------------------

#: Headless, in a container without a sandbox or a GPU, and with no traffic of its own.
CHROMIUM_ARGS = ("--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking")


def launch_chromium(playwright: Playwright) -> Browser:
    """Debian's chromium driven by Playwright (its own browser download is not used)."""
    chromium = shutil.which("chromium")
    if chromium is None:
        raise RuntimeError("Debian's chromium is needed: apt-get install chromium "
                           "(scripts/test installs it)")
    return playwright.chromium.launch(executable_path=chromium, args=list(CHROMIUM_ARGS))


#: JavaScript: ``findDeep(root, test)``, the first element under ``root`` for which
#: ``test(el)`` holds, looking inside every shadow root too (Panel draws each component
#: in a shadow root of its own, where ``querySelector`` does not reach). Put it at the
#: start of a function's body.
FIND_DEEP = """
  const findDeep = (root, test) => {
    for (const el of root.querySelectorAll('*')) {
      if (test(el)) return el;
      if (el.shadowRoot) { const f = findDeep(el.shadowRoot, test); if (f) return f; }
    }
    return null;
  };
"""
#: Every element of the page in document order, inside shadow roots too (a script's text).
ALL_DEEP = """
  const allDeep = (root, found = []) => {
    for (const el of root.querySelectorAll('*')) {
      found.push(el);
      if (el.shadowRoot) allDeep(el.shadowRoot, found);
    }
    return found;
  };
"""


# -- Bokeh's websocket protocol, spoken directly ------------------------------------------

class HasUrl(Protocol):
    url: str


class BokehClient:
    """One session as a hand-made client sees it: a page load, then the websocket.

    A Bokeh message is three text frames (header, metadata, content), then a text frame
    and a binary frame for each buffer the header announces; :meth:`frames` sends any
    frames at all. Timeouts in s.
    """

    def __init__(self, socket: WebSocketClientConnection, token: str) -> None:
        self.socket, self.token = socket, token

    @staticmethod
    async def token(url: str, timeout: float = WAIT_MS / 1e3) -> str:
        """The session token of a page load of ``url`` (which opens the session)."""
        page = await AsyncHTTPClient().fetch(url, connect_timeout=timeout,
                                             request_timeout=timeout)
        return re.search(r'"token":\s*"([^"]+)"', page.body.decode()).group(1)

    @classmethod
    async def open(cls, server: str | HasUrl, query: str = "",
                   timeout: float = WAIT_MS / 1e3) -> BokehClient:
        """Load the page at ``server`` (a URL, or anything with a ``url``) and connect to
        its session as BokehJS does; returns once the server has said ACK. ``timeout``
        (s) for the page, the websocket's handshake and the ACK each."""
        url = server if isinstance(server, str) else server.url
        return await cls.connect(url, await cls.token(url + query, timeout), timeout)

    @classmethod
    async def connect(cls, url: str, token: str,
                      timeout: float = WAIT_MS / 1e3) -> BokehClient:
        """Connect to the session of ``token`` at ``url`` as BokehJS does, whether or not
        the server still holds it (it makes it again from the token); returns once the
        server has said ACK."""
        ws = HTTPRequest(url.replace("http://", "ws://") + "/ws", connect_timeout=timeout,
                         request_timeout=timeout)
        client = cls(await websocket_connect(ws, subprotocols=["bokeh", token],
                                             max_message_size=1 << 28), token)
        header, _ = await client.receive(timeout)
        if header["msgtype"] != "ACK":
            raise ConnectionError(f"expected ACK, got {header}")
        return client

    async def receive(self, timeout: float = WAIT_MS / 1e3) -> tuple[dict, str]:
        """The next message: its header and its content as text."""
        header = json.loads(await self._frame(timeout))
        await self._frame(timeout)  # metadata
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
        """Send one message; its msgid."""
        msgid = uuid.uuid4().hex
        await self.frames(json.dumps({"msgid": msgid, "msgtype": msgtype, **header}), "{}",
                          json.dumps(content))
        return msgid

    async def patch(self, *events: dict) -> None:
        await self.send("PATCH-DOC", {"events": list(events)})

    async def document(self, timeout: float = WAIT_MS / 1e3) -> dict[str, dict]:
        """Every model of the session's document, by id; then says the page is drawn.
        ``timeout`` (s) for each message."""
        await self.send("PULL-DOC-REQ", {})
        while True:
            header, content = await self.receive(timeout)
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
        # What BokehJS says once it has rendered the page: Panel holds some changes
        # (those made under ``pn.io.hold``) until then.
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
        """The content of the next patch that contains ``text``; TimeoutError past
        ``timeout``."""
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
    """The ids of every model called ``name`` (its type)."""
    return [i for i, m in models.items() if m.get("name") == name]


# -- property tests -----------------------------------------------------------------------

def scenes(max_m: int = 8, max_layers: int = 14, max_angle: float = 40.0,
           max_seed: int = 1000, gravities: tuple[float, ...] | None = None) -> SearchStrategy:
    """A valid ``(Column2D, load, top_load)``: any m, depth, radius spread, seed, angles
    (degrees, up to ``max_angle``) and gravity (m/s^2, one of ``gravities``; standard
    gravity by default) that the model accepts (the limits of eq. (1)-(3)), a load
    state, and a top load in N."""
    from hypothesis import assume
    from hypothesis import strategies as st

    from granpack import Column2D, ModelLimitError
    from granpack.constants import STANDARD_GRAVITY

    gravities = gravities or (STANDARD_GRAVITY,)

    @st.composite
    def draw_scene(draw):
        m = draw(st.integers(1, max_m))
        layers = draw(st.integers(1, max_layers))
        spread = draw(st.sampled_from([0.0, 0.05, 0.2, 0.4]))
        seed = draw(st.integers(0, max_seed))
        eps = draw(st.floats(0.0, max_angle))
        phi = draw(st.floats(0.0, max_angle))
        g = draw(st.sampled_from(gravities))
        try:
            column = Column2D(m, layers, phi, eps, spread=spread, seed=seed, g=g)
        except ModelLimitError:
            assume(False)
        load = draw(st.sampled_from(["none", "uniform", "point"]))
        # No subnormal loads: with a bit or two of precision they cannot meet the relative
        # bounds (1e-12) the tests hold a solve to.
        top = 0.0 if load == "none" else draw(st.floats(0.0, 500.0, allow_subnormal=False))
        return column, load, top

    return draw_scene()


def run_on_own_loop(coroutine: Coroutine[Any, Any, Any]) -> Any:
    """Run a client's coroutine on an event loop of its own, in a thread of its own: the
    browser tests' Playwright holds a running loop in the main thread, where
    ``asyncio.run`` would refuse to start."""
    async def closing() -> Any:
        try:
            return await coroutine
        finally:  # the loop's HTTP client, and the sockets it keeps
            AsyncHTTPClient().close()

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, closing()).result()


# -- Panel layouts, read through their public Bokeh models -----------------------------


def tab_titles(tabs) -> list[str]:
    """The titles a ``pn.Tabs`` draws: its Bokeh model's ``TabPanel.title``s (public on
    both sides, unlike the layout's own list of names)."""
    return [panel.title for panel in tabs.get_root().tabs]
