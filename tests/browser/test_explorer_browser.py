"""The explorer in a real Chromium: it draws, it follows the controls, it refuses well.

Run by CI like every other test (``bash scripts/test``); it needs Debian's chromium.
Its screenshots go to the test's temporary folder; the README's pictures are made on
purpose by ``scripts/screenshots.py``.
"""

from __future__ import annotations

import math
import re
from urllib.parse import parse_qs, urlparse

import numpy as np
import pytest
from playwright.sync_api import expect

import granpack
from app.scene import Scene, SessionSettings

# What the browser holds: the data behind the plots and the status bar's text.
STATUS = "Bokeh.documents[0].get_model_by_name('status').data"
DATA = """(name) => {
  // A ColumnDataSource's columns as plain arrays (the browser keeps typed arrays).
  const plain = (v) => ArrayBuffer.isView(v) ? Array.from(v)
                     : Array.isArray(v) ? v.map(plain) : v;
  const data = Bokeh.documents[0].get_model_by_name(name).data;
  return Object.fromEntries(Object.entries(data).map(([k, v]) => [k, plain(v)]));
}"""
# Width and height of each figure's canvas, by the figure's name.
FIGURES = """() => {
  const out = {}, todo = [...Bokeh.index.roots];
  while (todo.length) {
    const view = todo.pop();
    if (view.model.type === "Figure") {
      const {width, height} = view.canvas_view.bbox;
      out[view.model.name] = [width, height];
    }
    todo.push(...(view.child_views ?? []));
  }
  return out;
}"""


REDRAWN = f"(before) => {STATUS}.redraw[0] > before"


def expected_counts(values: dict) -> tuple[int, int]:
    """Particles (the base layer included) and contacts of a scene, by granpack."""
    column = granpack.Column2D(values["m"], values["layers"], values["phi"], values["eps"],
                               spread=values["spread"], seed=values["seed"])
    base = column.m + column.layers % 2
    return column.particles[0].size + base, column.layers * column.contacts_per_row


def network_curve(page) -> list[float]:
    curves = page.evaluate(DATA, "curves")
    return curves["ys"][curves["label"].index("force network")]


def redraws(page) -> int:
    return page.evaluate(f"() => {STATUS}.redraw[0]")


def scene_in_address_bar(page) -> dict[str, str]:
    return {k: v[0] for k, v in parse_qs(urlparse(page.url).query).items()}


@pytest.mark.browser
def test_the_page_draws_every_particle_and_contact(open_page):
    page = open_page()
    particles, contacts = expected_counts(Scene().values())
    assert len(page.evaluate(DATA, "particles")["x"]) == particles
    assert len(page.evaluate(DATA, "contacts")["x0"]) == contacts
    assert page.evaluate(f"() => {STATUS}.text[0]").endswith(" N")
    viewport = page.viewport_size
    sizes = page.evaluate(FIGURES)
    for name in ("force-map", "base-curve"):  # plots fill the page
        width, height = sizes[name]
        assert width > viewport["width"] / 5 and height > viewport["height"] / 4, name
    page.locator(".bk-tab", has_text="Fig. 7").first.click()  # Fig. 7 has a tab of its own
    # Its figure is built when the tab is first shown: wait for it, then for its size.
    page.wait_for_function(f"() => (({FIGURES})()['saturation-3d'] || [0, 0])[1] > "
                           f"{viewport['height'] / 4}")
    # The address bar holds the scene on screen.
    page.wait_for_function("() => window.location.search.includes('phi=15')")
    # The address bar holds the scene on screen, and every setting besides.
    assert scene_in_address_bar(page) == {**Scene().to_query(),
                                          **Scene.query_of(SessionSettings().values())}


@pytest.mark.browser
def test_a_preset_shows_its_figure_and_the_screenshot(open_page, tmp_path):
    page = open_page()
    before = redraws(page)
    page.locator(".preset-fig3c button").click()
    page.wait_for_function(REDRAWN, arg=before)
    page.locator(".notice-caption", has_text="Fig. 3c").wait_for()
    assert len(page.evaluate(DATA, "loads")["x"]) == 2  # the two central grains of m = 10
    page.mouse.move(5, 890)  # no tooltip on the picture
    page.wait_for_timeout(500)
    shot = tmp_path / "explorer.png"
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 10_000


@pytest.mark.browser
def test_the_phi_slider_redraws_the_base_pressure_curve_live(open_page):
    page = open_page()
    curve = network_curve(page)
    positions = page.evaluate(DATA, "contacts")["x0"]
    before = redraws(page)
    page.locator(".control-phi .noUi-handle").focus()
    page.keyboard.press("ArrowRight")
    page.wait_for_function(REDRAWN, arg=before)
    after = network_curve(page)
    assert len(after) == len(curve) and not np.allclose(after, curve)
    assert after[-1] < curve[-1]  # more wall friction, less load on the base
    assert page.evaluate(DATA, "contacts")["x0"] == positions  # only forces were sent
    page.wait_for_function("() => window.location.search.includes('phi=15.5')")
    # The same link opens the same picture.
    again = open_page("?" + urlparse(page.url).query)
    assert network_curve(again) == after


# The map's line widths as the browser computes them from the forces it holds, and the
# top of its colour scale.
WIDTHS = """(forces) => {
  const doc = Bokeh.documents[0];
  const widths = doc.get_model_by_name("force-widths");
  const held = doc.get_model_by_name("contacts").data.force;
  return {high: doc.get_model_by_name("force-scale").high,
          widths: Array.from(widths.v_compute(forces ?? held))};
}"""


@pytest.mark.browser
def test_the_browser_maps_the_forces_to_the_widths_and_scale_of_the_server(open_page):
    # Only the forces are sent; their colours and widths are made in the browser.
    from app.views.forcemap import TENSION_WIDTH, line_widths

    page = open_page()
    before = redraws(page)
    page.locator(".control-phi .noUi-handle").focus()
    page.keyboard.press("ArrowRight")  # a new f_max
    page.wait_for_function(REDRAWN, arg=before)
    forces = np.array(page.evaluate(DATA, "contacts")["force"])
    drawn = page.evaluate(WIDTHS, None)
    f_max = float(page.evaluate(f"() => {STATUS}.text[0]").split("f_max = ")[1].split()[0])
    assert drawn["high"] == pytest.approx(f_max, rel=1e-3)  # the status line's, 3 digits
    assert drawn["high"] == pytest.approx(float(np.abs(forces).max()), rel=1e-6)
    np.testing.assert_allclose(drawn["widths"], line_widths(forces / drawn["high"]),
                               rtol=1e-6)
    # Tension, none in this scene: at least mid-width, however weak.
    high = drawn["high"]
    edge = page.evaluate(WIDTHS, [-1e-6 * high, -high, 0.0, 0.5 * high, high])["widths"]
    np.testing.assert_allclose(edge, line_widths(np.array([-1e-6, -1.0, 0.0, 0.5, 1.0])),
                               rtol=1e-6)
    assert edge[0] == pytest.approx(TENSION_WIDTH)


# What the force map's tooltip says of the contact at an index: its row and place.
CONTACT_AT = """(index) => ["row", "contact"].map((part) =>
  Bokeh.documents[0].get_model_by_name("contact-at").format(index, part, {index}))"""


@pytest.mark.browser
def test_the_force_maps_tooltip_names_the_row_and_place_of_each_contact(open_page):
    page = open_page("?m=6&layers=30")
    per_row = 2 * 6  # contacts a row, in the order granpack gives the forces
    for index, row, place in ((0, 1, 1), (11, 1, 12), (12, 2, 1), (359, 30, 12)):
        assert page.evaluate(CONTACT_AT, index) == [str(row), str(place)]
    assert len(page.evaluate(DATA, "contacts")["force"]) == 30 * per_row
    before = redraws(page)
    page.locator(".control-m .noUi-handle").focus()
    page.keyboard.press("ArrowRight")  # 7 grains a layer: 14 contacts a row
    page.wait_for_function(REDRAWN, arg=before)
    assert page.evaluate(CONTACT_AT, 14) == ["2", "1"]
    assert page.evaluate(CONTACT_AT, 13) == ["1", "14"]


# What the base curve's tooltip says of a curve at a layer (index from the top: 0).
CURVE_AT = """([index, name]) => Bokeh.documents[0].get_model_by_name("curve-at")
  .format(index, name, {index})"""


@pytest.mark.browser
def test_the_base_curves_tooltip_reads_each_curve_at_the_hovered_layer(open_page):
    from app.views.basecurve import HOVERED

    page = open_page("?m=6&layers=30")
    curves = page.evaluate(DATA, "curves")
    for index in (0, 13, 29):
        for name, label in HOVERED.items():
            value = curves["ys"][curves["label"].index(label)][index]
            assert page.evaluate(CURVE_AT, [index, name]) == f"{round(value):,}"
    assert page.evaluate(CURVE_AT, [30, "janssen"]) == "–"  # past the column: no value
    # A real hover over the middle of the plot: the tooltip names the layer under the
    # cursor and each curve's value there.
    box = page.locator(".bk-Figure").nth(2).bounding_box()
    page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
    tip = page.locator(".bk-Tooltip .bk-tooltip-content").filter(has_text="Janssen").first
    expect(tip).to_be_visible()
    text = " ".join(tip.inner_text().split())
    layer = int(re.search(r"column height: (\d+) layers", text).group(1))
    assert 5 <= layer <= 25  # the middle of 30
    for label in HOVERED.values():
        value = curves["ys"][curves["label"].index(label)][layer - 1]
        assert f"{label}: {round(value):,} Pa" in text


@pytest.mark.browser
def test_a_refused_combination_names_the_limit_and_keeps_the_picture(open_page, tmp_path):
    page = open_page()
    forces = page.evaluate(DATA, "contacts")["force"]
    status = page.evaluate(f"() => {STATUS}.text[0]")
    box = page.locator(".control-eps input")
    box.fill("40")
    box.press("Enter")
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("Refused eps = 40", use_inner_text=True)
    text = notice.inner_text()
    assert text.startswith("Refused eps = 40")
    assert "theta + eps must stay below 90 degrees" in text
    assert "The picture still shows eps = 15" in text
    # The control shows what the picture was drawn with.
    expect(page.locator(".control-eps input")).to_have_value("15")
    assert page.evaluate(DATA, "contacts")["force"] == forces
    assert page.evaluate(f"() => {STATUS}.text[0]") == status
    page.mouse.move(5, 890)
    shot = tmp_path / "explorer-refused.png"
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 10_000


@pytest.mark.browser
def test_a_fraction_typed_for_a_whole_number_is_refused_in_the_parameters_words(open_page):
    page = open_page()
    box = page.locator(".control-m input")
    box.fill("2.5")
    box.press("Enter")
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("m must be a whole number in [1, 1000]; got 2.5",
                                   use_inner_text=True)
    expect(page.locator(".control-m input")).to_have_value("10")
    box.fill("12")  # a whole number is taken as before
    box.press("Enter")
    expect(page.locator(".notice-refused")).to_have_count(0)
    expect(page.locator(".control-m input")).to_have_value("12")


@pytest.mark.browser
def test_a_fraction_typed_for_the_seed_is_refused_and_a_whole_one_redraws(open_page):
    """The seed's box is a number box of its own (not a slider's), folded away."""
    page = open_page("?spread=0.05&seed=5")
    page.locator(".more-controls .card-header").first.click()
    box = page.locator(".control-seed input").first
    box.wait_for(state="visible")
    forces = page.evaluate(DATA, "contacts")["force"]
    box.fill("7.5")
    box.press("Enter")
    notice = page.locator(".notice-refused")
    expect(notice).to_contain_text("seed must be a whole number", use_inner_text=True)
    expect(notice).to_contain_text("got 7.5", use_inner_text=True)
    expect(box).to_have_value("5")
    assert page.evaluate(DATA, "contacts")["force"] == forces  # the picture kept
    before = page.evaluate(f"() => {STATUS}.redraw[0]")
    box.fill("8")
    box.press("Enter")
    page.wait_for_function(REDRAWN, arg=before)
    expect(page.locator(".notice-refused")).to_have_count(0)
    expect(box).to_have_value("8")
    assert page.evaluate(DATA, "contacts")["force"] != forces  # another packing


@pytest.mark.browser
def test_a_link_out_of_range_opens_the_nearest_valid_scene_with_a_message(open_page):
    page = open_page("?eps=40&m=0&layers=30")
    notice = page.locator(".notice-refused")
    # The sidebar may be laid out a moment after the first picture: wait for the note.
    expect(notice).to_contain_text("m lies outside", use_inner_text=True)
    text = notice.inner_text()
    assert "m lies outside [1, 1000]; took 1" in text  # a link's own text is never shown
    assert "theta + eps must stay below 90 degrees" in text
    page.wait_for_function("() => window.location.search.includes('m=1&')")
    drawn = scene_in_address_bar(page)
    eps = float(drawn["eps"])
    values = {**Scene().values(), "m": 1, "layers": 30, "eps": eps}
    column = granpack.Column2D(1, 30, values["phi"], 40.0 - 30.0, spread=values["spread"],
                               seed=values["seed"])
    limit = 90.0 - math.degrees(float(column.theta.max()))  # the model's, for this packing
    assert limit - Scene.param.eps.step <= eps < limit
    particles, contacts = expected_counts(values)
    assert len(page.evaluate(DATA, "particles")["x"]) == particles
    assert len(page.evaluate(DATA, "contacts")["x0"]) == contacts
