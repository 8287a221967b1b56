"""The explorer by keyboard and screen reader: axe-core finds no critical or serious
violation on any view, the view tabs follow the ARIA tab pattern, the status is a live
region and each picture carries a sentence of what it shows."""

from __future__ import annotations

import pytest
from axe_playwright_python.sync_playwright import Axe
from playwright.sync_api import Browser, Page, expect

from tests.browser.test_page_browser import LAPTOP, STATUS, opened
from tests.harness import FIND_DEEP

#: The view tabs' roles and states, as the mended page gives them.
TABS = """() => {""" + FIND_DEEP + """
  const strip = findDeep(document, (el) => el.role === 'tablist');
  if (!strip) return null;
  const tabs = Array.from(strip.querySelectorAll('[role=tab]'));
  return {names: tabs.map((t) => t.textContent.trim()),
          selected: tabs.map((t) => t.getAttribute('aria-selected')),
          stops: tabs.map((t) => t.tabIndex),
          panels: Array.from(strip.getRootNode().querySelectorAll('[role=tabpanel]')).length,
          focused: tabs.findIndex((t) => t === strip.getRootNode().activeElement)};
}"""
FOCUS_TAB = """(i) => {""" + FIND_DEEP + """
  const strip = findDeep(document, (el) => el.role === 'tablist');
  strip.querySelectorAll('[role=tab]')[i].focus();
}"""


def serious(page: Page) -> list[str]:
    """The critical and serious violations axe-core finds, with the nodes' targets."""
    found = Axe().run(page).response["violations"]
    return [f"{v['id']}: {[n['target'] for n in v['nodes'][:3]]}" for v in found
            if v["impact"] in ("critical", "serious")]


def tabs_ready(page: Page) -> dict:
    page.wait_for_function(f"() => {{ const t = ({TABS})(); return t && t.names.length > 1; }}")
    return page.evaluate(TABS)


@pytest.mark.browser
def test_no_critical_or_serious_violation_on_the_page_or_any_view(browser: Browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        tabs = tabs_ready(page)
        assert serious(page) == []
        for i in range(1, len(tabs["names"])):
            page.evaluate(FOCUS_TAB, i)
            page.keyboard.press("Enter")
            page.wait_for_function(f"() => ({TABS})().selected[{i}] === 'true'")
            page.wait_for_timeout(2000)  # the view is built, drawn and its roles mended
            assert serious(page) == [], tabs["names"][i]
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_view_tabs_are_a_tab_list_the_keyboard_opens(browser: Browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        tabs = tabs_ready(page)
        assert tabs["selected"][0] == "true" and set(tabs["selected"][1:]) == {"false"}
        assert tabs["stops"].count(0) == 1  # one tab stop for the whole strip
        assert tabs["panels"] == len(tabs["names"])
        page.evaluate(FOCUS_TAB, 0)
        page.keyboard.press("ArrowRight")
        assert page.evaluate(TABS)["focused"] == 1
        page.keyboard.press("End")
        last = len(tabs["names"]) - 1
        assert page.evaluate(TABS)["focused"] == last
        page.keyboard.press("ArrowRight")  # round to the first
        assert page.evaluate(TABS)["focused"] == 0
        page.keyboard.press("ArrowLeft")
        page.keyboard.press(" ")  # Space opens the focused tab
        page.wait_for_function(f"() => ({TABS})().selected[{last}] === 'true'")
        assert page.evaluate(TABS)["selected"][0] == "false"
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_status_is_a_live_region_and_each_picture_says_what_it_shows(browser: Browser,
                                                                           server):
    page = opened(browser, server, LAPTOP)
    try:
        line = page.locator(".status-text[role=status]").first
        assert line.get_attribute("aria-live") == "polite"
        said = page.locator(".sentence-basecurve p.plot-sentence")
        before = said.text_content()
        assert "base pressure" in before and "kPa" in before
        assert "contacts" in page.locator(".sentence-forcemap p.plot-sentence").text_content()
        redraws = page.evaluate(f"() => {STATUS}.redraw[0]")
        box = page.locator(".control-phi input")
        box.fill("5")
        box.press("Enter")
        page.wait_for_function(f"(b) => {STATUS}.redraw[0] > b", arg=redraws)
        page.wait_for_function("(b) => { const el = " + """(() => {""" + FIND_DEEP + """
            return findDeep(document, (e) => e.classList && e.classList.contains('plot-sentence')
                            && e.getRootNode().host.classList.contains('sentence-basecurve'));
            })(); return el && el.textContent !== b; }""", arg=before)
    finally:
        page.context.close()


@pytest.mark.browser
def test_the_focus_ring_is_three_pixels_wide(browser: Browser, server):
    page = opened(browser, server, LAPTOP)
    try:
        tabs_ready(page)
        page.evaluate(FOCUS_TAB, 0)
        page.keyboard.press("ArrowRight")
        ring = page.evaluate("""() => {""" + FIND_DEEP + """
            const t = findDeep(document, (el) => el.role === 'tab'
                               && el.tabIndex === 0 && el === el.getRootNode().activeElement);
            const s = getComputedStyle(t); return [s.outlineStyle, parseFloat(s.outlineWidth),
                                                   s.outlineColor]; }""")
        assert ring[0] == "solid" and ring[1] >= 3
        assert ring[2] == "rgb(179, 64, 10)"  # #b3400a: 5.4:1 on the white page
    finally:
        page.context.close()


#: The focused element at the end of the shadow roots' chain: its classes, the classes of
#: its shadow root's host, and those of every host around it.
FOCUSED = """() => { let el = document.activeElement;
  while (el && el.shadowRoot && el.shadowRoot.activeElement) el = el.shadowRoot.activeElement;
  if (!el) return null;
  const host = el.getRootNode().host, within = [];
  for (let h = host; h; h = h.getRootNode().host) within.push(...h.classList);
  return {tag: el.tagName, classes: Array.from(el.classList),
          host: host ? Array.from(host.classList) : [], within: within}; }"""
FOCUS_HEADER = """(fold) => {""" + FIND_DEEP + """
  findDeep(document, (el) => el.matches && el.matches('.card-header')
           && el.getRootNode().host.classList.contains(fold)).focus(); }"""


@pytest.mark.browser
@pytest.mark.parametrize("fold", ["more-controls", "fit-controls"])
def test_a_card_opened_by_its_header_keeps_the_focus_and_tab_enters_it(browser: Browser,
                                                                       server, fold):
    # The card's parts are made when it is first opened, and it draws its header again.
    page = opened(browser, server, LAPTOP)
    try:
        page.evaluate(FOCUS_HEADER, fold)
        assert "card-header" in page.evaluate(FOCUSED)["classes"]
        page.keyboard.press("Enter")
        page.locator(f".{fold} input").first.wait_for(state="attached")  # its parts came
        # The header, drawn again with them, has the focus back.
        page.wait_for_function(f"""(fold) => {{ const f = ({FOCUSED})();
            return f !== null && f.classes.includes('card-header')
                && f.host.includes(fold); }}""", arg=fold)
        page.wait_for_timeout(300)  # nothing takes it away
        focused = page.evaluate(FOCUSED)
        assert "card-header" in focused["classes"] and fold in focused["host"]
        page.keyboard.press("Tab")
        page.wait_for_timeout(200)
        after = page.evaluate(FOCUSED)
        assert "card-header" not in after["classes"], after
        assert fold in after["within"], after  # into the card's first control
    finally:
        page.context.close()


#: The "?" of a control (by its css class): its words, whether they show (and where),
#: its accessible name and description, and whether it has the focus.
HELP = """(control) => {""" + FIND_DEEP + """
  const within = (el) => {  // the css classes of every shadow host around el
    const out = [];
    for (let h = el.getRootNode().host; h; h = h.getRootNode().host) out.push(...h.classList);
    return out;
  };
  const icon = findDeep(document, (el) => el.classList?.contains('help-icon')
                                       && within(el).includes(control));
  if (!icon) return null;
  const tip = icon.getRootNode().getElementById(icon.getAttribute('aria-describedby'));
  const b = tip.getBoundingClientRect();
  return {shown: getComputedStyle(tip).display !== 'none' && b.width > 0, words: tip.textContent,
          role: tip.getAttribute('role'), name: icon.getAttribute('aria-label'),
          tag: icon.tagName, left: b.left, right: b.right, bottom: b.bottom,
          focused: icon.getRootNode().activeElement === icon};
}"""


@pytest.mark.browser
def test_a_controls_help_opens_by_keyboard_and_by_hover_and_escape_hides_it(browser: Browser,
                                                                            server):
    """Panel's "?" opened its words on hover only: a keyboard never reached them. Now the
    "?" is a button the Tab key stops at, described by its words, which show while it is
    focused or hovered, inside the page's width, and Escape hides them."""
    from app.about import help_text

    page = opened(browser, server, LAPTOP)
    try:
        page.wait_for_function(f"() => ({HELP})('control-eps') !== null")
        seen = page.evaluate(HELP, "control-eps")
        assert seen["tag"] == "BUTTON" and seen["role"] == "tooltip"
        assert seen["name"] == "About Internal friction ε (°)"
        assert seen["words"] == help_text("eps") and not seen["shown"]
        for _ in range(40):  # Tab from the top of the page to the "?"
            page.keyboard.press("Tab")
            if page.evaluate(HELP, "control-eps")["focused"]:
                break
        seen = page.evaluate(HELP, "control-eps")
        assert seen["focused"] and seen["shown"]
        assert 0 <= seen["left"] and seen["right"] <= LAPTOP["width"]
        page.keyboard.press("Escape")
        assert not page.evaluate(HELP, "control-eps")["shown"]
        page.keyboard.press("Tab")  # on to the slider: the words stay hidden
        assert not page.evaluate(HELP, "control-eps")["shown"]
        page.locator(".control-eps .help-icon").hover()
        assert page.evaluate(HELP, "control-eps")["shown"]  # the pointer opens them again
        page.mouse.move(LAPTOP["width"] - 5, LAPTOP["height"] - 5)
        assert not page.evaluate(HELP, "control-eps")["shown"]
    finally:
        page.context.close()


@pytest.mark.browser
def test_each_preset_button_is_described_by_its_figures_title(browser: Browser, server):
    """The presets are Bokeh's own buttons, which have no hover title: the access layer
    gives each its figure's title, for the pointer and a screen reader, and the keyboard
    presses one as the pointer does."""
    from app.explorer import Explorer

    titles = {f"preset-{key}": preset["title"] for key, preset in Explorer().presets.items()}
    page = opened(browser, server, LAPTOP)
    try:
        for css, title in titles.items():
            button = page.locator(f".{css} button")
            expect(button).to_have_attribute("title", title)
            expect(button).to_have_accessible_description(title)
        page.locator(".preset-fig4 button").focus()
        page.keyboard.press("Enter")
        expect(page.locator(".notice")).to_contain_text("Fig. 4", use_inner_text=True)
    finally:
        page.context.close()
