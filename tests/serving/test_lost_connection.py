"""When the server is gone, the page says so and how to get back."""

from __future__ import annotations

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout
from served import WAIT_MS, open_explorer, start_server, stop_server

from app.page import DISCONNECTED
from tests.harness import ALL_DEEP, FIND_DEEP

#: What the page holds when no notice came: every toast's text, and whether Panel's
#: notification area is in the document with the disconnect event it answers.
SEEN = "() => {" + ALL_DEEP + """
  const toasts = allDeep(document).filter((el) => el.classList.contains('notyf__message'))
    .map((el) => el.textContent);
  const area = Bokeh.documents[0].get_model_by_name('notifications');
  let events = null;
  try { events = Object.keys(area.data.js_events); } catch (error) { events = String(error); }
  return JSON.stringify({toasts, area: area !== null, events});
}"""


@pytest.mark.browser
def test_a_killed_server_leaves_a_notice_on_the_page(browser, tmp_path):
    server = start_server(tmp_path / "server.log")
    try:
        context, page = open_explorer(browser, server)
        try:
            assert page.get_by_text(DISCONNECTED).count() == 0
            # Every view rendered, Panel's notification area (which shows the notice) too.
            page.wait_for_function("() => Bokeh.documents[0].is_idle", timeout=WAIT_MS)
            server.process.kill()  # as a crash or a closed laptop lid would
            server.process.wait(timeout=30)
            # Panel's toast says it, and then counts down to its reconnection attempts in
            # the same element: wait for the words wherever the page holds them.
            try:
                page.wait_for_function("(words) => {" + FIND_DEEP + """
                    return findDeep(document, (el) => el.classList.contains('notyf__message')
                                    && el.textContent.includes(words)) !== null; }""",
                                       arg=DISCONNECTED.split(":")[0], timeout=WAIT_MS)
            except PlaywrightTimeout:
                raise AssertionError(f"no notice within {WAIT_MS} ms; {page.evaluate(SEEN)}"
                                     f"\nserver log:\n{server.log()[-2000:]}") from None
            assert "Reload the page" in DISCONNECTED
        finally:
            context.close()
    finally:
        stop_server(server)
