"""Real grains and fits in a real Chromium: the DEM runs from the page with its progress,
its map and points appear; a curve file is fitted, a broken one refused with the old fit
kept."""

from __future__ import annotations

import numpy as np
import pytest
from playwright.sync_api import expect

from app.views.forcemap import line_widths
from granpack.contactkinds import KINDS

# A ColumnDataSource's columns as plain arrays (the browser keeps typed arrays).
DATA = """(name) => {
  const plain = (v) => ArrayBuffer.isView(v) ? Array.from(v)
                     : Array.isArray(v) ? v.map(plain) : v;
  const data = Bokeh.documents[0].get_model_by_name(name).data;
  return Object.fromEntries(Object.entries(data).map(([k, v]) => [k, plain(v)]));
}"""

#: A few seconds of DEM, not shipped with the package, so the worker process runs it.
SMALL = "?m=5&layers=12&spread=0.05&seed=5"
GOOD = b"fill_layers,base_load_N\n3,0.4\n6,0.7\n9,0.9\n12,1.0\n"
BROKEN = b"fill_layers,base_load_N\n3,0.4\n6,seven\n9,0.9\n"


def count(page, name: str, column: str) -> int:
    return len(page.evaluate(DATA, name)[column])


# A DEM map (its prefix) as the browser draws it from the forces and kind codes it holds:
# the top of its colour scale, each contact's width and each kind's name on hover.
DRAWN = """(prefix) => {
  const doc = Bokeh.documents[0], get = (n) => doc.get_model_by_name(`${prefix}-${n}`);
  const data = get("contacts").data, names = get("kind-names");
  return {high: get("force-scale").high, force: Array.from(data.force),
          widths: Array.from(get("force-widths").v_compute(data.force)),
          kinds: Array.from(data.kind).map((k) => names.format(k, "name", {}))};
}"""


def check_own_scale(page, prefix: str) -> None:
    """The map's colour scale tops at its own largest force, its widths are the server's
    :func:`line_widths` of force / f_max, and its kinds are named as granpack names them,
    the walls' contacts among them."""
    drawn = page.evaluate(DRAWN, prefix)
    force = np.array(drawn["force"])
    assert force.min() >= 0.0 and drawn["high"] == pytest.approx(force.max(), rel=1e-6)
    np.testing.assert_allclose(drawn["widths"], line_widths(force / drawn["high"]), rtol=1e-6)
    assert set(drawn["kinds"]) <= set(KINDS) and "grain-wall" in drawn["kinds"]


@pytest.mark.browser
def test_the_dem_runs_from_the_page_with_progress_and_shows_its_map_and_points(open_page,
                                                                                tmp_path):
    page = open_page(SMALL)
    # A tab's picture is built when the tab is first shown.
    page.locator(".bk-tab", has_text="Real grains").first.click()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('dem-contacts')"
                           " !== null")
    assert count(page, "dem-contacts", "x0") == 0
    page.locator(".control-dem input").check()
    page.locator("progress.dem-progress").wait_for(state="visible")  # the run is under way
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('dem-contacts')"
                           ".data.x0.length > 0", timeout=180_000)
    page.locator("progress.dem-progress").wait_for(state="hidden")
    points = page.evaluate(DATA, "curve-points")
    assert len(points["x"]) >= 4 and max(points["x"]) == 12  # the DEM's fills, on the plot
    assert all(y > 0 for y in points["y"])
    check_own_scale(page, "dem")  # the DEM map's own colour scale
    page.locator(".dem-summary", has_text="times the DEM's").first.wait_for()
    page.screenshot(path=str(tmp_path / "dem.png"))


@pytest.mark.browser
def test_a_curve_file_is_fitted_and_a_broken_one_refused_keeping_the_fit(open_page):
    page = open_page(SMALL)
    page.locator(".fit-controls .card-header").first.click()  # the fit is folded at first
    upload = page.locator(".fit-file input[type=file]")
    upload.set_input_files(files=[{"name": "curve.csv", "mimeType": "text/csv",
                                   "buffer": GOOD}])
    page.locator(".fit-result", has_text="Fitted to curve.csv").wait_for()
    lines = page.evaluate(DATA, "overlay-lines")
    assert "network fitted to the points" in lines["label"]
    fitted = page.locator(".fit-result").inner_text()
    assert count(page, "curve-points", "x") == 4
    upload.set_input_files(files=[{"name": "broken.csv", "mimeType": "text/csv",
                                   "buffer": BROKEN}])
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("broken.csv", use_inner_text=True)
    text = notice.inner_text()
    assert "broken.csv" in text and "line 3" in text and "base_load_N" in text
    # Nothing of the broken file is kept: the old fit stays on screen.
    assert page.locator(".fit-result").inner_text() == fitted
    assert page.evaluate(DATA, "overlay-lines")["label"] == lines["label"]
    assert count(page, "curve-points", "x") == 4


@pytest.mark.browser
def test_a_button_of_the_fit_just_opened_answers_its_first_click(open_page):
    """The fit's buttons are sent to the page when its card is opened; BokehJS names a
    model it was sent since it last sent anything by writing it out whole, and the
    room's guard once dropped such a click: "Fit φ to the DEM" then did nothing."""
    page = open_page(SMALL)
    page.locator(".fit-controls .card-header").first.click()
    page.locator(".fit-dem button").click()  # nothing else sent since the card opened
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("run the real grains (DEM) first", use_inner_text=True)
