"""The lesson in a real Chromium at a projector's 1280 x 720: it steps with Next, Back and
the arrow keys, each step has its own link, the picture waits for a prediction (out of
the keyboard's and a screen reader's reach too), presenter mode draws axis labels a
room can read, and axe-core finds no critical or serious violation at any step.

Its screenshots go to the test's temporary folder.
"""

from __future__ import annotations

from urllib.parse import parse_qs, urlparse

import pytest
from playwright.sync_api import Page, expect

from app.lesson import load_lesson
from app.presenter import AXIS_LABEL_PX, TICK_PX
from tests.browser.test_a11y_browser import serious
from tests.harness import ALL_DEEP, FIND_DEEP, WAIT_MS

PROJECTOR = {"width": 1280, "height": 720}
LESSON = load_lesson("silo-effect")
COUNT = len(LESSON.steps)
STATUS = "Bokeh.documents[0].get_model_by_name('status').data"
#: The opacity of the pictures (the element of class "pictures").
OPACITY = f"""() => {{ {FIND_DEEP}
  const el = findDeep(document, (e) => e.classList && e.classList.contains('pictures'));
  return parseFloat(getComputedStyle(el).opacity);
}}"""
#: Whether the pictures are inert (no tab stop, hidden from a screen reader).
INERT = f"""() => {{ {FIND_DEEP}
  return findDeep(document, (e) => e.classList && e.classList.contains('pictures')).inert;
}}"""
#: The font sizes of the base-pressure figure's axis labels and tick labels, px.
FONTS = """() => {
  const fig = Bokeh.documents[0].get_model_by_name('base-curve');
  const px = (s) => parseFloat(typeof s === 'string' ? s : s.value);
  return [...fig.below, ...fig.left].filter((a) => 'axis_label_text_font_size' in a)
    .flatMap((a) => [px(a.axis_label_text_font_size), px(a.major_label_text_font_size)]);
}"""

#: Each drawn canvas above or beside the base-pressure legend: [its bottom, its top, the
#: legend's top, the legend's bottom], px.
OVER_LEGEND = f"""() => {{ {ALL_DEEP}
  const all = allDeep(document);
  const legend = all.find((e) => e.classList && e.classList.contains('curve-legend'))
    .getBoundingClientRect();
  return all.filter((e) => e.tagName === 'CANVAS').map((c) => c.getBoundingClientRect())
    .filter((r) => r.width > 0 && r.left < legend.right && r.right > legend.left)
    .map((r) => [r.bottom, r.top, legend.top, legend.bottom]);
}}"""


#: [the top of the lesson's answer, the bottom of the figure ``name``, the window's
#: height, its scroll], px.
ANSWER_AND_PLOT = f"""(name) => {{ {FIND_DEEP}
  const answer = findDeep(document, (e) => e.classList && e.classList.contains('lesson-answer'));
  const fig = Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name(name)).el;
  return [answer.getBoundingClientRect().top, fig.getBoundingClientRect().bottom,
          window.innerHeight, window.scrollY];
}}"""


@pytest.fixture
def projector(open_page):
    """``projector("?query")``: a fresh page at 1280 x 720, once it has drawn."""
    return lambda query="": open_page(query, PROJECTOR)


def at_step(page: Page, n: int) -> None:
    """Wait until the page shows step ``n`` (1-based) and the address bar holds it."""
    expect(page.locator(".lesson-heading")).to_contain_text(f"step {n} of {COUNT}")
    expect(page.locator(".lesson-title")).to_have_text(LESSON.steps[n - 1].title)
    page.wait_for_function("(n) => new URLSearchParams(location.search).get('step') === n",
                           arg=str(n), timeout=WAIT_MS)
    query = {k: v[0] for k, v in parse_qs(urlparse(page.url).query).items()}
    assert query["lesson"] == "silo-effect"


def typed(page: Page, name: str) -> str:
    """What the box of control ``name`` shows."""
    return page.locator(f".control-{name} input").first.input_value()


@pytest.mark.browser
def test_the_lesson_steps_with_next_back_and_the_arrow_keys(projector, tmp_path):
    page = projector("?lesson=silo-effect")
    at_step(page, 1)
    next_, back = (page.get_by_role("button", name=n, exact=True) for n in ("Next", "Back"))
    expect(back).to_be_disabled()
    for n in range(2, COUNT + 1):
        next_.click()
        at_step(page, n)
        if n in (2, 6):
            page.screenshot(path=str(tmp_path / f"lesson-step{n}.png"))
    expect(next_).to_be_disabled()
    back.click()
    at_step(page, COUNT - 1)
    # The arrow keys, with the focus on the page itself.
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press("ArrowLeft")
    at_step(page, COUNT - 2)
    page.keyboard.press("ArrowRight")
    at_step(page, COUNT - 1)
    for n in range(COUNT - 2, 0, -1):
        page.keyboard.press("ArrowLeft")
        at_step(page, n)
    # A slider with the focus takes the arrows for itself: the step stays.
    page.locator(".control-phi .noUi-handle").focus()
    page.keyboard.press("ArrowRight")
    # A value moved off the step's scene joins the step's link.
    page.wait_for_function("() => location.search.includes('phi=0.5')")
    at_step(page, 1)


@pytest.mark.browser
def test_the_picture_waits_for_a_prediction(projector, tmp_path):
    page = projector("?lesson=silo-effect&step=2")
    at_step(page, 2)
    show = page.get_by_role("button", name="Show me")
    expect(show).to_be_disabled()
    assert page.evaluate(OPACITY) < 0.5  # dimmed until the student has predicted
    # Neither the keyboard nor a screen reader reaches the answer before the eye does.
    page.wait_for_function(INERT)
    step = LESSON.steps[1]
    wrong = next(c for c in step.choices if c != step.answer)
    page.get_by_role("button", name=wrong, exact=True).click()
    expect(show).to_be_enabled()
    show.click()
    expect(page.locator(".lesson-answer")).to_contain_text(f"Not quite: {step.answer}.")
    expect(page.locator(".lesson-answer")).to_contain_text(step.reveal)
    page.wait_for_function(f"() => ({OPACITY})() === 1")
    page.wait_for_function(f"() => !({INERT})()")
    # The answer's lines push the plots down, and the page is laid out again: the base
    # curve's canvas, as tall as before, ran over its legend.
    page.wait_for_timeout(500)
    for bottom, top, legend_top, legend_bottom in page.evaluate(OVER_LEGEND):
        assert bottom <= legend_top + 1 or top >= legend_bottom - 1
    page.screenshot(path=str(tmp_path / "lesson-step2-shown.png"))
    page.get_by_role("button", name="Next", exact=True).click()
    at_step(page, 3)
    assert page.evaluate(OPACITY) < 0.5  # the next step hides its picture again
    page.wait_for_function(INERT)


@pytest.mark.browser
def test_the_answer_brings_its_picture_onto_a_projectors_screen(projector, tmp_path):
    """The last step in presenter mode: under the bar and the answer, the silo's plot
    started 510 px down a 720 px screen. Shown, the page scrolls until the plot ends on
    screen, the answer still there; Back takes it up to the question again."""
    page = projector(f"?lesson=silo-effect&step={COUNT}&presenter=1")
    at_step(page, COUNT)
    _, bottom, height, scrolled = page.evaluate(ANSWER_AND_PLOT, "silo")
    assert bottom > height and scrolled == 0  # what the step asks of the page
    step = LESSON.steps[-1]
    page.get_by_role("button", name=step.answer, exact=True).click()
    page.get_by_role("button", name="Show me", exact=True).click()
    expect(page.locator(".lesson-answer")).to_contain_text(step.reveal)
    page.wait_for_function(f"(name) => {{ const [top, bottom, height] = ({ANSWER_AND_PLOT})(name);"
                           " return bottom <= height && top >= 0; }", arg="silo",
                           timeout=WAIT_MS)
    page.screenshot(path=str(tmp_path / "lesson-last-step-shown.png"))
    page.get_by_role("button", name="Back", exact=True).click()
    at_step(page, COUNT - 1)
    page.wait_for_function("() => window.scrollY === 0", timeout=WAIT_MS)


@pytest.mark.browser
def test_the_header_opens_the_lesson_and_leaves_it_on_the_same_page(projector, tmp_path):
    """The header's "Lesson", from the keyboard, puts the lesson's bar on the page (no
    new page: a room counts each page an address opens) and the arrow keys step it;
    "Leave the lesson" takes it away, the scene kept with the value a student moved,
    every value in the address bar, the pictures shown again."""
    page = projector()
    page.evaluate("() => { window.samePage = true; }")
    door = page.get_by_role("button", name="Lesson", exact=True)
    door.focus()
    page.keyboard.press("Enter")
    at_step(page, 1)
    assert page.evaluate(OPACITY) < 0.5
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press("ArrowRight")
    at_step(page, 2)
    page.locator(".control-phi .noUi-handle").focus()
    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => location.search.includes('phi=15.5')")
    page.get_by_role("button", name="Leave the lesson", exact=True).click()
    expect(page.locator(".lesson")).to_have_count(0)
    page.wait_for_function("() => !location.search.includes('lesson=')"
                           " && location.search.includes('layers=400')", timeout=WAIT_MS)
    query = {k: v[0] for k, v in parse_qs(urlparse(page.url).query).items()}
    assert query["phi"] == "15.5" and query["m"] == str(LESSON.steps[1].scene["m"])
    page.wait_for_function(f"() => ({OPACITY})() === 1 && !({INERT})()")
    assert page.evaluate("() => window.samePage === true")
    page.screenshot(path=str(tmp_path / "left-the-lesson.png"))
    page.get_by_role("button", name="Lesson", exact=True).click()
    at_step(page, 1)


@pytest.mark.browser
def test_each_steps_link_opens_that_step(projector):
    for n, step in enumerate(LESSON.steps, 1):
        page = projector(f"?lesson=silo-effect&step={n}")
        at_step(page, n)
        assert [typed(page, "m"), typed(page, "layers")] == [
            str(step.scene["m"]), str(step.scene["layers"])]
        assert page.evaluate(f"() => {STATUS}.redraw[0]") >= 1
        # The address bar holds the lesson and the step alone: the step implies the rest.
        assert urlparse(page.url).query == f"lesson=silo-effect&step={n}"
        page.context.close()


@pytest.mark.browser
def test_presenter_mode_draws_axis_labels_a_room_can_read(projector, tmp_path):
    page = projector("?lesson=silo-effect&step=2&presenter=1")
    at_step(page, 2)
    sizes = page.evaluate(FONTS)
    assert min(sizes) >= 20 and max(sizes) >= AXIS_LABEL_PX
    assert "presenter=1" in page.url
    # With the answer shown, the lesson's bar is at its tallest: the plot keeps the
    # height its large labels need, and is not drawn over its legend.
    page.get_by_role("button", name=LESSON.steps[1].answer, exact=True).click()
    page.get_by_role("button", name="Show me", exact=True).click()
    page.wait_for_function(f"() => ({OPACITY})() === 1")
    page.wait_for_timeout(500)  # the layout after the answer's lines
    for bottom, top, legend_top, legend_bottom in page.evaluate(OVER_LEGEND):
        assert bottom <= legend_top + 1 or top >= legend_bottom - 1
    page.screenshot(path=str(tmp_path / "lesson-presenter.png"))
    # The toggle switches it off and on again on any page.
    plain = projector()
    assert max(plain.evaluate(FONTS)) < 20
    plain.get_by_role("button", name="Presenter mode").click()
    plain.wait_for_function(f"() => Math.min(...({FONTS})()) >= {TICK_PX}")
    plain.wait_for_function("() => location.search.startsWith('?presenter=1')")


@pytest.mark.browser
@pytest.mark.parametrize("query", ["?lesson=silo-effect", "?lesson=silo-effect&presenter=1"])
def test_no_critical_or_serious_violation_at_any_step_asked_or_answered(projector, query):
    page = projector(query)
    for n, step in enumerate(LESSON.steps, 1):
        at_step(page, n)
        page.wait_for_timeout(1600)  # the step's views drawn and their roles mended
        assert serious(page) == [], f"step {n}, asked"
        page.get_by_role("button", name=step.answer, exact=True).click()
        page.get_by_role("button", name="Show me").click()
        expect(page.locator(".lesson-answer")).to_contain_text(step.reveal)
        assert serious(page) == [], f"step {n}, answered"
        if n < COUNT:
            page.get_by_role("button", name="Next", exact=True).click()


#: How opaque the force map is as drawn: the product of its own opacity and of every
#: ancestor's that draws a box (one drawn as its parts alone, display: contents, as the
#: pictures' box is on a phone, dims nothing).
DRAWN_OPACITY = """() => {
  let el = Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name('force-map')).el;
  let opacity = 1;
  for (; el; el = el.parentElement || el.getRootNode().host) {
    const style = getComputedStyle(el);
    if (style.display !== 'contents') opacity *= parseFloat(style.opacity);
  }
  return opacity;
}"""
#: On the page, px: the lesson bar's bottom, the lowest bottom of its words and choices,
#: the force map's top and bottom, the base-pressure plot's top (the step's view), the
#: first control's top, and how wide the page scrolls.
LESSON_BOXES = f"""() => {{ {FIND_DEEP}
  const box = (cls) => findDeep(document, (e) => e.classList && e.classList.contains(cls))
    .getBoundingClientRect();
  const plot = (name) => Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name(name))
    .el.getBoundingClientRect();
  return {{bar: box('lesson').bottom,
          parts: Math.max(box('lesson-words').bottom, box('lesson-choices').bottom),
          map: plot('force-map').top, map_bottom: plot('force-map').bottom,
          view: plot('base-curve').top, control: box('control-phi').top,
          width: document.documentElement.scrollWidth}};
}}"""


@pytest.mark.browser
def test_on_a_phone_the_lesson_holds_its_words_above_a_picture_that_waits(browser, server,
                                                                          tmp_path):
    """On a phone the bar was 4 px to 110 px tall, its words running over the pictures,
    and the pictures, drawn as their parts alone, were not dimmed at all."""
    from tests.browser.test_page_browser import PHONE, opened

    page = opened(browser, server, PHONE, "?lesson=silo-effect&step=2", is_mobile=True,
                  has_touch=True)
    try:
        at_step(page, 2)
        boxes = page.evaluate(LESSON_BOXES)
        assert boxes["width"] <= PHONE["width"]
        assert boxes["parts"] <= boxes["bar"] + 1  # the bar holds its words and choices
        assert boxes["map"] >= boxes["bar"]  # the picture starts under the bar
        # The step's own view comes next, before the controls: under them it was 1.8
        # screens down.
        assert boxes["map_bottom"] <= boxes["view"] < boxes["control"]
        assert page.evaluate(DRAWN_OPACITY) < 0.5  # dimmed until the student predicts
        page.screenshot(path=str(tmp_path / "lesson-phone-asked.png"), full_page=True)
        step = LESSON.steps[1]
        page.get_by_role("button", name=step.answer, exact=True).click()
        page.get_by_role("button", name="Show me").click()
        expect(page.locator(".lesson-answer")).to_contain_text("Right.")
        page.wait_for_function(f"() => ({DRAWN_OPACITY})() === 1")
        page.screenshot(path=str(tmp_path / "lesson-phone-shown.png"), full_page=True)
    finally:
        page.context.close()
