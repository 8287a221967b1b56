"""The picture first: how much of the first screen is drawn plot, how many words it
holds, where a phone shows its first picture, and help that opens beside the picture
instead of over it."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, Page

from tests.browser.test_page_browser import LAPTOP, PHONE, opened
from tests.harness import ALL_DEEP, FIND_DEEP

PROJECTOR = {"width": 1280, "height": 720}
#: Words (runs holding a letter or digit) of the text drawn inside the first screen,
#: leaving out what is folded (a closed <details>) or out of sight (the sentences kept
#: for screen readers); and the share of the screen covered by visible plots.
FIRST_SCREEN = """() => {""" + ALL_DEEP + """
  const W = innerWidth, H = innerHeight, all = allDeep(document);
  const up = (el) => el.parentElement || (el.getRootNode() && el.getRootNode().host);
  const shown = (el) => { if (!el.checkVisibility({opacityProperty: true,
                                                   visibilityProperty: true})) return false;
    for (let e = el; e; e = up(e)) {
      if (e.tagName === 'DETAILS' && !e.open && !(el.closest && el.closest('summary')))
        return false;
      if (e.classList && e.classList.contains('plot-sentence')) return false; }
    return true; };
  let words = 0;
  for (const root of [document, ...all.filter((e) => e.shadowRoot).map((e) => e.shadowRoot)]) {
    const texts = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
    for (let n = texts.nextNode(); n; n = texts.nextNode()) {
      const p = n.parentElement, t = n.textContent.trim();
      if (!t || !p || ['SCRIPT', 'STYLE'].includes(p.tagName) || !shown(p)) continue;
      const r = document.createRange(); r.selectNodeContents(n);
      const b = r.getBoundingClientRect();
      if (b.width < 1 || b.bottom <= 0 || b.top >= H || b.right <= 0 || b.left >= W) continue;
      words += t.split(/\\s+/).filter((w) => /[\\p{L}\\p{N}]/u.test(w)).length;
    }
  }
  let area = 0, first = Infinity;
  for (const el of all) {
    if (!(el.classList && el.classList.contains('bk-Figure')) || !shown(el)) continue;
    const b = el.getBoundingClientRect();
    if (b.width < 20 || b.height < 20) continue;
    first = Math.min(first, b.top + scrollY);
    area += Math.max(0, Math.min(b.right, W) - Math.max(b.left, 0))
          * Math.max(0, Math.min(b.bottom, H) - Math.max(b.top, 0));
  }
  return {words, share: area / (W * H), first,
          width: document.documentElement.scrollWidth};
}"""


def settled(page: Page, script: str, every_ms: int = 1000) -> dict:
    """What ``script`` reads off the page once two readings ``every_ms`` apart agree:
    the layout settles after the first pictures, later on a busy machine."""
    seen, last = page.evaluate(script), None
    for _ in range(30):
        if seen == last:
            break
        page.wait_for_timeout(every_ms)
        seen, last = page.evaluate(script), seen
    return seen


def read_tab(browser: Browser, server: str, viewport: dict[str, int], tab: str, query: str,
             script: str, *, drawn: str, **context: object) -> dict:
    """What ``script`` reads off the page opened at ``query`` (in a browser context of
    ``context``) once its tab ``tab`` is shown and ``drawn`` (a script's expression: its
    data arrived) holds."""
    page = opened(browser, server, viewport, query, **context)
    try:
        page.locator(".bk-tab", has_text=tab).first.click()
        page.wait_for_function(f"() => {drawn}")
        return settled(page, script)
    finally:
        page.context.close()


def first_screen(browser: Browser, server: str, viewport: dict[str, int],
                 **context: object) -> dict:
    page = opened(browser, server, viewport, **context)
    try:
        return settled(page, FIRST_SCREEN)
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_phone_page_does_not_scroll_sideways_and_its_first_picture_is_near(browser,
                                                                                 server):
    seen = first_screen(browser, server, PHONE, is_mobile=True, has_touch=True)
    assert seen["first"] < 2 * PHONE["height"]  # was 2.8 screens down


@pytest.mark.browser
def test_on_a_phone_the_picture_is_on_the_first_screen_and_nothing_scrolls_sideways(
        browser, server):
    seen = first_screen(browser, server, PHONE, is_mobile=True, has_touch=True)
    assert seen["width"] <= PHONE["width"]
    assert seen["first"] < PHONE["height"]


@pytest.mark.browser
@pytest.mark.parametrize("viewport", [LAPTOP, PROJECTOR])
def test_the_first_screen_holds_far_fewer_words_than_a_paragraph_per_control(
        browser, server, viewport):
    seen = first_screen(browser, server, viewport)
    assert seen["words"] <= 200  # about 430 with a paragraph under every control
    assert seen["share"] >= 0.3


@pytest.mark.browser
def test_at_least_half_of_a_projectors_first_screen_is_drawn_plot(browser, server):
    seen = first_screen(browser, server, PROJECTOR)
    assert seen["share"] >= 0.5  # was 37 %


@pytest.mark.browser
@pytest.mark.parametrize("viewport", [LAPTOP, PROJECTOR])
def test_the_first_screen_holds_at_most_80_words(browser, server, viewport):
    """A setting shows only while what it sets is on, the fit's text is folded with its
    buttons, legends name only what is drawn, and the notice line is empty when there
    is nothing to say: about 80 words where there were 430 (80, and the header's
    "Lesson")."""
    seen = first_screen(browser, server, viewport)
    assert seen["words"] <= 81


#: Boxes of the open about sheet and of every visible plot, viewport coordinates.
SHEET_AND_PLOTS = """() => {""" + ALL_DEEP + """
  const sheets = [], plots = [];
  for (const el of allDeep(document)) {
    const b = el.getBoundingClientRect(), box = [b.left, b.top, b.right, b.bottom];
    if (el.matches('details.about[open] > .sheet')) sheets.push(box);
    if (el.classList.contains('bk-Figure') && el.checkVisibility() && b.width > 20) plots.push(box);
  }
  return {sheets, plots};
}"""


@pytest.mark.browser
@pytest.mark.parametrize("view", ["forcemap", "basecurve"])
def test_an_about_text_opens_beside_the_pictures_without_covering_or_moving_them(
        browser, server, view):
    page = opened(browser, server, LAPTOP)
    try:
        before = settled(page, SHEET_AND_PLOTS)
        page.locator(f".about-{view} summary").click()
        after = settled(page, SHEET_AND_PLOTS, every_ms=300)
        assert len(after["sheets"]) == 1
        left, top, right, bottom = after["sheets"][0]
        assert right - left > 200 and bottom - top > 300  # a sheet to read, not a line
        for x0, y0, x1, y1 in after["plots"]:
            assert x1 <= left or x0 >= right or y1 <= top or y0 >= bottom, "covers a plot"
        assert after["plots"] == before["plots"]  # nothing moved
        page.locator(f".about-{view} .close").click()
        page.wait_for_function("() => {" + FIND_DEEP + """
            return findDeep(document, (el) => el.matches('details.about[open]')) === null; }""")
    finally:
        page.context.close()



#: Each slider's number box that is drawn: its value's width against the room the box
#: leaves it (inside its padding), and whether a spin arrow is drawn over it.
NUMBER_BOXES = """() => {""" + ALL_DEEP + """
  const out = [], ctx = document.createElement('canvas').getContext('2d');
  for (const el of allDeep(document)) {
    if (el.tagName !== 'INPUT' || !el.closest('.bk-input-group')) continue;
    const host = el.getRootNode().host;
    // A slider's box, or a number box of its own (the seed's): a box with spin buttons.
    const number = el.parentElement.querySelector('.bk-spin-btn') !== null;
    if (!host || !(number || host.classList.contains('slider-edit'))
        || !el.checkVisibility()) continue;
    const style = getComputedStyle(el);
    ctx.font = `${style.fontWeight} ${style.fontSize} ${style.fontFamily}`;
    const room = el.clientWidth - parseFloat(style.paddingLeft)
                 - parseFloat(style.paddingRight);
    const arrows = Array.from(el.parentElement.querySelectorAll('.bk-spin-btn'));
    let name = '';
    for (let e = host; e && !name; e = e.parentElement || e.getRootNode().host)
      name = Array.from(e.classList || []).find((c) => c.startsWith('control-')) || '';
    out.push({name, value: el.value, text: ctx.measureText(el.value).width, room,
              arrows: arrows.filter((a) => a.checkVisibility()).length});
  }
  return out;
}"""


@pytest.mark.browser
@pytest.mark.parametrize("viewport", [PROJECTOR, LAPTOP], ids=["projector", "laptop"])
def test_every_number_box_shows_its_whole_value_with_no_arrow_over_it(browser, server,
                                                                      viewport):
    """The slider's boxes beside a long label ("Internal friction ε (°):") are the
    narrowest: the value fits inside the box, and no spin arrow is drawn over it, from
    the first paint on (the access layer hides the arrows only later), with the folded
    controls and the point load's magnitude shown too."""
    page = opened(browser, server, viewport, "?load=point")
    try:
        first = page.evaluate(NUMBER_BOXES)
        page.locator(".more-controls .card-header").first.click()
        # The folded boxes are made as the fold opens: read at their first frame too.
        page.locator(".control-seed input").first.wait_for(state="visible")
        unfolded = page.evaluate(NUMBER_BOXES)
        boxes = settled(page, NUMBER_BOXES)
    finally:
        page.context.close()
    assert len(first) >= 5, first  # phi, eps, m, layers and the magnitude
    assert len(boxes) >= len(first) + 4, boxes  # and the folded ones, the seed's with them
    assert "control-seed" in {box["name"] for box in unfolded}, unfolded
    for box in first + unfolded + boxes:
        assert box["text"] <= box["room"], box
        assert box["arrows"] == 0, box


#: The buttons drawn in the sidebar past its right edge: each one's label and overhang, px.
BUTTONS_PAST_SIDEBAR = """() => {""" + ALL_DEEP + """
  const all = allDeep(document);
  const bar = all.find((e) => e.classList && e.classList.contains('sidebar'));
  if (!bar) return null;
  const edge = bar.getBoundingClientRect().right;
  const inBar = (el) => {
    for (let e = el; e; e = e.parentElement || (e.getRootNode() && e.getRootNode().host))
      if (e === bar) return true;
    return false;
  };
  return all.filter((el) => el.classList && el.classList.contains('bk-btn')
                     && el.checkVisibility() && inBar(el))
    .map((el) => ({label: el.textContent.trim(), past: el.getBoundingClientRect().right - edge}))
    .filter((b) => b.past > 0.5);
}"""


@pytest.mark.browser
def test_every_button_of_the_sidebar_lies_inside_it(browser, server):
    """Each button group fits the sidebar's width on one line, with the folds open and
    every setting shown ("other widths" of the comparison once ran past its edge)."""
    page = opened(browser, server, PROJECTOR, "?load=point&dem=true")
    try:
        for fold in ("more-controls", "fit-controls"):
            page.locator(f".{fold} .card-header").first.click()
        page.locator(".control-compare").first.wait_for(state="visible")
        past = settled(page, BUTTONS_PAST_SIDEBAR)
    finally:
        page.context.close()
    assert past == [], past


#: The real grains' two maps on the page, by their figures' names: where each lies, px.
REAL_GRAINS = """() => Object.fromEntries(["dem-map", "dem3d-slice"].map((name) => {
  const view = Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name(name));
  const b = view.el.getBoundingClientRect();
  return [name, {left: b.left, top: b.top + scrollY, width: b.width, height: b.height}];
}))"""


@pytest.mark.browser
def test_on_a_phone_the_real_grains_maps_go_one_under_the_other(browser, server):
    """Side by side, the 2-D DEM's map and the 3-D slice once needed 400 px: the page
    scrolled sideways from the tab's first showing on, and the tall column's map was a
    strip 118 px high."""
    page = opened(browser, server, PHONE, "?m=10&layers=60&spread=0.05&seed=1&dem=true",
                  is_mobile=True, has_touch=True)  # Fig. 3a's scene: its DEM run is shipped
    try:
        page.locator(".bk-tab", has_text="Real grains").first.click()
        # The tab's maps are made when it is first shown: null until then.
        page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('dem-contacts')"
                               "?.data.x0.length > 0")
        maps = settled(page, REAL_GRAINS)
        width = page.evaluate("() => document.documentElement.scrollWidth")
    finally:
        page.context.close()
    flat, cut = maps["dem-map"], maps["dem3d-slice"]
    assert width <= PHONE["width"]
    assert cut["top"] >= flat["top"] + flat["height"]  # under it, not beside it
    assert flat["height"] >= 300 and cut["height"] >= 200
    assert min(flat["width"], cut["width"]) >= 0.8 * PHONE["width"]


#: Fig. 7's plot, its legend (the rows under "points: data") and the fits' words under
#: them, as boxes in the page's coordinates.
FIG7 = """() => {""" + FIND_DEEP + """
  const box = (el) => { const b = el.getBoundingClientRect();
    return {left: b.left, top: b.top + scrollY, right: b.right, bottom: b.bottom + scrollY,
            width: b.width}; };
  const fig = Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name('saturation-3d'));
  const legend = findDeep(document, (el) => el.classList?.contains('legend')
                                         && el.textContent.includes('points: data'));
  const fits = findDeep(document, (el) => el.classList?.contains('fig7-fits')
                                       && el.textContent.includes('fitted'));
  return {plot: box(fig.el), legend: box(legend), fits: box(fits)};
}"""
FULL_HD = {"width": 1920, "height": 1080}


@pytest.mark.browser
@pytest.mark.parametrize(("viewport", "query", "under"), [
    (PROJECTOR, "", True), (PROJECTOR, "?presenter=1", True), (FULL_HD, "", False)],
    ids=["projector", "presenter", "full-hd"])
def test_fig7s_legend_lies_clear_of_the_plot_and_of_the_words_under_it(
        browser, server, viewport, query, under):
    """Beside the plot in half of a 1280 px screen, the legend's eight long rows left the
    plot 290 px wide (a frame of 180 px in presenter mode, its labels cut) and ran 60 px
    past the plot's box, over the fits' words."""
    seen = read_tab(browser, server, viewport, "Fig. 7", query, FIG7,
                    drawn="Bokeh.documents[0].get_model_by_name('fig7-fits')"
                          "?.data.xs.length > 0")
    plot, legend, fits = seen["plot"], seen["legend"], seen["fits"]
    if under:
        assert legend["top"] >= plot["bottom"] - 1
        assert plot["width"] >= 0.9 * legend["width"] >= 500
    else:  # a wide screen has room beside it
        assert legend["left"] >= plot["right"] - 1 and plot["width"] >= 500
    assert fits["top"] >= max(legend["bottom"], plot["bottom"]) - 1


@pytest.mark.browser
def test_on_a_phone_a_plot_is_taller_than_its_least_height(browser, server):
    """The phone's 340 px plot height once went to an element that is never drawn: each
    plot was its least height, 240 px."""
    page = opened(browser, server, PHONE, is_mobile=True, has_touch=True)
    try:
        height = page.evaluate("() => Bokeh.index.find_one(Bokeh.documents[0]"
                               ".get_model_by_name('base-curve')).el.offsetHeight")
    finally:
        page.context.close()
    assert height >= 330


#: The silo's plot, its legend, its first control, and each "?" right of the tabs' left
#: edge, against the tabs' box (page coordinates).
SILO_FIRST_SCREEN = """() => {""" + ALL_DEEP + FIND_DEEP + """
  const box = (el) => { const b = el.getBoundingClientRect();
    return {top: b.top + scrollY, bottom: b.bottom + scrollY, left: b.left, right: b.right}; };
  const fig = Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name('silo'));
  const tabs = allDeep(document).find((el) => el.classList?.contains('picture-tabs'));
  const legend = findDeep(document, (el) => el.classList?.contains('legend')
                                         && el.textContent.includes('Floor pressure by'));
  const first = findDeep(document, (el) => el.classList?.contains('control-silo_D'));
  const icons = allDeep(document).filter((el) => el.classList?.contains('help-icon')
    && box(el).left > box(tabs).left && el.getBoundingClientRect().width > 0);
  const solids = allDeep(document).find((el) => el.classList?.contains('control-solid'));
  const buttons = [...(solids.shadowRoot || solids).querySelectorAll('button')];
  return {plot: box(fig.el), legend: box(legend), control: box(first), tabs: box(tabs),
          icons: icons.map((el) => box(el).right),
          solids: buttons.map((el) => box(el).top)};
}"""


@pytest.mark.browser
def test_the_silos_plot_is_on_a_projectors_first_screen_clear_of_its_controls(
        browser, server):
    """Under its five controls and a six-line headline the silo's plot started 60 px
    above a 1280 x 720 screen's bottom edge; the sliders each took a row of their own
    (their sizes went to an object that is not drawn), and the bulk density's help icon
    was pushed past the tab's edge. Now the answer and the plot come first, the controls
    under them, and nothing overlaps."""
    seen = read_tab(browser, server, PROJECTOR, "Silo", "", SILO_FIRST_SCREEN,
                    drawn="Bokeh.documents[0].get_model_by_name('silo-curves')"
                          "?.data.depth.length > 0")
    plot, legend, control = seen["plot"], seen["legend"], seen["control"]
    assert plot["bottom"] <= PROJECTOR["height"]  # the whole plot on the first screen
    assert control["top"] >= max(plot["bottom"], legend["bottom"]) - 1
    assert len(seen["icons"]) >= 5  # D, H, the solid, the wall, the bulk density
    assert max(seen["icons"]) <= seen["tabs"]["right"]
    # The five bulk solids in one line: the last, "cement", had wrapped onto a second.
    assert len(seen["solids"]) == 5 and max(seen["solids"]) - min(seen["solids"]) < 1


@pytest.mark.browser
def test_on_a_phone_the_silos_controls_take_the_screens_width(browser, server):
    """Capped at 215 px so that two share a row on a wide screen, the silo's sliders
    would each be a short one alone in its row on a phone."""
    seen = read_tab(browser, server, PHONE, "Silo", "", SILO_FIRST_SCREEN,
                    drawn="Bokeh.documents[0].get_model_by_name('silo-curves')"
                          "?.data.depth.length > 0", is_mobile=True, has_touch=True)
    control = seen["control"]
    assert control["right"] - control["left"] >= 0.8 * PHONE["width"]
