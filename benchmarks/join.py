"""A class opening the link at once: 20 and 30 sessions beside one that moves a slider.

Serves the explorer with the room command (the caps raised: every client here is
127.0.0.1; ``--num-procs`` passed on) and, for comparison, a bare Panel page served by
plain ``panel serve``: a FastListTemplate with a sidebar of 8 sliders and two Bokeh
plots, one of 1200 segments, written to a temporary folder. Both are served at once: one
tab alone, 12 of each in turn; then for each server, 10 tabs one every second and one
every half second, then 20 and 30 tabs opened at once beside an open session that keeps
moving a slider (the explorer) or asking the server for its info (the bare page). Each
tab closes once it has its document (the 10 once the last has its own). Prints the time
from a tab's page request to its document
(median and last) and the open session's worst wait for an answer while they join, and
in the AFTER_S s after the last has its document (the server's count of the closed
sessions, a full garbage collection, falls there unless it waits for a lull), s.

    python benchmarks/join.py [--batches 20 30] [--num-procs 1] [--on-loop]

``--on-loop`` measures the explorer with every page built on the event loop instead, as
Bokeh builds it by default (``GRANPACK_BUILD_ON_LOOP``, ``app/session_build.py``).

A benchmark, not a test: it asserts nothing, it prints. The slider moves of 20 sessions
at once are ``benchmarks/load.py``.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import time
from pathlib import Path

from tornado.httpclient import AsyncHTTPClient

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.session_build import BUILD_ON_LOOP_ENV  # noqa: E402
from tests.harness import (  # noqa: E402
    BokehClient,
    free_port,
    logs_folder,
    model_in,
    room_command,
    start_served,
    stop_served,
)

CAP = 200
#: s: how long a tab waits for its page (a browser waits minutes; the tests' 60 s would
#: cut the last of 30 tabs short).
PAGE_TIMEOUT = 600.0
#: One tab alone, this many of each server's in turn (:func:`alone_in_turn`).
ALONE_TABS = 12
#: Tabs opened one after another, and the seconds between them (:func:`trickle`).
TRICKLE_TABS, TRICKLE_S = 10, (1.0, 0.5)
#: s: how long the open session keeps moving once the last tab has its document: past
#: the 2 s of quiet after which the server counts the closed sessions (app.serving).
AFTER_S = 5.0
BARE_PAGE = '''
import numpy as np
import panel as pn
from bokeh.plotting import figure

pn.extension(design="native")
sliders = [pn.widgets.FloatSlider(name=f"slider {i}", start=0, end=10, value=5)
           for i in range(8)]
x = np.linspace(0, 1, 1201)
lines = figure(height=300, sizing_mode="stretch_width")
lines.segment(x[:-1], np.sin(x[:-1] * 9), x[1:], np.sin(x[1:] * 9))
points = figure(height=300, sizing_mode="stretch_width")
points.line(x, np.cos(x * 5))
pn.template.FastListTemplate(title="bare", sidebar=sliders,
                             main=[pn.pane.Bokeh(lines), pn.pane.Bokeh(points)]).servable()
'''


async def _tab(url: str) -> float:
    t0 = time.perf_counter()
    tab = await BokehClient.open(url, timeout=PAGE_TIMEOUT)
    try:
        await tab.document(PAGE_TIMEOUT)
        return time.perf_counter() - t0
    finally:
        tab.close()


async def batch(url: str, n: int, slider: bool) -> tuple[list[float], float, float]:
    """``n`` tabs at once beside an open one: their times to the document, and the open
    one's worst wait (a slider move redrawn, or a server-info request answered) while
    they join and in the AFTER_S s after."""
    teacher = await BokehClient.open(url)
    models = await teacher.document()
    phi = model_in(models, "phi", "Slider") if slider else None
    worst, stop = 0.0, asyncio.Event()

    async def keep_moving() -> None:
        nonlocal worst
        i = 0
        while not stop.is_set():
            t0 = time.perf_counter()
            if phi is None:
                await teacher.ping()
            else:
                value = 16.0 if i % 2 == 0 else 15.0
                await teacher.patch({"kind": "ModelChanged", "model": {"id": phi},
                                     "attr": "value", "new": value})
                await teacher.wait_for(f"phi={value:g}&", PAGE_TIMEOUT)
            worst = max(worst, time.perf_counter() - t0)
            i += 1
            await asyncio.sleep(0.05)

    mover = asyncio.ensure_future(keep_moving())
    await asyncio.sleep(0.5)
    times = await asyncio.gather(*(_tab(url) for _ in range(n)))
    joining, worst = worst, 0.0  # a move under way when the last joined counts after
    await asyncio.sleep(AFTER_S)
    stop.set()
    await mover
    teacher.close()
    return list(times), joining, worst


async def trickle(url: str, n: int, every_s: float) -> list[float]:
    """``n`` tabs, one every ``every_s`` s, as a class opens a link read off the board:
    each tab's time to its document; each stays open until the last has its own."""
    tabs: list[BokehClient] = []

    async def one(delay: float) -> float:
        await asyncio.sleep(delay)
        t0 = time.perf_counter()
        tab = await BokehClient.open(url, timeout=PAGE_TIMEOUT)
        tabs.append(tab)
        await tab.document(PAGE_TIMEOUT)
        return time.perf_counter() - t0

    try:
        return list(await asyncio.gather(*(one(i * every_s) for i in range(n))))
    finally:
        for tab in tabs:
            tab.close()


def alone_in_turn(servers: dict[str, str], n: int) -> None:
    """One tab alone at a time, ``n`` of each server's, in turn a second apart, so that
    the machine's drift slows both alike: the median and quartiles, and the ratio."""
    times: dict[str, list[float]] = {name: [] for name in servers}
    for _ in range(n):
        for name, url in servers.items():
            times[name].append(asyncio.run(_tab(url)))
            time.sleep(1.0)
    for name, seconds in times.items():
        q1, median, q3 = statistics.quantiles(seconds, n=4)
        print(f"{name}: one tab alone {median:.2f} s (quartiles {q1:.2f}-{q3:.2f}, {n} tabs)")
    first, *_, last = (statistics.median(seconds) for seconds in times.values())
    print(f"one tab alone, explorer / bare page: {first / last:.2f} x")


def measure(name: str, url: str, batches: list[int], slider: bool) -> None:
    for every in TRICKLE_S:
        times = asyncio.run(trickle(url, TRICKLE_TABS, every))
        print(f"{name}: {TRICKLE_TABS} tabs, one every {every:g} s: document median "
              f"{statistics.median(times):.2f} s, last {max(times):.2f} s")
        time.sleep(5.0)
    for n in batches:
        times, worst, after = asyncio.run(batch(url, n, slider))
        print(f"{name}: {n} tabs at once: document median {statistics.median(times):.2f} s, "
              f"last {max(times):.2f} s; the open session's worst wait {worst:.2f} s, "
              f"{after:.2f} s in the {AFTER_S:g} s after")
        time.sleep(5.0)


def main() -> None:
    # Every tab's page request at once: tornado's client queues past 10 by default, and a
    # request still queued when its time is up fails on the client's side, not the server's.
    AsyncHTTPClient.configure(None, max_clients=CAP)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batches", type=int, nargs="+", default=[20, 30])
    parser.add_argument("--num-procs", type=int, default=1)
    parser.add_argument("--on-loop", action="store_true",
                        help="measure the explorer with its pages built on the loop")
    parser.add_argument("--keep-logs", action="store_true",
                        help="keep the servers' logs (kept anyway if the run fails)")
    args = parser.parse_args()
    with logs_folder("granpack-join-", args.keep_logs) as folder:
        compare(folder, args)


def compare(folder: Path, args: argparse.Namespace) -> None:
    (folder / "bare.py").write_text(BARE_PAGE)
    port, bare_port = free_port(), free_port()
    room = start_served(room_command(port, "--max-per-client", str(CAP), "--max-sessions",
                                     str(CAP), "--num-procs", str(args.num_procs)),
                        port, folder / "room.log",
                        env={BUILD_ON_LOOP_ENV: "1"} if args.on_loop else None)
    bare = None
    try:
        bare = start_served([sys.executable, "-m", "panel", "serve", str(folder / "bare.py"),
                             "--port", str(bare_port), "--address", "127.0.0.1",
                             "--allow-websocket-origin", f"127.0.0.1:{bare_port}"],
                            bare_port, folder / "bare.log")
        where = "on the loop" if args.on_loop else "off the loop"
        explorer = f"explorer built {where} (--num-procs {args.num_procs})"
        servers = {explorer: f"http://127.0.0.1:{port}/app",
                   "bare Panel page": f"http://127.0.0.1:{bare_port}/bare"}
        for url in servers.values():
            asyncio.run(_tab(url))  # the first of everything
        alone_in_turn(servers, ALONE_TABS)
        measure(explorer, servers[explorer], args.batches, slider=True)
        measure("bare Panel page", servers["bare Panel page"], args.batches, slider=False)
    finally:
        stop_served(room)
        if bare is not None:
            stop_served(bare)


if __name__ == "__main__":
    main()
