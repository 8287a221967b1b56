"""Serve the explorer to a room from one laptop: ``python -m app.room --address 192.168.1.20``.

One command: it makes a secret for this run (so session ids are signed
and cannot be chosen by a client), sets the caps on sessions, and runs ``panel serve
app`` with the room's options -- listening on that address only, websockets and pages
only for that address and port, a closed tab's session freed 15 to 20 s later, a
websocket frame at most :data:`guards.MAX_MESSAGE_BYTES`; ``--num-procs N`` serves
from N processes (Bokeh's own option), which count the caps' sessions in one file, removed
when the room ends.
``panel serve app`` for one person on localhost keeps working without any of this.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import secrets
import signal
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

# Nothing of Bokeh is imported before the secret is in the environment: Bokeh reads and
# caches it on first use.
APP = Path(__file__).resolve().parent
#: ms: how long a closed tab's session is kept, and how often the server looks.
LIFETIME_MS, CHECK_MS = 15_000, 5_000
#: The start of the name of the file in which a room's processes count their sessions.
DOORS_PREFIX = "granpack-doors-"


def panel_arguments(args: argparse.Namespace) -> list[str]:
    """The ``panel serve`` command line of the room."""
    from . import guards

    where = f"{args.address}:{args.port}"
    return ["panel", "serve", str(APP), "--address", args.address, "--port", str(args.port),
            "--allow-websocket-origin", where,
            "--unused-session-lifetime", str(args.unused_session_lifetime),
            "--check-unused-sessions", str(args.check_unused_sessions),
            "--websocket-max-message-size", str(guards.MAX_MESSAGE_BYTES),
            "--num-procs", str(args.num_procs)]


def secret_environment() -> dict[str, str]:
    """Signed sessions with a secret made for this run only."""
    return {"BOKEH_SECRET_KEY": secrets.token_urlsafe(32), "BOKEH_SIGN_SESSIONS": "true"}


def caps_environment(args: argparse.Namespace) -> dict[str, str]:
    """The caps; with more than one process, the file in which they all count sessions
    (made here, before Bokeh forks the processes, and new for every run) and how long a
    page waits for its websocket."""
    from .serving import DOORS_FILE_ENV, MAX_PER_CLIENT_ENV, MAX_SESSIONS_ENV
    from .session_build import SOCKET_WAIT_ENV

    env = {MAX_SESSIONS_ENV: str(args.max_sessions),
           MAX_PER_CLIENT_ENV: str(args.max_per_client)}
    if args.num_procs != 1:
        handle, path = tempfile.mkstemp(prefix=DOORS_PREFIX, suffix=".json")
        os.close(handle)
        env[DOORS_FILE_ENV] = path
        # A page waits for its websocket (which may reach the other process) before it
        # is built, as long as an unused session is kept (app/session_build.py).
        env[SOCKET_WAIT_ENV] = str(args.unused_session_lifetime / 1e3)
    return env


def removed_at_end(path: str) -> None:
    """Have the file at ``path`` removed when this process ends: by returning, by an
    exception (Ctrl-C's KeyboardInterrupt), or by a plain SIGTERM, which then ends it as
    SystemExit rather than at once. Not by the processes forked from it, which inherit
    the exit hook but are not this process, and which keep SIGTERM's default action."""
    room = os.getpid()

    def remove() -> None:
        if os.getpid() == room:
            with contextlib.suppress(FileNotFoundError):
                os.remove(path)

    def end(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    atexit.register(remove)
    signal.signal(signal.SIGTERM, end)
    os.register_at_fork(after_in_child=lambda: signal.signal(signal.SIGTERM, signal.SIG_DFL))


def usable_cores() -> int:
    """The cores this process may run on: its affinity where the system has one."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def cores_hint(num_procs: int, cores: int) -> str | None:
    """What the room says as it starts when one process serves it on a computer of
    several ``cores``: how to use them (Bokeh's ``--num-procs`` forks, which Windows
    cannot); None otherwise."""
    if num_procs != 1 or cores < 2 or sys.platform == "win32":
        return None
    return (f"granpack: one process serves the room on this computer's {cores} cores; "
            "--num-procs 0 serves it from one process a core, and a class that opens the "
            "link at once has its pages sooner (README: \"More than one core\")")


def parse(argv: Sequence[str] | None = None) -> argparse.Namespace:
    from . import guards

    parser = argparse.ArgumentParser(prog="python -m app.room",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--address", required=True,
                        help="the laptop's address on the room's network (hostname -I)")
    parser.add_argument("--port", type=int, default=5006)
    parser.add_argument("--max-sessions", type=int, default=guards.MAX_SESSIONS,
                        help="sessions the server holds at once")
    parser.add_argument("--max-per-client", type=int, default=guards.MAX_PER_CLIENT,
                        help="sessions one address holds at once")
    parser.add_argument("--num-procs", type=int, default=1,
                        help="processes serving the room (Bokeh's --num-procs; 0: one per "
                             "core); the caps count the sessions of all of them")
    parser.add_argument("--unused-session-lifetime", type=int, default=LIFETIME_MS,
                        help="ms a closed tab's session is kept")
    parser.add_argument("--check-unused-sessions", type=int, default=CHECK_MS,
                        help="ms between two looks for closed tabs' sessions")
    return parser.parse_args(argv)


def die_with_this_process() -> None:
    """Have every process forked from here from now on stopped (SIGTERM) when this one
    ends, however it ends (Linux; elsewhere nothing changes).

    Bokeh's ``--num-procs`` forks the serving processes from the room's first one, which
    then only waits for them: a SIGTERM to it (a service manager, a terminal's close)
    would otherwise leave them serving on the room's port. Only the room's own children
    are set, not the worker processes they fork in turn, which stop with them.
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    room = os.getpid()
    libc = ctypes.CDLL(None, use_errno=True)
    PR_SET_PDEATHSIG = 1

    def in_child() -> None:
        if os.getppid() != room:
            return
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        if os.getppid() != room:  # the room ended before the line above
            os._exit(0)

    os.register_at_fork(after_in_child=in_child)


def main(argv: Sequence[str] | None = None) -> None:
    os.environ.update(secret_environment())
    args = parse(argv)
    caps = caps_environment(args)
    os.environ.update(caps)
    if args.num_procs != 1:
        from .serving import DOORS_FILE_ENV

        removed_at_end(caps[DOORS_FILE_ENV])
        die_with_this_process()
    from panel.command import main as panel_main

    hint = cores_hint(args.num_procs, usable_cores())
    if hint is not None:
        print(hint, file=sys.stderr, flush=True)
    sys.argv = panel_arguments(args)
    try:
        panel_main()
    except KeyboardInterrupt:
        # Ctrl-C reached the first of several processes, which only waits for the
        # others (tornado's fork_processes): an end, not a fault to print.
        raise SystemExit(128 + signal.SIGINT) from None


if __name__ == "__main__":
    main()
