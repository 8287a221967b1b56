"""One page made ahead on the build worker, for the next tab that opens the same link.

A session's page is built in two parts (``session_build.py``): its Panel objects (the
explorer, its first solve, its controls and views: ``page.make_page``, about a third of
the build), then their Bokeh models in the session's document. The first part needs no
session. So while the build worker has nothing else to do, it makes the page of the last
link a tab opened (the default link when the server starts), and the next tab of that
link, as a class's tabs are, only has its models made: its document comes sooner.

A tab of another link has its page made when it asks, as before, after any page being
made ahead meanwhile. So at most one page is made ahead for nothing at a time, and only
for a link whose page was made within :data:`MAX_S`: a deep link's page is made when
asked for. A process holds at most one page made ahead, tied to no session, so counted
among no session's explorers.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Generic, TypeVar

Page = TypeVar("Page")
#: s: the longest a link's page may take to make and still be made ahead.
MAX_S = 1.0


def _key(query: dict[str, str]) -> tuple[tuple[str, str], ...]:
    return tuple(sorted(query.items()))


class MadeAhead(Generic[Page]):
    """The page of a link: the one made ahead when it is that link's, else one made now.

    ``make(query)`` makes the page of link ``query``, tied to no session: for the session
    being built, or before any (on the build worker, with no session's document
    current). Thread-safe: a page is taken at most once.
    """

    def __init__(self, make: Callable[[dict[str, str]], Page], max_s: float = MAX_S) -> None:
        self._make, self._max_s = make, max_s
        self._lock = threading.Lock()
        self._held: tuple[tuple[tuple[str, str], ...], Page] | None = None
        #: The link whose page is made ahead next; None: none (its page took too long).
        self._next: dict[str, str] | None = {}

    def page(self, query: dict[str, str]) -> tuple[Page, bool]:
        """The page of link ``query`` and whether it was made ahead. A page held for
        another link is dropped; ``query`` is the link made ahead next if its page was
        made within ``max_s`` s."""
        with self._lock:
            held, self._held = self._held, None
        if held is not None and held[0] == _key(query):
            return held[1], True
        start = time.perf_counter()
        made = self._make(query)
        quick = time.perf_counter() - start <= self._max_s
        with self._lock:
            self._next = dict(query) if quick else None
        return made, False

    def refill(self) -> bool:
        """Make the page of the next link ahead, unless one is held or there is none to
        make; whether one was made."""
        with self._lock:
            if self._held is not None or self._next is None:
                return False
            query = dict(self._next)
        start = time.perf_counter()
        made = self._make(query)
        with self._lock:
            if time.perf_counter() - start > self._max_s:
                self._next = None  # made this once; the link's next pages when asked
            if self._held is not None:
                return False
            self._held = (_key(query), made)
        return True

    @property
    def make(self) -> Callable[[dict[str, str]], Page]:
        """What makes a link's page, ahead or when asked."""
        return self._make

    @property
    def held(self) -> bool:
        """Whether a page made ahead is waiting for its tab."""
        return self._held is not None
