"""The page in a real Chromium at a laptop's and a phone's size: it fits, it explains,
its links always open a picture, its numbers can be taken away."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import numpy as np
import pytest
from playwright.sync_api import Browser, Page, expect

STATUS = "Bokeh.documents[0].get_model_by_name('status').data"
DRAWN = f"() => window.Bokeh && Bokeh.documents.length > 0 && {STATUS}.redraw[0] > 0"
WAIT_MS = 60_000  # the longest wait for the page to answer, on a busy 2-core machine
LAPTOP = {"width": 1366, "height": 768}
PHONE = {"width": 390, "height": 844}
CURVES = """() => {
  const d = Bokeh.documents[0].get_model_by_name('curves').data;
  return Object.fromEntries(d.label.map((l, i) => [l, Array.from(d.ys[i])]));
}"""
#: Bounding boxes of the force map and of the sidebar, page coordinates.
BOXES = """() => {
  const find = (root, cls) => {
    for (const el of root.querySelectorAll('*')) {
      if (el.classList && el.classList.contains(cls)) return el;
      if (el.shadowRoot) { const f = find(el.shadowRoot, cls); if (f) return f; }
    }
    return null;
  };
  const box = (cls) => { const b = find(document, cls).getBoundingClientRect();
                         return [b.left, b.top + scrollY, b.width, b.height]; };
  return {sidebar: box('sidebar'), tabs: box('picture-tabs')};
}"""


def opened(browser: Browser, server: str, viewport: dict[str, int], query: str = "",
           **context: object) -> Page:
    page = browser.new_context(viewport=viewport, **context).new_page()
    page.set_default_timeout(WAIT_MS)
    page.goto(server + query)
    page.wait_for_function(DRAWN, timeout=WAIT_MS)
    page.wait_for_timeout(300)  # the layout settles after the first paint
    return page


def no_sideways_scroll(page: Page) -> bool:
    return page.evaluate("() => document.documentElement.scrollWidth <= innerWidth")


@pytest.mark.browser
def test_the_page_fits_a_laptop_without_scrolling_sideways(browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        assert no_sideways_scroll(page)
        assert page.evaluate("() => !!document.querySelector('meta[name=viewport]')")
        boxes = page.evaluate(BOXES)
        assert boxes["tabs"][0] > boxes["sidebar"][0] + boxes["sidebar"][2] - 1  # beside
    finally:
        page.context.close()


@pytest.mark.browser
def test_on_a_phone_the_controls_and_plots_stack_into_one_column(browser, server):
    page = opened(browser, server, PHONE, is_mobile=True, has_touch=True)
    try:
        assert no_sideways_scroll(page)
        boxes = page.evaluate(BOXES)
        sidebar, tabs = boxes["sidebar"], boxes["tabs"]
        assert sidebar[2] > 0.9 * PHONE["width"] and tabs[2] > 0.9 * PHONE["width"]
        assert tabs[1] >= sidebar[1] + sidebar[3] - 1  # under the controls
        assert tabs[3] >= 200  # the plots keep a height of their own
        # The controls still work there.
        before = page.evaluate(f"() => {STATUS}.redraw[0]")
        box = page.locator(".control-phi input")
        box.fill("20")
        box.press("Enter")
        page.wait_for_function(f"(b) => {STATUS}.redraw[0] > b", arg=before)
        page.wait_for_function("() => window.location.search.includes('phi=20')")
    finally:
        page.context.close()


#: Boxes, page coordinates, of the base-pressure tab's figure, legend and fit text.
BASE_TAB = """() => {
  const find = (root, test) => {
    for (const el of root.querySelectorAll('*')) {
      if (test(el)) return el;
      if (el.shadowRoot) { const f = find(el.shadowRoot, test); if (f) return f; }
    }
    return null;
  };
  const fit = find(document, (el) => el.classList && el.classList.contains('fit-text'));
  const tab = fit.getRootNode().host;  // the tab's column, which holds all three
  const box = (el) => { const b = el.getBoundingClientRect();
                        return [b.left, b.top + scrollY, b.width, b.height]; };
  const figure = find(tab.shadowRoot, (el) => el.classList && el.classList.contains('bk-Figure'));
  const legend = find(tab.shadowRoot, (el) => el.classList && el.classList.contains('legend'));
  return {figure: box(figure), legend: box(legend), fit: box(fit)};
}"""


@pytest.mark.browser
def test_on_a_phone_the_base_pressure_plot_its_legend_and_fit_text_do_not_overlap(
        browser, server):
    page = opened(browser, server, PHONE, is_mobile=True, has_touch=True)
    try:
        boxes = page.evaluate(BASE_TAB)
    finally:
        page.context.close()
    figure, legend, fit = boxes["figure"], boxes["legend"], boxes["fit"]
    assert figure[3] >= 200  # the plot keeps a readable height
    assert legend[1] >= figure[1] + figure[3] - 1  # the legend under the plot
    assert fit[1] >= legend[1] + legend[3] - 1  # the fit text under the legend


#: The width on screen, px, of the column in the force map's window.
MAP_COLUMN_PX = """() => {
  const doc = Bokeh.documents[0];
  const x = doc.get_model_by_name('force-map-x'), col = doc.get_model_by_name('overview-x');
  const width = doc.get_model_by_name('force-map').inner_width;
  return (col.end - col.start) * width / (x.end - x.start);
}"""


MAP_Y = "Bokeh.documents[0].get_model_by_name('force-map-y')"
#: The overview's plotting frame on the screen, px: its left, top, width and height.
OVERVIEW_BOX = """() => {
  const model = Bokeh.documents[0].get_model_by_name('force-overview');
  const view = Object.values(Bokeh.index)[0].owner.get_one(model);
  view.el.scrollIntoView({block: 'center'});  // on a phone the map is further down
  const canvas = view.canvas_view.el.getBoundingClientRect(), frame = view.frame.bbox;
  return [canvas.left + frame.left, canvas.top + frame.top, frame.width, frame.height];
}"""


@pytest.mark.browser
@pytest.mark.parametrize("viewport", [LAPTOP, PHONE])
def test_the_fig4_force_map_shows_a_readable_window_of_its_tall_column(browser, server,
                                                                        viewport):
    page = opened(browser, server, viewport)
    try:
        before = page.evaluate(f"() => {STATUS}.redraw[0]")
        page.locator(".preset-fig4 button").click()
        page.wait_for_function(f"(b) => {STATUS}.redraw[0] > b", arg=before)
        page.wait_for_timeout(300)  # the map's x range follows its new window
        assert page.evaluate(MAP_COLUMN_PX) >= 100
        overview = page.evaluate(
            "() => Bokeh.documents[0].get_model_by_name('force-overview').inner_height")
        assert overview >= 200  # the whole column beside it
        # Dragging the box on the overview down the column moves the map's window down.
        box = page.evaluate(OVERVIEW_BOX)
        top = page.evaluate(f"() => {MAP_Y}.end")
        x, y = box[0] + box[2] / 2, box[1] + 4
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x, y + 0.3 * box[3], steps=8)
        page.mouse.up()
        page.wait_for_function(f"(t) => {MAP_Y}.end < t - 1", arg=top)
    finally:
        page.context.close()


@pytest.mark.browser
@pytest.mark.parametrize("query", ["?eps=30&layers=20000", "?eps=80&m=abc&layers=5000000"])
def test_a_bad_link_opens_a_picture_and_a_note(browser, server, query):
    page = opened(browser, server, LAPTOP, query)
    try:
        # The sidebar may be laid out a moment after the first picture: wait for the note.
        expect(page.locator(".notice-refused")).to_contain_text(
            "link", use_inner_text=True, timeout=WAIT_MS)
        drawn = page.evaluate("""() => {
            const get = (n) => Bokeh.documents[0].get_model_by_name(n).data;
            return get('contacts').x0.length + get('force-image').image.length; }""")
        assert drawn > 0  # segments, or the image of a large scene's forces
        assert page.evaluate(f"() => {STATUS}.text[0]").startswith("Computed in ")
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_status_line_is_text_that_can_be_selected(browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        text = page.evaluate(f"() => {STATUS}.text[0]")
        line = page.locator(".status-text", has_text=text).first
        assert line.inner_text() == text
        assert line.evaluate("el => getComputedStyle(el).userSelect") != "none"
        assert line.evaluate("el => el.scrollWidth <= el.clientWidth + 1")  # wraps, not cut
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_csv_download_holds_the_curve_on_screen(browser, server):
    page = opened(browser, server, LAPTOP, "?layers=80&phi=18")
    try:
        shown = page.evaluate(CURVES)["force network"]
        with page.expect_download(timeout=WAIT_MS) as download:
            page.locator(".csv-basecurve button").click()
        text = Path(download.value.path()).read_text(encoding="utf-8")
    finally:
        page.context.close()
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].startswith("#")]
    header = rows[0]
    network = [float(r[header.index("network_Pa")]) for r in rows[1:]]
    assert len(network) == 80
    np.testing.assert_allclose(network, shown, rtol=1e-6)  # the browser holds float32


@pytest.mark.browser
def test_every_picture_has_its_about_text_and_fig7_its_tab(browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        for view in ("forcemap", "basecurve", "saturation"):
            assert page.locator(f".about-{view} details").count() == 1, view
        about = page.locator(".about-basecurve details")
        about.locator("summary").click()
        assert "walls carry" in about.inner_text()
        # The formulas are typeset (MathJax draws them as SVG).
        page.wait_for_function("""() => { const find = (root) => { for (const el of
            root.querySelectorAll('*')) { if (el.tagName === 'MJX-CONTAINER') return true;
            if (el.shadowRoot && find(el.shadowRoot)) return true; } return false; };
            return find(document); }""")
        before = page.evaluate(f"() => {STATUS}.redraw[0]")
        page.locator(".preset-fig7 button").click()
        page.wait_for_function(f"(b) => {STATUS}.redraw[0] > b", arg=before)
        page.locator(".saturation-note").wait_for(state="visible")
        page.locator(".about-saturation summary").click()
        assert "line chart" in page.locator(".about-saturation details").inner_text()
    finally:
        page.context.close()


@pytest.mark.browser
def test_with_the_ensemble_on_every_typed_value_brings_its_band(browser, server):
    page = opened(browser, server, LAPTOP, "?ensemble=true")
    try:
        page.wait_for_function(f"() => {STATUS}.text[0].includes('ensemble of 200 packings ')")
        for value in ("16", "17.5", "19", "14"):
            box = page.locator(".control-phi input")
            box.fill(value)
            box.press("Enter")
            page.wait_for_function(
                f"(v) => {STATUS}.query[0].includes('phi=' + v + '&') && "
                f"{STATUS}.text[0].includes('ensemble of 200 packings ')", arg=value,
                timeout=30_000)
            band = page.evaluate("() => Bokeh.documents[0].get_model_by_name('ensemble')"
                                 ".data.mean.length")
            assert band == 60
        query = {k: v[0] for k, v in parse_qs(urlparse(page.url).query).items()}
        assert query.get("ensemble") == "True"
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_silo_tab_draws_en_1991_4_janssen_as_computed_by_hand(browser, server, tmp_path):
    page = opened(browser, server, LAPTOP, "?silo_D=4&silo_height=20&solid=wheat&wall=D2")
    try:
        silo = "Bokeh.documents[0].get_model_by_name('silo-curves').data"
        assert page.evaluate(f"() => {silo}.depth.length") == 0  # not shown: not computed
        page.get_by_text("Silo", exact=True).click()
        page.wait_for_function(f"() => {silo}.depth.length > 0")
        data = page.evaluate(f"""() => {{ const d = {silo};
            return {{depth: Array.from(d.depth), en: Array.from(d.en)}}; }}""")
        page.mouse.move(2, LAPTOP["height"] - 2)
        page.screenshot(path=str(tmp_path / "silo.png"))
    finally:
        page.context.close()
    # Wheat, D = 4 m, wall D2: gamma 9 kN/m^3, mu 0.38, K_m 0.54 give 43.1 kPa at 20 m.
    at_20m = float(np.interp(20.0, data["depth"], data["en"]))
    assert at_20m == pytest.approx(43.1, abs=0.05)
