"""Make the README's pictures of the explorer: run on purpose, never by the tests.

Serves the explorer as ``panel serve app`` does (on a free port of 127.0.0.1), opens it
in Debian's Chromium and writes

* ``explorer.png``: the paper's Fig. 3c (the preset button) at 1366 x 768 (a
  classroom projector or a laptop),
* ``explorer-phone.png``: the same on a phone, 390 x 844, the top of the page, and
* ``explorer-refused.png``: eps = 40 typed in at 1366 x 768, refused with the model's
  reason, and
* ``explorer-projector.png``: the default scene in presenter mode on a 1280 x 720
  projector,

to ``assets/`` (or ``--out``). ``--full`` also writes the phone's whole page as
``explorer-phone-full.png``, to look at, not for the README. From the repository root:

    python scripts/screenshots.py [--out assets] [--full]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests' harness: its server start and Chromium launch

from tests.harness import (  # noqa: E402
    WAIT_MS,
    free_port,
    launch_chromium,
    logs_folder,
    panel_serve_command,
    start_served,
    stop_served,
)

VIEWPORT = {"width": 1366, "height": 768}
PHONE = {"width": 390, "height": 844}
PROJECTOR = {"width": 1280, "height": 720}
#: Type and lines for the back of a room.
PRESENTER = "?presenter=1"
#: The page has drawn once the status bar's source counts a picture.
DRAWN = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
         "Bokeh.documents[0].get_model_by_name('status').data.redraw[0] > 0")
REDRAWN = ("(before) => Bokeh.documents[0].get_model_by_name('status')"
           ".data.redraw[0] > before")
REDRAWS = "() => Bokeh.documents[0].get_model_by_name('status').data.redraw[0]"


def _fig3c(browser: object, url: str, viewport: dict[str, int], **context: object) -> object:
    """A new page at ``viewport`` showing the paper's Fig. 3c, with no tooltip open."""
    page = browser.new_context(viewport=viewport, **context).new_page()  # type: ignore[attr-defined]
    page.set_default_timeout(WAIT_MS)
    page.goto(url)
    page.wait_for_function(DRAWN)
    before = page.evaluate(REDRAWS)
    page.locator(".preset-fig3c button").click()
    page.wait_for_function(REDRAWN, arg=before)
    page.locator(".notice-caption", has_text="Fig. 3c").wait_for()
    page.mouse.move(2, viewport["height"] - 2)  # no tooltip on the picture
    page.wait_for_timeout(800)
    return page


def shoot(url: str, out: Path, full: bool = False) -> list[Path]:
    """Take the pictures of the explorer at ``url`` into ``out``."""
    from playwright.sync_api import sync_playwright

    written = []
    with sync_playwright() as pw:
        browser = launch_chromium(pw)
        try:
            page = _fig3c(browser, url, VIEWPORT)
            written.append(out / "explorer.png")
            page.screenshot(path=str(written[-1]))
            page.close()

            page = _fig3c(browser, url, PHONE, is_mobile=True, has_touch=True,
                          device_scale_factor=1)
            written.append(out / "explorer-phone.png")
            page.screenshot(path=str(written[-1]))
            if full:
                written.append(out / "explorer-phone-full.png")
                page.screenshot(path=str(written[-1]), full_page=True)
            page.close()

            page = browser.new_page(viewport=VIEWPORT)
            page.set_default_timeout(WAIT_MS)
            page.goto(url)
            page.wait_for_function(DRAWN)
            box = page.locator(".control-eps input")
            box.fill("40")
            box.press("Enter")
            page.locator(".notice-refused").wait_for()
            page.mouse.move(5, VIEWPORT["height"] - 10)
            page.wait_for_timeout(500)
            written.append(out / "explorer-refused.png")
            page.screenshot(path=str(written[-1]))
            page.close()

            page = browser.new_page(viewport=PROJECTOR)
            page.set_default_timeout(WAIT_MS)
            page.goto(url + PRESENTER)
            page.wait_for_function(DRAWN)
            page.mouse.move(2, PROJECTOR["height"] - 2)
            page.wait_for_timeout(800)
            written.append(out / "explorer-projector.png")
            page.screenshot(path=str(written[-1]))
        finally:
            browser.close()
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "assets",
                        help="folder to write the pictures to (default: assets/)")
    parser.add_argument("--full", action="store_true",
                        help="also the phone's whole page, explorer-phone-full.png")
    parser.add_argument("--keep-logs", action="store_true",
                        help="keep the servers' logs (kept anyway if the run fails)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with logs_folder("granpack-screenshots-", args.keep_logs) as folder:
        shoot_served(folder / "server.log", args)


def shoot_served(log: Path, args: argparse.Namespace) -> None:
    port = free_port()
    server = start_served(panel_serve_command(port), port, log)
    try:
        for path in shoot(f"http://127.0.0.1:{port}/app", args.out, args.full):
            print(path)
    finally:
        stop_served(server)


if __name__ == "__main__":
    main()
