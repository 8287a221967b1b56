"""One picture, one meaning, in a real Chromium: a value typed past a control's bounds is
refused with a message and the box shows what the picture was drawn with; a running DEM
shows its progress, in words, where its picture will appear."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

#: Some seconds of DEM, not shipped with the package, so the worker process runs it.
SMALL = "?m=6&layers=40&spread=0.05&seed=6"
STATUS = "Bokeh.documents[0].get_model_by_name('status').data"


@pytest.mark.browser
@pytest.mark.parametrize(("name", "typed"), [("layers", "200000"), ("m", "0"),
                                             ("phi", "95")])
def test_a_value_typed_past_a_controls_bounds_is_refused_with_a_message(open_page, name,
                                                                         typed):
    page = open_page()
    box = page.locator(f".control-{name} input").first
    kept = box.input_value()
    status = page.evaluate(f"() => {STATUS}.text[0]")
    box.fill(typed)
    box.press("Enter")
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("Refused", use_inner_text=True)
    text = notice.inner_text()
    assert name in text and f"The picture still shows {name} = " in text
    # The box goes back to what the picture was drawn with, and nothing was redrawn.
    expect(page.locator(f".control-{name} input").first).to_have_value(kept)
    assert page.evaluate(f"() => {STATUS}.text[0]") == status


@pytest.mark.browser
def test_a_running_dem_shows_its_progress_in_words_where_its_picture_appears(open_page,
                                                                              tmp_path):
    page = open_page(SMALL)
    page.locator(".bk-tab", has_text="Real grains").first.click()
    page.locator(".control-dem input").check()
    bar = page.locator("progress.dem-tab-progress")
    bar.wait_for(state="visible")
    summary = page.locator(".dem-summary", has_text="Pouring fill").last
    summary.wait_for(state="visible")
    said = summary.inner_text()
    assert "of 8" in said and "Switch on" not in said
    # The bar is on the first screen, in the DEM's tab (a hidden tab shows nothing),
    # under the words and where the map will be drawn.
    # The words are written again at each fill: read both boxes when both are drawn.
    for _ in range(100):
        box, words = bar.bounding_box(), summary.bounding_box()
        if box is not None and words is not None:
            break
        page.wait_for_timeout(50)
    view = page.viewport_size
    assert box is not None and words is not None
    assert 0 <= box["y"] and box["y"] + box["height"] <= view["height"] and box["width"] > 100
    assert words["y"] < box["y"] and abs(words["x"] - box["x"]) < 40
    page.screenshot(path=str(tmp_path / "dem-running.png"))
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('dem-contacts')"
                           ".data.x0.length > 0", timeout=180_000)
    bar.wait_for(state="hidden")
    result = page.locator(".dem-summary", has_text="times the DEM's").last
    result.wait_for(state="visible")
    assert "scale of its own" in result.inner_text()  # its colour scale, said
