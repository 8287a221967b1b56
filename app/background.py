"""The ensemble of K packings, solved in chunks off the session's event loop.

Fidelity level 4 (``granpack.ensemble``) can take a second or more, far longer than a
slider move. :class:`EnsembleRunner` solves it a chunk of packings at a time on a worker
thread shared by every session, and hands each partial result (mean curve and 5-95 %
band of the packings done so far) back to the session's document thread through
``Document.add_next_tick_callback``, the one Document method Bokeh lets other threads
call. Every request bumps a generation counter; a worker finding that its generation is
no longer the newest stops at the next chunk boundary, and a result of a stale
generation that is already on its way is dropped on arrival. So moving a slider again
drops the stale computation instead of queueing it behind the new one.

Chunk k solves packings ``seed + offset .. seed + offset + size - 1`` with
``solve_ensemble(..., seed=column.seed + offset)``: the chunks together are exactly
``solve_ensemble(column, K)``, packing for packing.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from granpack import Column2D, solve_ensemble
from granpack.ensemble import BAND

#: Contact forces per chunk (packings x layers x 2m): about 20 ms of work on one core at
#: the ensemble's 1e8 contact forces per second, so a superseded ensemble stops soon and
#: the progress moves several times a second.
CHUNK_CONTACTS = 2_000_000
#: Contacts side by side in one row of a chunk (packings x 2m), at least: each row of
#: the sweep costs some 20 numpy calls whatever its width, and below a few thousand
#: values per call that overhead, not the arithmetic, would set the time.
CHUNK_ROW = 8192
#: Workers shared by all sessions of a server: the machine has few cores, and a room of
#: sessions asking for ensembles at once should queue for them, not oversubscribe them.
WORKERS = 2
#: Seconds between two partial results of one ensemble, at least.
SHOW_EVERY = 0.1

_shared: Executor | None = None
_shared_lock = threading.Lock()


def shared_executor() -> Executor:
    """The worker pool that every session's ensembles run on (made on first use)."""
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = ThreadPoolExecutor(WORKERS, thread_name_prefix="granpack-ensemble")
        return _shared


def chunk_size(column: Column2D) -> int:
    """Packings per chunk for ``column``: :data:`CHUNK_CONTACTS` worth, but never so few
    that a row of the chunk holds fewer than :data:`CHUNK_ROW` contacts."""
    row = column.contacts_per_row
    return max(-(-CHUNK_ROW // row), CHUNK_CONTACTS // (column.layers * row))


@dataclass(frozen=True)
class EnsembleCurve:
    """The ensemble's base-pressure statistics over the packings solved so far.

    ``mean``, ``low`` and ``high`` are the mean and the 5 % and 95 % quantiles of the
    base pressure under each layer, Pa, (layers,); ``seconds`` is the wall time since the
    request. ``done == total`` once every packing is in.
    """

    done: int
    total: int
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seconds: float
    tension: int  # packings holding a tensile contact somewhere

    @property
    def complete(self) -> bool:
        return self.done == self.total


#: Runs a callable on the session's document thread.
Schedule = Callable[[Callable[[], None]], None]


def _inline(callback: Callable[[], None]) -> None:
    callback()


class _InlineExecutor(Executor):
    """Runs the job at once in the calling thread: for an explorer with no session."""

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        fn(*args, **kwargs)


class EnsembleRunner:
    """Solves one session's ensembles in chunks; a newer request supersedes older ones.

    Parameters
    ----------
    schedule : callable or None
        Runs a callback on the session's document thread (``doc.add_next_tick_callback``);
        None runs everything at once in the calling thread (no server, e.g. in tests).
    executor : Executor or None
        Where the chunks run; default the shared pool, or inline when ``schedule`` is None.
    """

    def __init__(self, schedule: Schedule | None = None,
                 executor: Executor | None = None) -> None:
        self._schedule = schedule or _inline
        if executor is None:
            executor = shared_executor() if schedule is not None else _InlineExecutor()
        self._executor = executor
        self._lock = threading.Lock()
        #: Requests so far; a job only goes on while its generation is the newest.
        self.generation = 0
        #: Chunks solved, over all requests (superseded chunks are never started).
        self.chunks = 0

    def start(self, column: Column2D, K: int, load: str, top_load: float,
              on_result: Callable[[EnsembleCurve], None],
              on_error: Callable[[Exception], None]) -> int:
        """Solve K packings of ``column`` under ``top_load`` N placed as ``load``.

        ``on_result`` gets every partial :class:`EnsembleCurve` and the complete one,
        ``on_error`` what the model refused; both on the document thread and only while
        this request is the newest. Returns the request's generation.
        """
        generation = self.cancel()
        self._executor.submit(self._run, generation, column, K, load, top_load,
                              on_result, on_error)
        return generation

    def cancel(self) -> int:
        """Supersede whatever is running; returns the new generation."""
        with self._lock:
            self.generation += 1
            return self.generation

    def current(self, generation: int) -> bool:
        return generation == self.generation

    def _deliver(self, generation: int, callback: Callable[[], None]) -> None:
        def arrive() -> None:
            if self.current(generation):  # dropped if superseded on the way
                callback()
        self._schedule(arrive)

    def _run(self, generation: int, column: Column2D, K: int, load: str, top_load: float,
             on_result: Callable[[EnsembleCurve], None],
             on_error: Callable[[Exception], None]) -> None:
        start = time.perf_counter()
        area = column.width * column.disc_thickness
        vertical = np.empty((column.layers, K))  # layer-major: quantiles along axis 1
        tension = 0
        size = chunk_size(column)
        done = 0
        shown = start
        while done < K:
            if not self.current(generation):
                return  # superseded: the rest of this ensemble is never solved
            k = min(size, K - done)
            try:
                part = solve_ensemble(column, k, load, top_load, seed=column.seed + done)
            except (TypeError, ValueError) as exc:  # ModelLimitError is a ValueError
                self._deliver(generation, lambda exc=exc: on_error(exc))
                return
            self.chunks += 1
            vertical[:, done:done + k] = part.vertical_load.T
            tension += int(np.count_nonzero(part.tension))
            done += k
            if done < K and time.perf_counter() - shown < SHOW_EVERY:
                continue  # the statistics of a partial ensemble cost a sort per layer
            shown = time.perf_counter()
            so_far = vertical[:, :done]
            low, high = np.quantile(so_far, BAND, axis=1)
            curve = EnsembleCurve(done, K, so_far.mean(axis=1) / area, low / area,
                                  high / area, time.perf_counter() - start, tension)
            self._deliver(generation, lambda curve=curve: on_result(curve))
