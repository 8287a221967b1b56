"""Each session's page built on a worker thread, not on the server's event loop.

Bokeh builds a session when its page is asked for: it makes the document, awaits the
application's ``on_session_created`` handlers, then runs ``main.py`` on the event loop.
Built there, a page (about a second of Python: the explorer, its first solve, some 400
Bokeh models) freezes every other session of the process meanwhile, and a class that
opens the link at once waits in a queue while the teacher's page stops answering.

:class:`BuildOffLoop` is a Bokeh application handler (``bokeh.application.handlers``,
added to the served application from ``app_hooks.on_server_loaded``) whose
``on_session_created`` builds the page into the new document on one worker thread, with
Panel's current document set to it; Bokeh's ``SessionContext.with_locked_document``
hands the document over, and no one else holds it before the session exists.
``main.py`` then finds the page in the document and adds nothing. The event loop keeps
serving the other sessions meanwhile: the build holds Python's lock only between the
interpreter's switches (5 ms), and granpack's compiled sweep releases it.

Bokeh's check of each new document (``settings.perform_document_validation``: a walk
over every model, about a tenth of the build, whose only finding here is the empty
boxes that hold the controls put on the page later) is left off; the tests check the
built page instead (``tests/test_app_page.py``).

What stays on the loop is Bokeh's: sending the built document to the page (serialising
its models, about a quarter of a session's cost) and each redraw's changed columns.
While a build runs, the loop waits for Python's lock after each socket event; the room
shortens the interpreter's switch interval from 5 to 1 ms (:data:`SWITCH_S`) so that it
waits less: 20 tabs opened at once beside a session moving a slider, that session's
longest wait went from 2.9 to 1.9 s (2026-12-17, 2 cores, one run each).

One worker a process: builds then finish in the order their tabs asked, so a class's
first tabs are drawn first; two builds at once would each take twice as long.
``GRANPACK_BUILD_ON_LOOP`` set (to anything) in the server's environment builds every
page on the loop instead, as Bokeh does by default: for comparison.
"""

from __future__ import annotations

import asyncio
import logging
import os
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from bokeh.application.handlers.handler import Handler
from bokeh.document import Document
from bokeh.settings import settings
from panel.io.state import set_curdoc

log = logging.getLogger("granpack.serving")
#: Set in the server's environment: every page built on the event loop (for comparison).
BUILD_ON_LOOP_ENV = "GRANPACK_BUILD_ON_LOOP"
#: s: how long a thread holds Python's lock while another waits for it, in the server.
SWITCH_S = 0.001

_workers: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor:
    # Made on first use, in the serving process: threads do not survive ``--num-procs``'
    # fork, and the hooks run after it.
    global _workers
    if _workers is None:
        _workers = ThreadPoolExecutor(max_workers=1, thread_name_prefix="granpack-build")
    return _workers


class BuildOffLoop(Handler):
    """Builds each new session's page with ``build(doc)`` on the build worker.

    ``build`` fills the document (``doc.add_root``) and is run with Panel's current
    document set to ``doc``. A build that raises is logged and left to ``main.py``,
    which builds the page on the loop.
    """

    def __init__(self, build: Callable[[Document], None]) -> None:
        super().__init__()
        self._build = build

    def _build_into(self, doc: Document) -> None:
        try:
            with set_curdoc(doc):
                self._build(doc)
        except BaseException:
            doc.clear()  # main.py builds a page only into an empty document
            raise

    async def on_session_created(self, session_context: Any) -> None:
        loop = asyncio.get_running_loop()

        def on_worker(doc: Document) -> asyncio.Future:
            return loop.run_in_executor(_pool(), self._build_into, doc)

        try:
            await session_context.with_locked_document(on_worker)
        except Exception:  # main.py builds it again, on the loop, and shows what fails
            log.exception("granpack: the page of session %s failed to build off the loop",
                          session_context.id)

    def modify_document(self, doc: Document) -> None:
        """Nothing: the page is in ``doc`` already (or ``main.py`` built it)."""


def install(application: Any, build: Callable[[Document], None]) -> None:
    """Add a :class:`BuildOffLoop` handler to Bokeh's served ``application``, leave
    Bokeh's check of each new document off and shorten the switch interval; none of it
    if ``GRANPACK_BUILD_ON_LOOP`` is set."""
    if not os.environ.get(BUILD_ON_LOOP_ENV):
        application.add(BuildOffLoop(build))
        settings.perform_document_validation.set_value(False)
        sys.setswitchinterval(SWITCH_S)
