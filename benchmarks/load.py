"""A room on one server: 20 sessions at once, each moving sliders 100 times, then the
same room beside a hostile session.

Serves the explorer on a free port of 127.0.0.1 with the README's room command
(``python -m app.room``; the caps per address and in all raised, since every client
here comes from 127.0.0.1), opens
20 sessions at once as 20 browser tabs would (the page, then Bokeh's websocket
protocol, spoken directly: 20 browsers would compete with the server for the same
cores, and Bokeh's Python client runs one blocking loop per session), and in each
moves the sliders 100 times in turn (friction, internal friction, m, layers, load),
waiting after each move until the server has sent back the redrawn picture. Prints:

* errors: moves with no redraw within 30 s, redraws of another scene, refusals, and
  errors in the server's log -- all must be 0;
* redraw latency, median and 95th percentile: from the move leaving the client to the
  status line of the redrawn picture arriving, ms;
* the server's resident memory (VmRSS of /proc/<pid>/status) before any session, at
  its peak (VmHWM) and after the sessions closed and the server cleaned them up.

A room of as many sessions moving 5 times warms the server up first, unreported. The
last room runs beside one hostile session, which as fast as it can sends messages of
100 clicks on the preset buttons (the most one message may hold) and moves of the
deepest scene the explorer draws with "compare: other loads" (m = 5, 10 000 layers),
without waiting for a redraw; the rooms' redraw p95 are printed side by side.

    python benchmarks/load.py [--sessions 20] [--moves 100] [--no-hostile] [--num-procs 2]

A benchmark, not a test: it asserts nothing, it prints.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests' harness: its server start and Bokeh client

from tests.harness import (  # noqa: E402
    BokehClient,
    free_port,
    logs_folder,
    memory_mb,
    model_in,
    panel_serve_command,
    room_command,
    start_served,
)

#: The room's session lifetime (app.room's defaults).
LIFETIME_MS, CHECK_MS = 15_000, 5_000
#: Caps for the benchmark: every session comes from 127.0.0.1.
BENCH_CAP = 100
TIMEOUT = 30.0  # s: a move with no redraw by then is an error
#: The sliders moved in turn, and the two values each moves between.
MOVES = (("phi", 15.0, 16.0), ("eps", 15.0, 14.0), ("m", 10, 11), ("layers", 60, 70),
         ("magnitude", 100.0, 110.0))


def serve(port: int, log: Path, extra: list[str], procs: int = 1) -> subprocess.Popen:
    """The room command on ``port`` with ``procs`` serving processes (with ``extra``
    options: then ``panel serve app`` with the room's session lifetime), answering."""
    command = (room_command(port, "--max-per-client", str(BENCH_CAP),
                            "--max-sessions", str(BENCH_CAP), "--num-procs", str(procs))
               if not extra else
               panel_serve_command(port, "--unused-session-lifetime", str(LIFETIME_MS),
                                   "--check-unused-sessions", str(CHECK_MS), *extra))
    return start_served(command, port, log)


@dataclass
class Student:
    """One session: its latencies (s) and what went wrong."""

    latencies: list[float] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def slider_ids(models: dict[str, dict]) -> dict[str, str]:
    """The id of the slider inside each control moved by the benchmark."""
    return {name: model_in(models, name, "Slider") for name, *_ in MOVES}


async def student(url: str, moves: int, start: asyncio.Event, ready: list, out: Student,
                  tabs: list[BokehClient]) -> None:
    """Open a tab, then move its sliders ``moves`` times, each after the last redraw."""
    try:
        # A load on top: its size is one of the sliders moved, and on the page only then.
        tab = await BokehClient.open(url, "?load=uniform")
        tabs.append(tab)
        sliders = slider_ids(await tab.document())
    except Exception as exc:  # the session could not be opened at all
        out.errors.append(f"open: {exc!r}")
        ready.append(None)
        return
    ready.append(tab)
    await start.wait()
    try:
        for i in range(moves):
            name, a, b = MOVES[i % len(MOVES)]
            value = b if (i // len(MOVES)) % 2 == 0 else a
            text = f"{value:g}" if isinstance(value, float) else str(value)
            t0 = time.perf_counter()
            await tab.send("PATCH-DOC", {"events": [
                {"kind": "ModelChanged", "model": {"id": sliders[name]}, "attr": "value",
                 "new": value}]})
            # The status line's query names the scene of the redrawn picture.
            try:
                await tab.wait_for(f"{name}={text}&", TIMEOUT)
                out.latencies.append(time.perf_counter() - t0)
            except TimeoutError:
                out.errors.append(f"move {i}: no redraw of {name} = {text} in {TIMEOUT:g} s")
    except Exception as exc:
        out.errors.append(f"{type(exc).__name__}: {exc}")


#: Clicks in one hostile message: the most the server takes in one (more close it).
CLICKS = 100
#: The hostile session's deepest scene with "compare: other loads": m = 5 and the most
#: layers the explorer's cost cap draws with four compared curves.
HOSTILE_M, HOSTILE_LAYERS = 5, 10_000


def _click(model: str) -> dict:
    return {"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": {
        "type": "event", "name": "button_click",
        "values": {"type": "map", "entries": [["model", {"id": model}]]}}}


def _controls(models: dict[str, dict], css: str) -> list[str]:
    return [i for i, m in models.items()
            if any(c.startswith(css) for c in m.get("attributes", {}).get("css_classes", []))]


async def hostile(url: str, stop: asyncio.Event, sent: list[int]) -> None:
    """Until ``stop``: 1000 preset clicks in one message, then deep scenes, as fast as
    the socket takes them; reads (and drops) what the server sends back."""
    tab = await BokehClient.open(url, "?load=uniform")
    models = await tab.document()
    presets = _controls(models, "preset-")
    sliders = slider_ids(models)
    # The deepest scenes compare other loads: that control is folded under "More
    # controls" and reaches the page when the card is opened, as a person would.
    card = _controls(models, "more-controls")[0]
    await tab.send("PATCH-DOC", {"events": [{"kind": "ModelChanged", "model": {"id": card},
                                             "attr": "collapsed", "new": False}]})
    models.update(_objects(json.loads(await tab.wait_for("control-compare"))))
    compare = next(i for i in models if models[i].get("name", "").endswith("RadioButtonGroup")
                   and i in _inside(models, "control-compare"))

    async def drain() -> None:
        try:
            while True:
                await tab.receive()
        except (ConnectionError, TimeoutError, asyncio.CancelledError):
            pass
    reader = asyncio.ensure_future(drain())
    try:
        while not stop.is_set():
            await tab.send("PATCH-DOC", {"events": [_click(presets[i % len(presets)])
                                                    for i in range(CLICKS)]})
            await tab.send("PATCH-DOC", {"events": [
                {"kind": "ModelChanged", "model": {"id": compare}, "attr": "active", "new": 1},
                {"kind": "ModelChanged", "model": {"id": sliders["m"]}, "attr": "value",
                 "new": HOSTILE_M}]})
            for i in range(20):
                await tab.send("PATCH-DOC", {"events": [{
                    "kind": "ModelChanged", "model": {"id": sliders["layers"]},
                    "attr": "value", "new": HOSTILE_LAYERS - i % 2}]})
                await asyncio.sleep(0.005)
            sent[0] += 22
    except Exception as exc:  # the server closed it: a hostile session may be dropped
        print(f"hostile session ended: {type(exc).__name__}: {exc}")
    finally:
        reader.cancel()
        tab.close()


def _objects(tree: object) -> dict[str, dict]:
    """Every model defined anywhere in a message's content, by id."""
    found: dict[str, dict] = {}
    stack = [tree]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if item.get("type") == "object" and "id" in item:
                found[item["id"]] = item
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return found


def _inside(models: dict[str, dict], css: str) -> set[str]:
    """Ids of every model inside the control with class ``css``."""
    root = next(m for m in models.values()
                if css in m.get("attributes", {}).get("css_classes", []))
    found, stack = set(), [root]
    while stack:
        m = models.get(stack.pop()["id"], {})
        found.add(m.get("id"))
        stack.extend(m.get("attributes", {}).get("children", []))
    return found


async def room(url: str, sessions: int, moves: int,
               with_hostile: bool = False) -> tuple[list[Student], float]:
    """Open ``sessions`` tabs, start their moves together (beside a hostile session if
    ``with_hostile``), close them; the wall time."""
    students = [Student() for _ in range(sessions)]
    start, ready, tabs = asyncio.Event(), [], []
    tasks = [asyncio.ensure_future(student(url, moves, start, ready, s, tabs))
             for s in students]
    while len(ready) < sessions:
        await asyncio.sleep(0.05)
    stop, sent = asyncio.Event(), [0]
    attack = asyncio.ensure_future(hostile(url, stop, sent)) if with_hostile else None
    if attack is not None:
        await asyncio.sleep(2.0)  # the attack is under way before the room starts
    t0 = time.perf_counter()
    start.set()
    await asyncio.gather(*tasks)
    wall = time.perf_counter() - t0
    stop.set()
    if attack is not None:
        await attack
        print(f"hostile session: {sent[0]} messages sent during the room")
    for tab in tabs:
        tab.close()
    return students, wall


def server_errors(log: str) -> list[str]:
    return [line for line in log.splitlines()
            if re.search(r"error handling message|Traceback|Exception in callback", line)]


def p95(values: list[float]) -> float:
    return statistics.quantiles(values, n=20, method="inclusive")[-1]


def wait_for_cleanup(log: Path, closed: int) -> int:
    """Wait until ``closed`` sessions have been cleaned up; explorers still alive, in
    all serving processes (each logs its own count after its process id)."""
    deadline = time.monotonic() + 3 * (LIFETIME_MS + CHECK_MS) / 1e3
    while True:
        lines = re.findall(r"(\d+) granpack: session \S+ closed; (\d+) explorer\(s\) alive",
                           log.read_text())
        alive = sum(int(n) for n in dict(lines).values())  # the last count of each
        if (len(lines) >= closed and alive == 0) or time.monotonic() > deadline:
            time.sleep(1.0)  # the last clean-up's garbage collection has run by now
            return alive if lines else -1
        time.sleep(0.5)


def server_mb(pid: int, field: str = "VmRSS") -> float:
    """A memory figure of the server: of process ``pid`` and the processes serving from
    it (``--num-procs``: forked, so they run the room's command line; the DEM's
    workers are spawned and do not), MB. Of ``VmHWM``: the sum of each one's peak."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    serving = [int(c) for c in children
               if "app.room" in Path(f"/proc/{c}/cmdline").read_text()]
    return sum(memory_mb(p, field) for p in (pid, *serving))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--moves", type=int, default=100, help="slider moves per session")
    parser.add_argument("--rounds", type=int, default=2,
                        help="rooms one after the other: memory must not grow between them; "
                             "the last beside the hostile session")
    parser.add_argument("--no-hostile", action="store_true",
                        help="no hostile session beside the last room")
    parser.add_argument("--num-procs", type=int, default=1,
                        help="serving processes (the room's --num-procs)")
    parser.add_argument("--threads", type=int, default=0,
                        help="panel serve --num-threads (0: the room command, none)")
    parser.add_argument("--keep-logs", action="store_true",
                        help="keep the servers' logs (kept anyway if the run fails)")
    args = parser.parse_args()
    with logs_folder("granpack-load-", args.keep_logs) as folder:
        measure_rooms(folder / "server.log", args)


def measure_rooms(log: Path, args: argparse.Namespace) -> None:
    port = free_port()
    url = f"http://127.0.0.1:{port}/app"
    extra = ["--num-threads", str(args.threads)] if args.threads else []
    server = serve(port, log, extra, args.num_procs)
    rounds = []
    try:
        time.sleep(2.0)
        idle = server_mb(server.pid)
        # One tab opened and closed first: the app's modules are imported on first use.
        asyncio.run(room(url, 1, 1))
        alive = wait_for_cleanup(log, 1)
        warm = server_mb(server.pid)
        # Then a whole room, briefly: the first of everything (compiled sweeps, caches)
        # is not a room's cost.
        asyncio.run(room(url, args.sessions, 5))
        closed = 1 + args.sessions
        alive = wait_for_cleanup(log, closed)
        for i in range(args.rounds):
            attacked = not args.no_hostile and i == args.rounds - 1 and args.rounds > 1
            students, wall = asyncio.run(room(url, args.sessions, args.moves, attacked))
            peak = server_mb(server.pid, "VmHWM")
            closed += args.sessions
            alive = wait_for_cleanup(log, closed)
            rounds.append((students, wall, peak, server_mb(server.pid), alive, attacked))
        text = log.read_text()
    finally:
        server.terminate()
        server.wait(timeout=30)

    print(f"{args.rounds} x {args.sessions} sessions at once, {args.moves} slider moves "
          f"each, one server of {args.num_procs} process(es)"
          f"{f' with --num-threads {args.threads}' if args.threads else ''}")
    print(f"server memory (RSS): idle {idle:.0f} MB, after one session {warm:.0f} MB")
    all_errors = server_errors(text)
    p95s = {}
    for i, (students, wall, peak, after, alive, attacked) in enumerate(rounds, 1):
        latencies = [1e3 * x for s in students for x in s.latencies]
        errors = [e for s in students for e in s.errors]
        all_errors += errors
        p95s[attacked] = p95(latencies)
        for e in errors[:3]:
            print(f"  round {i}: {e}")
        print(f"round {i}{' (beside the hostile session)' if attacked else ''}: "
              f"{wall:.1f} s, errors {len(errors)}, redraw latency median "
              f"{statistics.median(latencies):.0f} ms, 95th percentile {p95(latencies):.0f} ms "
              f"({len(latencies)} redraws); memory peak {peak:.0f} MB, after the sessions "
              f"closed {after:.0f} MB ({alive} explorers alive)")
    if len(p95s) == 2:
        print(f"redraw p95 without / with the hostile session: {p95s[False]:.0f} / "
              f"{p95s[True]:.0f} ms ({p95s[True] / p95s[False]:.2f}x); server peak memory "
              f"{max(r[2] for r in rounds):.0f} MB")
    print(f"errors: {len(all_errors)}")
    for e in all_errors[:10]:
        print(f"  {e}")


if __name__ == "__main__":
    main()
