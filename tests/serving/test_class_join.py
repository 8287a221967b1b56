"""A class opening the link at once: every new session gets its document, and a session
already open keeps being answered while they are built."""

from __future__ import annotations

import asyncio
import time

from served import Client, models_named
from tornado.httpclient import AsyncHTTPClient

from tests.harness import run_on_own_loop

#: Sessions opened at once (the test server lets 127.0.0.1 hold 12).
BATCH = 5
#: s: the longest an open session may wait for an answer here (the benchmark measures).
GENEROUS = 60.0


async def _join(server) -> tuple[list[float], list[tuple[float, float]], list[int]]:
    """Open BATCH sessions at once beside a pinging one: when each had its document,
    each ping (sent, answered), and each document's slider count."""
    teacher = await Client.open(server)
    await teacher.document()
    done: list[float] = []
    pings: list[tuple[float, float]] = []
    sliders: list[int] = []
    stop = asyncio.Event()

    async def ping() -> None:
        while not stop.is_set():
            sent = time.perf_counter()
            await teacher.ping(GENEROUS)
            pings.append((sent, time.perf_counter()))
            await asyncio.sleep(0.02)

    async def student() -> None:
        tab = await Client.open(server)
        try:
            models = await tab.document()
            done.append(time.perf_counter())
            sliders.append(len(models_named(models, "Slider")))
        finally:
            tab.close()

    pinger = asyncio.ensure_future(ping())
    await asyncio.sleep(0.2)
    await asyncio.gather(*(student() for _ in range(BATCH)))
    stop.set()
    await pinger
    teacher.close()
    return done, pings, sliders


def test_a_batch_of_sessions_opened_at_once_all_get_their_documents(server):
    done, pings, sliders = run_on_own_loop(_join(server))
    assert len(done) == BATCH
    assert all(n == sliders[0] and n > 0 for n in sliders)  # each the whole page
    # The open session kept being answered while the others were built (on the build
    # worker, ``app/session_build.py``), not only between builds: built on the event
    # loop, 5 sessions let through 4 or 5 pings in 16-22 s, the longest wait 15-20 s;
    # built off it, 55 or more, the longest wait a tenth of the batch's time.
    start, last = pings[0][0], max(done)
    during = [(sent, answered) for sent, answered in pings if answered < last]
    assert len(during) >= 3 * BATCH, (len(during), last - start)
    worst = max(answered - sent for sent, answered in pings)
    assert worst < 0.5 * (last - start), (worst, last - start)
    server.wait_until_idle()


#: Page requests sent together (the teacher's session is the twelfth place).
PAGES = 10


async def _pages_beside_a_ping(server) -> tuple[int, int]:
    """PAGES page requests sent together, then a ping from an open session: how many
    pages had come back when the ping was answered, and how many in all."""
    teacher = await Client.open(server)
    await teacher.document()
    back = 0

    async def page() -> None:
        nonlocal back
        await AsyncHTTPClient().fetch(server.url, request_timeout=GENEROUS)
        back += 1

    pages = [asyncio.ensure_future(page()) for _ in range(PAGES)]
    await asyncio.sleep(0.01)  # every request on its way, the first being made
    await teacher.ping(GENEROUS)
    before_the_ping = back
    await asyncio.gather(*pages)
    teacher.close()
    return before_the_ping, back


def test_an_open_session_is_answered_between_the_pages_of_a_class_not_after_them(server):
    # Made back to back, the pages all came back before the ping was read; made one at
    # a time, each in a turn of the event loop of its own, the ping comes after one or
    # two of them.
    before_the_ping, back = run_on_own_loop(_pages_beside_a_ping(server))
    assert back == PAGES
    assert before_the_ping <= PAGES // 2, before_the_ping
    server.wait_until_idle()
