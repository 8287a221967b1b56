"""The behaviours the room's wrappers of Bokeh and Panel need, on a served room.

``app/panel_workarounds.py`` wraps three server methods; these tests fail when a release
changes what a wrapper relies on: that every page GET makes its session in
``SessionHandler.get_session`` (the caps and their 429), that a destroyed session's
document is told (the place it held is free again), and that a value a control's box
sends past its parameter's bounds is read by the guard before Panel, with the
explorer's message.
"""

from __future__ import annotations

import time
import urllib.error
import urllib.request

from served import Client, model_in, start_server, stop_server
from tornado.httpclient import AsyncHTTPClient

from tests.harness import run_on_own_loop

PER_CLIENT = 2
#: ms a session never connected is kept: longer than the page loads of the test take.
LIFETIME_MS = 8000


def status(url: str) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(url, timeout=60) as response:
            return response.status, ""
    except urllib.error.HTTPError as exc:
        body = exc.read().decode("utf-8", "replace")
        exc.close()
        return exc.code, body


def test_past_the_cap_a_page_gets_429_and_a_destroyed_sessions_place_is_free(tmp_path):
    server = start_server(tmp_path / "server.log", lifetime_ms=LIFETIME_MS,
                          per_client=PER_CLIENT)
    try:
        codes = [status(server.url) for _ in range(PER_CLIENT + 1)]
        assert [code for code, _ in codes] == [200] * PER_CLIENT + [429]
        assert "Too many explorers open" in codes[-1][1]
        # Never connected, both sessions are destroyed after their unused lifetime, and
        # the document of each tells the doors so.
        mark = 0
        for _ in range(PER_CLIENT):
            mark = server.wait_for_log(r"session \S+ closed", mark).end()
        assert status(server.url)[0] == 200  # their places are free again
        assert "Traceback" not in server.log()
    finally:
        stop_server(server)


def test_a_reloaded_tab_frees_its_place_and_an_address_holds_at_most_twice_the_cap(tmp_path):
    """A tab closed or reloaded keeps its session until the unused-session lifetime has
    passed: four quick reloads of one tab were refused as "Too many explorers open".
    Now a session whose drawn page has gone counts only against twice the cap."""
    server = start_server(tmp_path / "server.log", lifetime_ms=60_000, per_client=PER_CLIENT)

    async def draw_and_leave() -> None:
        try:
            for _ in range(PER_CLIENT):
                tab = await Client.open(server)
                await tab.document()
                tab.close()
        finally:
            AsyncHTTPClient().close()

    try:
        run_on_own_loop(draw_and_leave())  # the cap's tabs drawn, then reloaded
        deadline = time.monotonic() + 10.0  # until the server has seen them go
        while (code := status(server.url)[0]) != 200 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert code == 200
        assert status(server.url)[0] == 200  # a second new page beside them
        code, body = status(server.url)
        assert code == 429 and "Too many explorers open" in body  # twice the cap held
        assert "Traceback" not in server.log()
    finally:
        stop_server(server)


def test_a_typed_value_past_a_boxs_bounds_is_refused_in_the_scenes_words(server):
    async def send() -> str:
        try:
            client = await Client.open(server)
            box = model_in(await client.document(), "m", "Spinner")
            # As the browser sends a typed value: the box's value and its throttled value,
            # which the server never holds one of.
            await client.patch(*({"kind": "ModelChanged", "model": {"id": box}, "attr": attr,
                                  "new": 5000} for attr in ("value", "value_throttled")))
            said = await client.wait_for("Refused", timeout=60)
            client.close()
            return said
        finally:
            AsyncHTTPClient().close()

    server.wait_until_idle()
    mark = len(server.log())
    said = run_on_own_loop(send())
    assert "m must lie in [1, 1000]; got 5000" in said
    log = server.log()[mark:]
    assert "granpack: refused value = 5000" in log
    assert "granpack: refused value_throttled = 5000" in log
    assert "Traceback" not in log and "Callback failed" not in log
