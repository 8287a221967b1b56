"""The one Chromium of a test session, shared by the browser and the serving tests.

Playwright's sync API runs one driver per thread, so two fixtures each starting their
own would clash; Debian's chromium is driven, not Playwright's own download.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator

import pytest

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking"]


@pytest.fixture(scope="session")
def browser() -> Iterator:
    from playwright.sync_api import expect, sync_playwright  # only for the tests that need it

    # Assertions that wait share the pages' patience on a busy 2-core machine, not 5 s.
    expect.set_options(timeout=60_000)

    chromium = shutil.which("chromium")
    assert chromium, "Debian's chromium is needed (scripts/test installs it)"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        yield browser
        browser.close()
