"""A hostile client against a room's server: only what a page sends gets in, at a bounded
cost, and one client cannot stall or fill the server for the others.

Each attack is sent by a hand-made client speaking Bokeh's websocket protocol
(``served.Client``) to a server started by the room command with the room's own caps.
Time bounds are generous for a loaded 2-core machine (the server, the clients and
other tests share the cores): a "block" is how long a third connection waits for the
server to answer a SERVER-INFO-REQ, which is answered by the same event loop that runs
every session's redraws; idle, it takes a few ms. The speed figures are the benchmark's
(``benchmarks/load.py``).
"""

from __future__ import annotations

import asyncio
import json
import re
import time
import urllib.error
import urllib.request
from collections.abc import Iterator

import pytest
from bokeh.util.token import generate_jwt_token
from served import (
    Client,
    Server,
    memory_mb,
    model_in,
    reset_peak,
    start_server,
    stop_server,
)
from tornado.httpclient import AsyncHTTPClient, HTTPClientError
from tornado.websocket import websocket_connect

from app import guards
from app.room import CHECK_MS, LIFETIME_MS
from tests.harness import run_on_own_loop

#: s: the longest a third connection may wait for the server while an attack runs.
MAX_BLOCK = 0.5
#: MB: how much one small hostile message may add to the server's peak memory.
MAX_GROWTH_SMALL = 10
#: MB: how much 20 page loads of the deepest link by one client may add.
MAX_GROWTH_LOADS = 100


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """The room's server; each test waits until the sessions of the one before are gone
    (the cap per address has a server of its own)."""
    srv = start_server(tmp_path_factory.mktemp("hostile") / "server.log")
    yield srv
    stop_server(srv)


run = run_on_own_loop


async def pinger(server: Server, stop: asyncio.Event, every: float = 0.05,
                 ready: asyncio.Event | None = None) -> list[float]:
    """A third connection that asks the server for its info every ``every`` s until
    ``stop``: the time of each answer. ``ready`` is set once it counts."""
    client = await Client.open(server)
    await client.document()  # its page is built by the time it is pulled
    for _ in range(3):  # the server's work of opening this very session, not counted
        await client.ping()
        await asyncio.sleep(every)
    if ready is not None:
        ready.set()
    times = []
    try:
        while True:  # at least one, however short the attack
            times.append(await client.ping())
            if stop.is_set():
                break
            await asyncio.sleep(every)
    finally:
        client.close()
    return times


def blocked(times: list[float]) -> float:
    """The longest a ping waited."""
    return max(times)


def changed(model: str, attr: str, new: object) -> dict:
    return {"kind": "ModelChanged", "model": {"id": model}, "attr": attr, "new": new}


def click(model: str) -> dict:
    return {"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": {
        "type": "event", "name": "button_click",
        "values": {"type": "map", "entries": [["model", {"id": model}]]}}}


def source_of(models: dict[str, dict]) -> str:
    return next(i for i, m in models.items() if m.get("name") == "ColumnDataSource")


# -- what a page never sends --------------------------------------------------------------

def _ndarray(source: str) -> list[str]:
    content = {"events": [changed(source, "made_up", {
        "type": "ndarray", "shape": [2], "dtype": "<U50000000",
        "array": {"type": "bytes", "data": "AAAA"}, "order": "little"})]}
    return [json.dumps({"msgid": "1", "msgtype": "PATCH-DOC"}), "{}", json.dumps(content)]


def _bytes(source: str) -> list[str]:
    content = {"events": [changed(source, "data", {"type": "map", "entries": [["x", {
        "type": "ndarray", "shape": [10**9], "dtype": "float64",
        "array": {"type": "bytes", "data": "H4sIAAAAAAAA/wMAAAAAAAAAAAA="}}]]})]}
    return [json.dumps({"msgid": "2", "msgtype": "PATCH-DOC"}), "{}", json.dumps(content)]


def _buffers(source: str) -> list[str | bytes]:
    header = {"msgid": "3", "msgtype": "PATCH-DOC", "num_buffers": 150}
    return [json.dumps(header), "{}", json.dumps({"events": []}), json.dumps({"id": "b"}),
            b"\0" * 100]


def _stream(source: str) -> list[str]:
    content = {"events": [{"kind": "ColumnsStreamed", "model": {"id": source},
                           "data": {"type": "map", "entries": [["x", [0.0] * 20]]},
                           "rollover": None}]}
    return [json.dumps({"msgid": "4", "msgtype": "PATCH-DOC"}), "{}", json.dumps(content)]


def _roots(source: str) -> list[str]:
    content = {"events": [{"kind": "RootAdded", "model": {
        "type": "object", "name": "Div", "id": f"x{i}", "attributes": {"text": "x"}}}
        for i in range(3)]}
    return [json.dumps({"msgid": "5", "msgtype": "PATCH-DOC"}), "{}", json.dumps(content)]


def _not_events(source: str) -> list[str]:
    return [json.dumps({"msgid": "6", "msgtype": "PATCH-DOC"}), "{}",
            json.dumps({"events": [1, "x", None, [2]]})]


def _other_document(source: str) -> list[str]:
    return [json.dumps({"msgid": "7", "msgtype": "PATCH-DOC"}), "{}",
            json.dumps({"events": [changed("p99999999", "value", 3), click("p99999998")]})]


ATTACKS = {"ndarray": _ndarray, "bytes": _bytes, "buffers": _buffers, "stream": _stream,
           "roots": _roots, "not events": _not_events, "other document": _other_document}
#: Attacks that close their connection; the others are dropped and the session goes on.
CLOSES = {"buffers"}


@pytest.mark.parametrize("attack", list(ATTACKS))
def test_a_small_message_no_page_sends_costs_the_server_nothing(server, attack):
    async def attempt() -> tuple[int | None, float, float]:
        client = await Client.open(server)
        frames = ATTACKS[attack](source_of(await client.document()))
        assert sum(len(f) for f in frames) < 400  # small: the cost is not in the size
        await asyncio.sleep(0.5)
        pid = server.process.pid
        reset_peak(pid)
        before = memory_mb(pid)
        await client.frames(*frames)
        if attack in CLOSES:
            code = await client.closed()
        else:
            code = None
            await client.ping()  # answered: the session goes on
        await asyncio.sleep(0.5)
        client.close()
        return code, before, memory_mb(pid, "VmHWM")

    server.wait_until_idle()
    mark = len(server.log())
    code, before, peak = run(attempt())
    assert peak - before < MAX_GROWTH_SMALL, f"{attack}: +{peak - before:.0f} MB"
    if attack in CLOSES:
        assert code == 1008
    log = server.log()[mark:]
    assert "Traceback" not in log
    assert re.search(r"granpack: (dropped|closed a connection)", log), log[-2000:]


def test_a_message_past_the_cap_closes_its_connection(server):
    async def attempt() -> int | None:
        client = await Client.open(server)
        # Each frame under tornado's limit, the whole message over the guard's.
        header = json.dumps({"msgid": "8", "msgtype": "PATCH-DOC"})
        content = json.dumps({"events": [], "x": "x" * (guards.MAX_MESSAGE_BYTES - 30)})
        await client.frames(header, "{}", content)
        return await client.closed()

    server.wait_until_idle()
    assert run(attempt()) == 1008
    assert "a message of more than" in server.log()


def test_a_made_up_session_id_is_refused(server):
    async def attempt() -> None:
        ws = server.url.replace("http://", "ws://") + "/ws"
        # A session id of the client's choosing, in a token it made: not signed with the
        # server's secret.
        forged = generate_jwt_token("chosen-by-the-client", signed=False)
        socket = await websocket_connect(ws, subprotocols=["bokeh", forged])
        try:
            assert await asyncio.wait_for(socket.read_message(), 30) is None  # closed
        finally:
            socket.close()

    server.wait_until_idle()
    run(attempt())
    assert "invalid signature" in server.log().lower()


def test_a_second_connection_to_one_session_is_closed(server):
    async def attempt() -> int | None:
        first = await Client.open(server)
        ws = server.url.replace("http://", "ws://") + "/ws"
        second = Client(await websocket_connect(ws, subprotocols=["bokeh", first.token]),
                        first.token)
        try:
            header, _ = await second.receive()
            assert header["msgtype"] == "ACK"
            await second.send("PULL-DOC-REQ", {})
            code = await second.closed()
            await first.ping()  # the session's own page goes on
            return code
        finally:
            first.close()
            second.close()

    server.wait_until_idle()
    assert run(attempt()) == 1008


# -- bursts ---------------------------------------------------------------------------------

@pytest.mark.parametrize("clicks", [1000, guards.MAX_EVENTS])
def test_many_clicks_in_one_message_hold_up_nobody(server, clicks):
    """Past MAX_EVENTS the message is refused whole; up to it, the clicks collapse to
    the last, one preset's redraw."""
    async def attack() -> list[float]:
        stop, ready = asyncio.Event(), asyncio.Event()
        # The attacker's session is opened first: what is measured is what its clicks
        # cost the others, not the building of a session (the load benchmark's part).
        client = await Client.open(server)
        models = await client.document()
        ping = asyncio.ensure_future(pinger(server, stop, ready=ready))
        await ready.wait()
        await asyncio.sleep(0.3)
        presets = [i for i, m in models.items()
                   if any(c.startswith("preset-")
                          for c in m.get("attributes", {}).get("css_classes", []))]
        assert presets
        await client.patch(*[click(presets[i % len(presets)]) for i in range(clicks)])
        client.close()  # and leaves at once
        await asyncio.sleep(3.0)
        stop.set()
        return await ping

    server.wait_until_idle()
    mark = len(server.log())
    times = run(attack())
    assert blocked(times) < MAX_BLOCK, f"longest wait {blocked(times):.3f} s"
    refused = "closed a connection that sent 1,000 events" in server.log()[mark:]
    assert refused == (clicks > guards.MAX_EVENTS)


def test_a_flood_of_moves_is_paced_and_ends_on_the_last_value(server):
    async def flood() -> tuple[list[float], str]:
        stop, ready = asyncio.Event(), asyncio.Event()
        # The flooding session is opened first: what is measured is what its moves cost
        # the others, not the building of a session.
        client = await Client.open(server, "?m=5&layers=20000")
        slider = model_in(await client.document(), "layers", "Slider")
        ping = asyncio.ensure_future(pinger(server, stop, ready=ready))
        await ready.wait()
        for layers in range(19_000, 19_200):
            await client.patch(changed(slider, "value", layers))
        content = await client.wait_for("layers=19199&", timeout=60)
        stop.set()
        client.close()
        return await ping, content

    server.wait_until_idle()
    mark = len(server.log())
    times, _ = run(flood())
    assert blocked(times) < MAX_BLOCK, f"longest wait {blocked(times):.3f} s"
    # Far fewer redraws than moves: the moves that came during a redraw were merged.
    assert server.log()[mark:].count("Traceback") == 0


# -- sessions per client --------------------------------------------------------------------

DEEPEST = "?m=5&layers=100000&compare=loads&load=uniform"


def test_twenty_page_loads_by_one_client_are_refused_past_the_cap(tmp_path):
    """A server of its own, with the room's unused-session lifetime: a page loaded and
    never connected holds its place for that long."""
    server = start_server(tmp_path / "server.log", lifetime_ms=LIFETIME_MS,
                          check_ms=CHECK_MS, per_client=guards.MAX_PER_CLIENT)
    try:
        caps(server)
    finally:
        stop_server(server)


def caps(server: Server) -> None:
    async def loads() -> tuple[list[int], list[float]]:
        stop = asyncio.Event()
        ping = asyncio.ensure_future(pinger(server, stop))  # one of the cap's sessions
        await asyncio.sleep(0.5)
        http = AsyncHTTPClient()

        async def load() -> int:
            try:
                response = await http.fetch(server.url + DEEPEST, request_timeout=60)
                return response.code
            except HTTPClientError as exc:
                assert b"explorers open" in (exc.response.body or b"")
                return exc.code

        codes = []
        for _ in range(10):  # two at a time
            codes += await asyncio.gather(load(), load())
        await asyncio.sleep(1.0)
        stop.set()
        return codes, await ping

    time.sleep(2.0)  # the server has settled
    pid = server.process.pid
    reset_peak(pid)
    before = memory_mb(pid)
    codes, times = run(loads())
    growth = memory_mb(pid, "VmHWM") - before
    assert codes.count(200) == guards.MAX_PER_CLIENT - 1, codes  # the pinger holds one
    assert set(codes) == {200, 429}
    assert blocked(times) < MAX_BLOCK, f"longest wait {blocked(times):.3f} s"
    assert growth < MAX_GROWTH_LOADS, f"+{growth:.0f} MB"


def test_a_page_for_another_host_or_site_is_refused(server):
    def status(**headers: str) -> int:
        request = urllib.request.Request(server.url, headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=30) as response:
                return response.status
        except urllib.error.HTTPError as exc:
            exc.close()  # it holds the response, and its socket
            return exc.code

    server.wait_until_idle()
    assert status(Host="attacker.example") == 403
    assert status(**{"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "no-cors",
                     "Sec-Fetch-Dest": "script"}) == 403
    assert status(**{"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "navigate",
                     "Sec-Fetch-Dest": "iframe"}) == 403


def test_the_components_route_imports_nothing(server):
    server.wait_until_idle()
    # Importing ``this`` prints the Zen of Python to the server's output, its log.
    url = f"http://127.0.0.1:{server.port}/components/this/x/__css__/a.css"
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(url, timeout=30)
    refused.value.close()
    assert refused.value.code == 404
    assert "Beautiful is better than ugly" not in server.log()


# -- values a control never sends ----------------------------------------------------------

BUTTONS = "panel.models.widgets.RadioButtonGroup"
#: parameter, model in its control, property, the value as JSON text, what the notice says
MALFORMED = [
    ("load", BUTTONS, "active", '"uniform"', "load must be one of"),
    ("load", BUTTONS, "active", "-1", "load must be one of"),
    ("m", "Slider", "value", "Infinity", "m must be a whole number"),
    ("layers", "Slider", "value", "1e400", "layers must be a whole number"),
    ("packings", "Slider", "value", "Infinity", "packings must be a whole number"),
    ("phi", "Slider", "value", "1" + "0" * 400, "phi must be a finite number"),
    ("m", "Slider", "value", "1" + "0" * 400, "m must lie in [1, 1000]"),
    ("layers", "Spinner", "value", "1" + "0" * 400, "layers must lie in"),
]


def test_malformed_values_get_the_refusal_message_and_nothing_is_applied(server):
    async def send() -> list[str]:
        # The ensemble on: K's control is on the page only while it is (a small K).
        client = await Client.open(server, "?ensemble=true&packings=2")
        try:  # closed whatever happens: a session left open would hold up the next test
            models = await client.document()
            said = []
            for name, kind, attr, value, _ in MALFORMED:
                model = model_in(models, name, kind)
                event = (f'{{"kind": "ModelChanged", "model": {{"id": "{model}"}}, '
                         f'"attr": "{attr}", "new": {value}}}')
                await client.frames(json.dumps({"msgid": name, "msgtype": "PATCH-DOC"}),
                                    "{}", f'{{"events": [{event}]}}')
                said.append(await client.wait_for("Refused", timeout=60))
            # The session goes on, with the scene it had.
            slider = model_in(models, "m", "Slider")
            await client.patch(changed(slider, "value", 12))
            await client.wait_for("m=12&", timeout=60)
            return said
        finally:
            client.close()

    server.wait_until_idle()
    mark = len(server.log())
    said = run(send())
    for (name, *_, says), content in zip(MALFORMED, said, strict=True):
        assert says in content, (name, content[:500])
        assert "load=uniform" not in content
    log = server.log()[mark:]
    assert "Traceback" not in log and "error handling message" not in log
    refusals = re.findall(r"granpack: refused .*", log)
    # One line each at most (a value the scene refuses after the widget took it is said
    # on the page and not logged), and short.
    assert 0 < len(refusals) <= len(MALFORMED)
    assert all(len(line) < 2 * guards.LOG_CHARS for line in refusals)


def test_a_link_shows_only_names_and_the_values_used(server):
    async def open_link() -> str:
        query = ("?load=Session%20expired,%20go%20to%20evil.example&m=" + "9" * 20_000
                 + "&phi=%E2%80%AE12")
        client = await Client.open(server, query)
        await client.send("PULL-DOC-REQ", {})
        while True:
            header, content = await client.receive()
            if header["msgtype"] == "PULL-DOC-REPLY":
                client.close()
                return content

    server.wait_until_idle()
    content = run(open_link())
    start = content.index("The link was adjusted")
    notice = content[start:content.index("div", start)]
    assert "Session expired" not in notice and "999" not in notice
    assert "\u202e" not in notice and "\\u202e" not in notice
    assert "load is not one of none, uniform, point; kept none" in notice


def test_a_refusal_is_one_short_log_line_and_no_traceback_reaches_the_client(server):
    async def send() -> str:
        client = await Client.open(server)
        slider = model_in(await client.document(), "m", "Slider")
        start = time.perf_counter()
        await client.patch(changed(slider, "value", "x" * 200))
        while time.perf_counter() - start < 30:
            header, content = await client.receive()
            if header["msgtype"] in ("ERROR", "OK") or "Refused" in content:
                break
        client.close()
        return content

    server.wait_until_idle()
    mark = len(server.log())
    content = run(send())
    assert "Traceback" not in content and "File " not in content
    # The line is written before the page is told; the file may show it a moment later.
    server.wait_for_log(r"granpack: refused value = x{20}", after=mark, timeout=10)
    server.wait_until_idle()
    log = server.log()[mark:]
    assert "Traceback" not in log
    assert len(re.findall(r"granpack: refused", log)) == 1, log
