"""The page made ahead (``app.made_ahead``): the next tab of the last link gets it, once;
any other link has its own made when it asks."""

from __future__ import annotations

import time

from app.made_ahead import MadeAhead


class Pages:
    """Makes numbered pages of a link, and keeps the links it made them for."""

    def __init__(self, seconds: float = 0.0) -> None:
        self.made: list[dict[str, str]] = []
        self.seconds = seconds

    def make(self, query: dict[str, str]) -> tuple[int, dict[str, str]]:
        time.sleep(self.seconds)
        self.made.append(dict(query))
        return len(self.made), dict(query)


def test_the_default_link_is_made_ahead_first_and_taken_once():
    pages = Pages()
    ahead = MadeAhead(pages.make)
    assert ahead.refill()
    assert not ahead.refill()  # one is held: nothing more is made
    assert ahead.page({}) == ((1, {}), True)
    assert ahead.page({}) == ((2, {}), False)  # taken: the next is made when asked
    assert pages.made == [{}, {}]


def test_the_next_page_made_ahead_is_of_the_last_link_asked_for():
    pages = Pages()
    ahead = MadeAhead(pages.make)
    link = {"m": "12", "lesson": "silo"}
    page, was_ahead = ahead.page(link)
    assert not was_ahead and page[1] == link
    assert ahead.refill() and ahead.held
    page, was_ahead = ahead.page(dict(reversed(list(link.items()))))  # the same link
    assert was_ahead and page == (2, link)
    assert not ahead.held


def test_a_page_held_for_another_link_is_dropped_not_shown():
    pages = Pages()
    ahead = MadeAhead(pages.make)
    ahead.refill()  # the default link's
    page, was_ahead = ahead.page({"m": "12"})
    assert not was_ahead and page[1] == {"m": "12"}
    assert not ahead.held  # dropped: a page is never shown for a link it is not of
    ahead.refill()
    assert ahead.page({"m": "12"}) == ((3, {"m": "12"}), True)


def test_a_link_whose_page_is_slow_to_make_is_not_made_ahead():
    pages = Pages(seconds=0.02)
    ahead = MadeAhead(pages.make, max_s=0.01)
    ahead.page({"layers": "100000"})
    assert not ahead.refill() and not ahead.held
    assert pages.made == [{"layers": "100000"}]


def test_a_page_made_ahead_too_slowly_is_shown_once_then_made_when_asked():
    pages = Pages(seconds=0.02)
    ahead = MadeAhead(pages.make, max_s=0.01)
    assert ahead.refill()  # the default link: nothing known of its time yet
    assert ahead.page({})[1]
    assert not ahead.refill()


def test_the_explorers_page_is_made_with_a_document_of_no_session_current(monkeypatch):
    """On the build worker no session's document is current, and Panel then reads
    Bokeh's, which the event loop's thread sets and unsets meanwhile: a page made ahead
    once read a session's document in one step and none in the next. It is made with a
    document of its own current, Bokeh's global one left alone."""
    import panel as pn
    from bokeh.document import Document
    from bokeh.io.doc import curdoc, set_curdoc

    from app import page, serving

    real = page.make_page
    seen = []

    def make(query, *args, **kwargs):
        seen.append((pn.state.curdoc, serving.session_document()))
        return real(query, *args, **kwargs)

    monkeypatch.setattr(page, "make_page", make)
    loop_doc = Document()  # as the event loop's thread sets Bokeh's current document
    before = curdoc()
    set_curdoc(loop_doc)
    try:
        made, was_ahead = MadeAhead(page.AHEAD.make).page({"m": "6", "layers": "20"})
    finally:
        set_curdoc(before)
    assert not was_ahead and made.explorer.good["m"] == 6
    (current, session), = seen
    assert isinstance(current, Document) and current is not loop_doc and session is None
    assert pn.state.curdoc is None  # nothing is left current after it
