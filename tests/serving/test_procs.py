"""A room served from two processes (``python -m app.room --num-procs 2``) keeps its caps:
the sessions of one address are counted by both processes together; and a page whose
websocket never reaches a busy process is not built there."""

from __future__ import annotations

import asyncio
import re
import signal
import time
import urllib.error
import urllib.request
from pathlib import Path

from served import Client, free_port, room_command, start_served, stop_served

from app.room import DOORS_PREFIX
from tests.harness import BokehClient, run_on_own_loop

PER_CLIENT = 4


def children_of(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux: /proc)."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            # The parent is the second field after the name, which may hold spaces.
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue  # ended while being read
    return found


def running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended; only its parent's wait is missing


def _status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=60) as answer:
            return answer.status
    except urllib.error.HTTPError as refused:
        return refused.code


async def drawn(url: str) -> dict:
    """A tab of ``url`` opened as a browser opens it: its document's models."""
    tab = await Client.open(url)
    try:
        return await tab.document()
    finally:
        tab.close()


def test_a_two_process_room_refuses_the_fifth_session_of_one_address(tmp_path):
    port = free_port()
    log = tmp_path / "server.log"
    temporary = tmp_path / "tmp"  # where the room makes the file its processes count in
    temporary.mkdir()
    server = start_served(room_command(port, "--num-procs", "2", "--max-per-client",
                                       str(PER_CLIENT)), port, log,
                          env={"TMPDIR": str(temporary)})
    url = f"http://127.0.0.1:{port}/app"
    stopped = False
    try:
        # A session opened and drawn: the room works across its processes.
        assert any(m.get("name") == "Slider" for m in run_on_own_loop(drawn(url)).values())
        codes = [_status(url) for _ in range(PER_CLIENT + 6)]
        # Both processes count: whichever of them serves it, the fifth page is refused.
        # The drawn tab has gone: the process that drew it lets one page more in, the
        # other does not (each knows only the pages it drew).
        assert codes[:PER_CLIENT - 1] == [200] * (PER_CLIENT - 1)
        late = codes[PER_CLIENT - 1:]
        assert late.count(200) <= 1 and late.count(429) >= len(late) - 1, codes
        text = log.read_text()
        assert text.count("(counted by every process)") == 2  # two processes serve
        assert "one process serves the room" not in text
        assert "Traceback" not in text
        counted = list(temporary.glob(f"{DOORS_PREFIX}*"))
        assert len(counted) == 1 and counted[0].stat().st_size > 0, counted
        # Stopping the room (SIGTERM to the process it was started as) stops the
        # processes that serve it, the port is free again and the count's file gone.
        serving = children_of(server.pid)
        assert len(serving) >= 2
        stop_served(server)
        stopped = True
        _gone(serving)
        assert _refused(f"http://127.0.0.1:{port}/static/js/bokeh.min.js")
        assert not counted[0].exists()
        assert "Traceback" not in log.read_text()
    finally:
        if not stopped:
            stop_served(server)


def _gone(pids: set[int]) -> None:
    deadline = time.monotonic() + 30
    while any(running(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(running(pid) for pid in pids)


def _refused(url: str) -> bool:
    try:
        urllib.request.urlopen(url, timeout=10).close()
    except urllib.error.URLError as error:
        return isinstance(error.reason, ConnectionRefusedError)
    return False


def test_a_two_process_room_builds_a_page_only_where_its_websocket_goes(tmp_path):
    port = free_port()
    log = tmp_path / "server.log"
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    lifetime_ms = 2000
    server = start_served(room_command(port, "--num-procs", "2", "--max-per-client", "30",
                                       "--unused-session-lifetime", str(lifetime_ms),
                                       "--check-unused-sessions", "500"), port, log,
                          env={"TMPDIR": str(temporary)})
    url = f"http://127.0.0.1:{port}/app"
    try:
        async def pages(n: int) -> list[str]:  # n page loads at once, no websocket
            return await asyncio.gather(*(BokehClient.token(url) for _ in range(n)))

        async def class_at_once() -> list[dict]:
            *tabs, _ = await asyncio.gather(*(drawn(url) for _ in range(12)), pages(8))
            return tabs
        # 12 tabs at once, and 8 page loads whose websocket never comes: every tab gets
        # its whole page, whichever process its page and its websocket reach.
        for models in run_on_own_loop(class_at_once()):
            assert any(m.get("name") == "Slider" for m in models.values())
        time.sleep(lifetime_ms / 1e3 + 3)
        built = re.findall(r" opened; \d+ explorer\(s\) alive in process (\d+)",
                           log.read_text())
        # Pages are built where their websocket goes: the 8 never, a tab's once, but
        # for the first page load a process took while its worker was idle.
        assert 12 <= len(built) <= 12 + 2
        # The frames left unbuilt were let go as unused sessions: the address's places
        # are free again (30 a client; 20 held would refuse 9 of these 19).
        assert len(run_on_own_loop(pages(19))) == 19
        assert "Traceback" not in log.read_text()
        # Ctrl-C in the room's terminal: the same end, the count's file gone with it.
        serving = children_of(server.pid)
        server.send_signal(signal.SIGINT)
        server.wait(timeout=30)
        _gone(serving)
        assert not list(temporary.glob(f"{DOORS_PREFIX}*"))
        assert "Traceback" not in log.read_text()
    finally:
        stop_served(server)
