"""Time to the first painted picture: the explorer against a bare Panel page, one run.

Serves the explorer (``python -m app.room``) and the bare Panel page of
``benchmarks/join.py`` (a FastListTemplate with a sidebar of 8 sliders and two Bokeh
plots, one of 1200 segments, by plain ``panel serve``), and opens each in a fresh
Chromium context ``--loads`` times, in turn (one of each, then again). A load is timed
from the navigation's start to the moment BokehJS has rendered every view of the
document (``Document.is_idle``), then two animation frames: the first picture is on the
screen. Prints the median and the spread of each, and the explorer's median over the
bare page's (the target: 1.3 x or less).

    python benchmarks/first_paint.py [--loads N] [--query "?m=20&layers=200"]

A benchmark, not a test: it asserts nothing, it prints.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from playwright.sync_api import Browser, sync_playwright

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests' harness: its server start and Chromium launch
sys.path.insert(0, str(ROOT / "benchmarks"))

from join import BARE_PAGE, CAP  # noqa: E402

from tests.harness import (  # noqa: E402
    free_port,
    launch_chromium,
    logs_folder,
    room_command,
    start_served,
    stop_served,
)

#: Milliseconds from the navigation's start to every view rendered, and two frames on.
PAINTED = """async () => {
  await new Promise((done) => {
    const check = () => (window.Bokeh && Bokeh.documents.length > 0
                         && Bokeh.documents[0].is_idle) ? done() : setTimeout(check, 5);
    check();
  });
  await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
  return performance.now();
}"""


def loads(browser: Browser, url: str, n: int) -> list[float]:
    """``n`` loads of ``url``, each in a fresh context: seconds to the first paint."""
    times = []
    for _ in range(n):
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        page = context.new_page()
        page.goto(url, wait_until="commit")
        page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0",
                               timeout=60_000)  # a refused page fails here, not hangs
        times.append(page.evaluate(PAINTED) / 1e3)
        context.close()
    return times


def say(name: str, times: list[float]) -> float:
    median = statistics.median(times)
    print(f"{name}: first paint median {median:.2f} s (min {min(times):.2f}, "
          f"max {max(times):.2f}, {len(times)} loads)", flush=True)
    return median


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loads", type=int, default=10)
    parser.add_argument("--query", default="", help="the explorer's link query")
    parser.add_argument("--keep-logs", action="store_true",
                        help="keep the servers' logs (kept anyway if the run fails)")
    args = parser.parse_args()
    with logs_folder("granpack-paint-", args.keep_logs) as folder:
        compare(folder, args)


def compare(folder: Path, args: argparse.Namespace) -> None:
    (folder / "bare.py").write_text(BARE_PAGE)
    room_port, bare_port = free_port(), free_port()
    # One address opens every load: the room's per-address cap (4) is raised for it.
    room = start_served(room_command(room_port, "--max-per-client", str(CAP), "--max-sessions",
                                     str(CAP)), room_port, folder / "room.log")
    bare = start_served([sys.executable, "-m", "panel", "serve", str(folder / "bare.py"),
                         "--port", str(bare_port), "--address", "127.0.0.1",
                         "--allow-websocket-origin", f"127.0.0.1:{bare_port}"],
                        bare_port, folder / "bare.log")
    try:
        with sync_playwright() as playwright:
            browser = launch_chromium(playwright)
            explorer = f"http://127.0.0.1:{room_port}/app{args.query}"
            plain = f"http://127.0.0.1:{bare_port}/bare"
            for url in (explorer, plain):  # the first of everything: imports, caches
                loads(browser, url, 1)
            # In turn, one of each: a machine whose speed drifts during the run slows
            # both alike, and the ratio holds.
            pairs = [(loads(browser, explorer, 1)[0], loads(browser, plain, 1)[0])
                     for _ in range(args.loads)]
            ours = say(f"explorer {args.query or '(default scene)'}", [a for a, _ in pairs])
            theirs = say("bare Panel page", [b for _, b in pairs])
            print(f"explorer / bare page: {ours / theirs:.2f} x")
            browser.close()
    finally:
        stop_served(room)
        stop_served(bare)


if __name__ == "__main__":
    main()
