"""A page a class and an engineer can use: links that always open a picture, plots that
say what they show, the numbers to take away; without a browser."""

from __future__ import annotations

import csv
import html
import io
import itertools
from urllib.parse import parse_qs

import numpy as np
import panel as pn
import pytest
from bokeh.models import HoverTool

import granpack
from app import about
from app.controls import CONTROLS
from app.explorer import Explorer
from app.page import build_page
from app.scene import EPS_SLIDER_END, PHI_SLIDER_END, R_RATIO_SLIDER_START, Scene
from app.solve import Solver, refusal
from app.views import basecurve
from app.views.basecurve import HYDROSTATIC, NETWORK, SATURATION
from granpack.meanfield2d import meanfield_curve, meanfield_saturation


@pytest.mark.parametrize("query", [{"eps": "30", "layers": "20000"},
                                   {"eps": "80", "m": "abc", "layers": "5000000"}])
def test_a_link_the_model_cannot_solve_still_opens_a_picture_with_a_note(query):
    page = build_page(query)
    explorer = page.explorer
    assert explorer.solution is not None and explorer.solution.contacts.forces.size
    assert explorer.message.startswith("The link was adjusted") or "could not draw" in \
        explorer.message
    assert explorer.message  # a note says what was changed


def test_every_setting_is_in_the_link_and_a_link_sets_them_back():
    explorer = build_page({"ensemble": "true", "packings": "40", "phi": "20"}).explorer
    assert explorer.settings.ensemble and explorer.settings.packings == 40
    query = {k: v[0] for k, v in parse_qs(explorer.solution.query).items()}
    assert set(query) >= set(Scene.names()) | set(explorer.settings.names())
    assert query["ensemble"] == "True" and query["packings"] == "40"
    again = build_page(query).explorer
    assert again.settings.values() == explorer.settings.values()
    assert again.good == explorer.good
    bad = build_page({"packings": "-3"}).explorer
    assert bad.settings.packings == 200 and "packings" in bad.message


@pytest.mark.parametrize("spread", [0.0, 0.05, 0.2])
def test_the_saturation_line_is_where_the_mean_field_curve_ends(spread):
    column = granpack.Column2D(10, 3000, 15.0, 15.0, spread=spread, seed=1)
    end = meanfield_curve(column, 0.0)[-1]
    # Each layer's own angles make the curve wander about the limit of the mean angles:
    # by 0.3 % at spread 0.05 and 1.4 % at 0.2 (the issue saw 4.4 % and 18 %).
    assert meanfield_saturation(column) == pytest.approx(end, rel=0.02)


def test_the_ensemble_keeps_the_curves_in_view_and_says_how_wide_its_band_is():
    e = Explorer()
    assert e.request("spread", 0.2)
    curve = e.views.basecurve
    top = curve.y.range.end
    assert e.request("ensemble", True)
    # Every curve of the model in view; the no-friction line grows without bound and
    # sets no axis (it runs off the top of a deep column).
    model = [p for p, label in zip(curve.curves.data["ys"], curve.curves.data["label"],
                                   strict=True)
             if p is not None and len(p) and label != HYDROSTATIC]
    assert curve.y.range.end >= max(max(np.max(p) for p in model), 0) * 0.99
    assert curve.y.range.end == top  # the band lies inside the curves' axis
    band = [t for t in curve.texts.data["text"] if t.startswith("5-95 % band")]
    assert len(band) == 1 and "% of the mean" in band[0]


def test_the_fig7_note_is_html_beside_the_plot_and_says_why_there_are_no_lines():
    e = Explorer()
    pane = e.views.saturation._legend_pane
    assert "saturation-note" in pane.object and "B = " in pane.object
    assert e.request("phi", 0.0)
    assert "no saturation without wall friction" in pane.object
    assert "#fff3cd" in pane.object  # amber: the empty plot is explained
    assert not e.views.saturation.model.data["xs"]


def test_the_compared_curves_and_this_scene_are_labelled_apart():
    e = Explorer()
    for preset in ("fig4", "fig5"):
        e.apply_preset(preset)
        texts = e.views.basecurve.texts.data
        labels = [(y, t) for y, t in zip(texts["y"], texts["text"], strict=True)
                  if not t.startswith("saturation")]
        assert "this scene" in [t for _, t in labels]
        ys = sorted(y for y, _ in labels)
        span = e.views.basecurve.y.range.end
        assert all(b - a >= 0.06 * span for a, b in itertools.pairwise(ys))


def test_the_tooltips_read_each_curves_value_and_the_fig7_lines():
    e = Explorer()
    curve = e.views.basecurve
    hover = [t for t in curve.figure.tools if isinstance(t, HoverTool) and t.mode == "vline"]
    assert len(hover) == 1
    fields = " ".join(v for _, v in hover[0].tooltips)
    for column in ("@network", "@depth", "@x"):
        assert column in fields
    # The other curves are read from the curves' own source, by their labels.
    at = hover[0].formatters["$index"]
    for name, label in at.args["names"].items():
        assert f"$index{{{name}}}" in fields and label in curve.curves.data["label"]
    table = curve.table.data
    assert set(table) == {"x", "depth", "network"}  # no curve sent twice
    np.testing.assert_allclose(table["network"], curve.line(NETWORK), rtol=1e-6)
    assert len(table["depth"]) == e.scene.layers
    fig7 = [t for t in e.views.saturation.figure.tools if isinstance(t, HoverTool)]
    names = {r.data_source.name for t in fig7 for r in t.renderers}
    assert {"model-lines", "experiment-fits"} <= names


def test_without_friction_the_base_carries_all_the_weight():
    e = Explorer()
    curve = e.views.basecurve
    assert HYDROSTATIC in curve.curves.data["label"]
    assert e.request("phi", 0.0)
    np.testing.assert_allclose(curve.line(HYDROSTATIC), curve.line(NETWORK), rtol=1e-5)


def test_the_sliders_offer_only_what_the_model_accepts():
    for spread in (0.0, 0.2, 0.4):
        for seed in (1, 2, 3):
            values = {**Scene().values(), "spread": spread, "seed": seed}
            assert refusal({**values, "eps": EPS_SLIDER_END}) is None
            assert refusal({**values, "phi": PHI_SLIDER_END}) is None
            assert refusal({**values, "r_ratio": R_RATIO_SLIDER_START}) is None
    assert Scene.param.eps.softbounds[1] == EPS_SLIDER_END
    e = Explorer()
    assert e.solution.limits["eps_max"] > EPS_SLIDER_END


def test_refusals_explain_the_models_words():
    text = about.gloss("Refused eps = 40: theta + eps must stay below 90 degrees.")
    assert "θ, the angle at which the grains stack" in text and "ε" in text
    page = build_page({"r_ratio": "1.5"})
    assert "delta" in page.explorer.message
    notices = [p.object for p in page.select(pn.pane.HTML) if "notice-refused" in str(p.object)]
    assert len(notices) == 1 and "container's radius" in html.unescape(notices[0])


def test_compare_other_loads_without_a_load_says_what_to_do():
    e = Explorer()
    assert e.request("compare", "loads")
    assert any("other loads: first put a\nuniform or point load on top" in t
               for t in e.views.basecurve.texts.data["text"])


@pytest.mark.parametrize("query", [
    {"phi": 0.0, "compare": "loads"},  # a straight line through the bottom right corner
    {"phi": 0.0, "load": "uniform", "magnitude": 20000.0},  # lifted off naught
    {"phi": 0.0, "layers": 200},  # the curve ends close under the top edge
    {"m": 5, "layers": 5000, "compare": "loads"},  # levelled off at once
])
def test_a_note_on_the_base_curve_lies_clear_of_every_curve_on_a_phones_plot(query):
    """Every curve sampled at each layer, none of its points falls in the note's box as
    a phone's plot draws it, from its corner to its widest line and last line."""
    e = Explorer()
    for name, value in query.items():
        assert e.request(name, value)
    view = e.views.basecurve
    texts = view.texts.data
    notes = [k for k, t in enumerate(texts["text"]) if "\n" in t]
    assert len(notes) == 1, texts["text"]
    k = notes[0]
    lines = texts["text"][k].split("\n")
    frame_w, frame_h = basecurve.SMALLEST_FRAME_PX
    width = basecurve.NOTE_CHAR_PX * max(map(len, lines)) / frame_w
    height = basecurve.NOTE_LINE_PX * len(lines) / frame_h
    x_end = view.x.range.end
    lo, hi = view.y.range.start, view.y.range.end
    top = texts["baseline"][k] == "top"
    assert texts["align"][k] == ("left" if top else "right")
    x0, x1 = (0.0, width) if top else (1.0 - width, 1.0)
    y0, y1 = (1.0 - height, 1.0) if top else (0.0, height)
    for xs, ys in zip(view.curves.data["xs"], view.curves.data["ys"], strict=True):
        dense = np.linspace(xs[0], xs[-1], 4 * max(len(xs), 100))
        x = dense / x_end
        y = (np.interp(dense, xs, ys) - lo) / (hi - lo)
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        assert not inside.any(), (query, texts["text"][k])


def test_the_axes_do_not_depend_on_what_was_shown_before():
    e = Explorer()
    e.apply_preset("fig5")
    e.apply_preset("fig7")
    fresh = Explorer()
    fresh.apply_preset("fig7")
    for view in ("basecurve", "saturation"):
        a, b = getattr(e.views, view), getattr(fresh.views, view)
        assert (a.y.range.start, a.y.range.end) == (b.y.range.start, b.y.range.end), view


def test_the_csv_of_each_plot_holds_what_it_draws():
    e = Explorer()
    rows = [r for r in csv.reader(io.StringIO(e.views.basecurve.csv())) if r[0][:1] != "#"]
    header, body = rows[0], rows[1:]
    network = np.array([float(r[header.index("network_Pa")]) for r in body])
    np.testing.assert_allclose(network, e.solution.curves.network, rtol=1e-12)
    assert "saturation_Pa" in header and "depth_m" in header and "no_friction_Pa" in header
    forces = [r for r in csv.reader(io.StringIO(e.views.forcemap.csv())) if r[0][:1] != "#"]
    assert len(forces) - 1 == e.solution.contacts.forces.size
    fig7 = e.views.saturation.csv()
    assert "model eq. 19" in fig7 and "measured" in fig7 and "fit" in fig7


def test_every_control_has_help_and_every_view_an_about_text():
    assert set(CONTROLS) - set(about.HELP) <= {"dem", "protocol", "fit_eps"}
    for view in ("forcemap", "basecurve", "saturation"):
        text = about.text(view)
        assert len(text) > 300
        assert "$" in text or view == "forcemap"
    words = about.text("forcemap") + about.text("basecurve") + about.text("saturation")
    for must in ("force chain", "walls carry", "line chart", "Which to believe",
                 "internal friction"):
        assert must in words


def test_every_formula_of_the_about_texts_is_written_as_mathml():
    for view in ("basecurve", "saturation", "silo"):
        source = about.text(view)
        shown = about.typeset(source)
        assert "$" not in shown  # nothing left for a script to typeset
        formulas = source.count("$") - source.count("$$")  # each $$ pair counts 2 of 4
        assert shown.count("<math") == formulas // 2 > 0
    saturation = about.typeset(about.text("saturation"))
    assert '<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">' in saturation
    assert "<msub><mi>r</mi><mi>a</mi></msub>" in saturation  # r_a, in P_n = AR + Br_a


def test_grain_size_and_density_scale_the_pressures():
    solver = Solver()
    base = solver.solve(Scene().values()).curves.network[-1]
    heavy = solver.solve({**Scene().values(), "density": 5000.0}).curves.network[-1]
    assert heavy == pytest.approx(2 * base, rel=1e-9)
    column = granpack.Column2D(10, Scene().layers, 15.0, 15.0, spread=0.05, seed=1, r_m=5e-3)
    small = solver.solve({**Scene().values(), "grain_mm": 10.0})
    np.testing.assert_allclose(small.curves.network,
                               granpack.solve_network(column, "none", 0.0).base_pressure)
    assert SATURATION in Explorer().views.basecurve.curves.data["label"]


def test_the_silo_is_computed_only_while_shown_and_matches_en_1991_4_by_hand():
    from app.scene import SOLIDS
    from granpack.silo import bulk_solids

    assert SOLIDS == tuple(bulk_solids())
    e = Explorer()
    assert e.solution.silo is None  # not shown: not computed
    e.show_silo(True)
    silo = e.solution.silo
    # Wheat in a 4 m silo with a D2 wall, 20 m deep: gamma 9 kN/m^3, mu 0.38, K_m 0.54.
    gamma, D, mu, K, z = 9000.0, 4.0, 0.38, 0.54, 20.0
    by_hand = gamma * D / (4 * mu * K) * (1 - np.exp(-4 * mu * K * z / D))
    assert by_hand == pytest.approx(43.1e3, abs=50)
    at = np.interp(z, silo.depth, silo.janssen_en)
    assert at == pytest.approx(by_hand, rel=1e-3)
    assert e.views.silo.source.data["en"][-1] == pytest.approx(silo.janssen_en[-1] * 1e-3,
                                                                rel=1e-6)
    # Beside them the floor with no wall friction: all 20 m of wheat, the lesson's 180 kPa.
    assert e.views.silo.source.data["none"][-1] == pytest.approx(gamma * z * 1e-3, rel=3e-3)
    assert "no_wall_friction_Pa" in e.views.silo.csv().splitlines()[-len(silo.depth) - 1]
    said = e.views.status.sentence_of("silo").text  # what a screen reader hears
    assert f"{silo.janssen_en[-1] / 1e3:.3g} kPa by EN 1991-4" in said
    assert f"{silo.frictionless[-1] / 1e3:.3g} kPa with no wall friction" in said
    assert e.request("wall", "D3") and e.solution.silo.inputs["mu_w"] == 0.57
    e.show_silo(False)
    assert e.solution.silo is None
    assert e.request("silo_D", 8.0) and e.solution.silo is None  # hidden: nothing computed
    assert "depth_m" in e.views.silo.csv()


# -- one picture, one meaning: the model's map and the DEM's ------------------------------

class HeldRunner:
    """A DEM runner that holds each request until the test delivers it."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def start(self, values, protocol, on_progress, on_result, on_error) -> int:
        self.calls.append((values, protocol, on_progress, on_result, on_error))
        return len(self.calls)

    def cancel(self) -> int:
        return len(self.calls)


def shipped_run_of(values):
    from app import grains

    return grains.shipped_runs()[grains.dem_key(values, "mobilised")]


#: The paper's example column (Fig. 3a), 630 discs: its DEM run ships with granpack. The
#: default scene is deeper, to show the saturation, and past the DEM's disc cap.
SHIPPED_LAYERS = 60


def explorer_with_shipped_dem() -> Explorer:
    e = Explorer()
    assert e.request("layers", SHIPPED_LAYERS)
    return e


def test_the_models_colour_scale_and_status_never_follow_the_dem():
    e = explorer_with_shipped_dem()
    fmap = e.views.forcemap
    model = fmap.contacts.data["force"].copy()
    f_max = e.solution.contacts.f_max
    assert f_max == pytest.approx(float(np.abs(e.solution.contacts.forces).max()))
    assert fmap.mapper.high == f_max  # the top of the map's colour scale
    assert f"f_max = {f_max:.3g} N" in e.status
    assert e.request("dem", True) and e.solution.dem is not None
    dem_max = e.solution.dem.contacts.f_max
    assert dem_max > 2 * f_max  # a scale shared with the DEM would pale the model's map
    np.testing.assert_array_equal(fmap.contacts.data["force"], model)
    assert fmap.mapper.high == f_max
    assert e.solution.contacts.f_max == f_max
    assert f"f_max = {f_max:.3g} N" in e.status and f"{dem_max:.3g}" not in e.status
    # The DEM's map spans its own largest force, and says so in words.
    dem_force = np.asarray(e.views.dem.contacts.data["force"])
    assert e.views.dem.map.scale.high == pytest.approx(dem_max, rel=1e-6)
    assert dem_force.max() == pytest.approx(dem_max, rel=1e-6) and dem_force.min() >= 0.0
    said = html.unescape(e.views.dem.summary.object)
    assert f"f_max = {dem_max:.3g} N" in said and "scale of its own" in said
    assert "f / f_max" in e.views.forcemap.legend_pane.object


def test_a_running_dem_says_in_its_tab_which_fill_it_pours():
    from app import grains

    e = explorer_with_shipped_dem()
    e.dem_runner = held = HeldRunner()
    e.scene.param.update(seed=7)  # a column whose run is not shipped
    assert e.request("dem", True)
    fills = grains.dem_fills(e.good)
    assert len(fills) == 8 and fills[-1] == e.good["layers"]
    view = e.views.dem
    said = html.unescape(view.summary.object)
    assert view.progress.visible and view.progress.value == 0
    assert f"Pouring fill 1 of 8 (the column up to {fills[0]} layers)" in said
    assert "Switch on" not in said
    _, _, on_progress, on_result, _ = held.calls[-1]
    on_progress(2 / 8)
    said = html.unescape(view.summary.object)
    assert f"Pouring fill 3 of 8 (the column up to {fills[2]} layers)" in said
    assert "sliding the walls" in said and view.progress.value == 25
    assert e.dem_running and e.solution.dem is None
    # A fit asked for meanwhile says the run is on its way, not to start one.
    assert not e.fit_dem() and "still being poured" in e.message
    run = shipped_run_of({**e.good, "seed": 1})
    on_result(run)
    assert e.solution.dem is not None and e.solution.dem_status is None
    assert not view.progress.visible and "times the DEM's" in html.unescape(view.summary.object)
    assert e.fit_dem() and e.solution.fit is not None


def test_the_dems_default_fills_are_those_of_its_runs():
    from app import grains
    from app.solve import column_of
    from granpack.dem import DemRun

    runs = [run for run in grains.shipped_runs().values() if isinstance(run, DemRun)]
    assert runs
    for run in runs:
        values = {**Scene().values(), "m": run.column.m, "layers": run.column.layers}
        assert column_of(values).layers == run.column.layers
        assert grains.dem_fills(values) == tuple(int(f) for f in run.fills)


def test_a_dem_the_room_does_not_run_says_why_in_its_tab():
    e = Explorer()
    e.dem_runner = HeldRunner()
    e.scene.param.update(layers=300, m=20)
    assert e.request("dem", True)
    said = html.unescape(e.views.dem.summary.object)
    assert "this column is not run" in said and "at most 1,000 discs" in said
    assert not e.views.dem.progress.visible and "Switch on" not in said


def test_unsettled_fills_are_said_in_plain_words_and_drawn_hollow():
    import dataclasses

    from app import grains

    e = explorer_with_shipped_dem()
    run = shipped_run_of(e.good)
    settled = np.ones(run.fills.size, bool)
    settled[[2, 5]] = False
    dem = grains.dem_curve(dataclasses.replace(run, settled=settled), e.solution)
    assert "In 2 of the 8 fills, the grains had not quite come to rest" in dem.summary
    assert "drawn hollow" in dem.summary and "did not settle" not in dem.summary
    e.views.overlay.update(dataclasses.replace(e.solution, dem=dem))
    points = e.views.overlay.points.data
    hollow = [i for i, fill in enumerate(points["fill"]) if fill == "white"]
    assert hollow == [2, 5]
    assert all("not quite at rest" in points["label"][i] for i in hollow)
    assert "not quite" not in points["label"][0]
    words = grains.unsettled_words(8, 8, "poured")
    assert words.startswith("In all the fills") and "walls" not in words


@pytest.mark.parametrize("key", ["fig4", "fig5"])
def test_a_figure_button_switches_off_a_dem_that_cannot_run_its_column(key):
    e = Explorer()
    e.dem_runner = HeldRunner()
    e.settings.dem = True
    e.apply_preset(key)
    assert not e.settings.dem and e.solution.dem is None
    assert e.caption.startswith(e.presets[key]["label"])
    assert "Real grains (DEM) switched off" in e.caption and "1,000 discs" in e.caption
    assert "refused" not in e.message
    # A figure the DEM can run keeps it on.
    e.settings.dem = True
    e.apply_preset("fig3a")
    assert e.settings.dem and "switched off" not in e.caption


def test_the_silo_leads_with_the_floor_pressure_by_en_1991_4():
    e = Explorer()
    e.show_silo(True)
    silo = e.solution.silo
    view = e.views.silo
    number, said = view.headline_of(silo)
    # Wheat, 4 m, 20 m, D2: 43.1 kPa by Janssen with the standard's K_m, as by hand.
    assert number == "43.1 kPa" == f"{silo.janssen_en[-1] * 1e-3:,.1f} kPa"
    shown = html.unescape(view.headline.object)
    big = shown.split('class="silo-floor"')[1].split("</span>")[0]
    assert big.endswith(">43.1 kPa") and "font-size:34px" in big
    assert "EN 1991-4" in said and "K_m = 0.54" in said
    assert f"gives {silo.janssen_jaky[-1] * 1e-3:,.1f} kPa" in said  # Jaky's K, compared
    assert f"gives {silo.model[-1] * 1e-3:,.1f} kPa" in said  # the model, compared
    # The bulk density as a number (not the control's 0), and the model's grains said.
    assert "bulk density 917 kg/m³ (wheat's own)" in said
    assert "the sidebar's grains, 15 mm across with ε = 15°" in said
    # Short enough that the plot under it starts on a projector's first screen.
    assert len(said.split()) <= 60
    assert e.request("silo_rho", 800.0)
    assert "bulk density 800 kg/m³ (as set)" in html.unescape(view.headline.object)
    assert e.request("solid", "sand") and e.request("silo_rho", 0.0)
    assert f"{16e3 / 9.81:,.0f} kg/m³ (sand's own" in html.unescape(view.headline.object)
    assert e.request("grain_mm", 5.0)
    assert "5 mm across" in html.unescape(view.headline.object)


def test_a_note_has_its_corner_before_any_plot_range_is_set():
    """No range yet (start == end) or no width: the note goes to its usual corner, with
    no division by a range of zero."""
    curve = [(np.array([1.0, 2.0]), np.array([0.0, 0.0]))]
    lines = basecurve.NO_SATURATION_NOTE
    assert basecurve.note_corner(curve, 2.0, (0.0, 0.0), lines) == "bottom"
    assert basecurve.note_corner(curve, 0.0, (0.0, 1.0), lines) == "bottom"


@pytest.mark.parametrize("query", [
    {},  # the default scene: under the line, the curves still rising
    {"m": 5, "layers": 5000},  # levelled off at the line, the mean field just over it
    {"phi": 30.0, "layers": 3000},
    {"load": "uniform", "magnitude": 300.0},  # coming down onto the line from above
])
def test_the_saturation_label_lies_clear_of_every_curve_on_a_phones_plot(query):
    """The label "saturation ... Pa" at the plot's right end: no curve but its own line
    runs through its box as a phone's plot draws it (in a deep, narrow column the mean
    field ran through it)."""
    e = Explorer()
    for name, value in query.items():
        assert e.request(name, value)
    view = e.views.basecurve
    texts = view.texts.data
    k = next(i for i, t in enumerate(texts["text"]) if t.startswith("saturation "))
    frame_w, frame_h = basecurve.SMALLEST_FRAME_PX
    width = basecurve.NOTE_CHAR_PX * len(texts["text"][k]) / frame_w
    height = basecurve.NOTE_LINE_PX / frame_h
    x_end = view.x.range.end
    lo, hi = view.y.range.start, view.y.range.end
    at = (texts["y"][k] - lo) / (hi - lo)
    y0, y1 = (at, at + height) if texts["baseline"][k] == "bottom" else (at - height, at)
    assert 0.0 <= y0 and y1 <= 1.0  # on the plot
    x0 = texts["x"][k] / x_end - width
    for label, xs, ys in zip(view.curves.data["label"], view.curves.data["xs"],
                             view.curves.data["ys"], strict=True):
        if label == SATURATION:
            continue
        dense = np.linspace(xs[0], xs[-1], 4 * max(len(xs), 100))
        x = dense / x_end
        y = (np.interp(dense, xs, ys) - lo) / (hi - lo)
        assert not ((x >= x0) & (y >= y0) & (y <= y1)).any(), (query, label)


def test_a_label_crossed_only_by_a_steep_line_keeps_its_place_on_its_line():
    """A line that runs through the label's box between two of the samples the label
    reads leaves no curve near the line to go over or under: the label stays on it."""
    steep = (np.array([0.0, 99.5, 100.5, 101.0]), np.array([0.0, 0.0, 2e5, 2e5]))
    at, side = basecurve.label_place([steep], 101.0, (0.0, 1e5), 5e4, "saturation 50 Pa")
    assert (at, side) == (5e4, "bottom")
