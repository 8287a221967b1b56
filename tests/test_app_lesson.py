"""The lesson format, its checks, a lesson's links, and the physics of every sentence.

Each number a sentence of ``app/lessons/silo-effect.yml`` quotes is computed here from
granpack, through the explorer's own solve, for the step's scene: a lesson that says
"55 kPa" shows 55 kPa.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from urllib.parse import parse_qs

import numpy as np
import pytest
import yaml

from app import grains
from app.a11y import DIMMED_CLASS
from app.lesson import (
    LESSONS_DIR,
    LessonError,
    lesson_names,
    lesson_titles,
    load_lesson,
    parse_lesson,
    tab_views,
)
from app.lessonbar import SHOWN
from app.links import lesson_link
from app.scene import Scene, SessionSettings
from app.solve import Solver, refusal, silo_of
from granpack.constants import STANDARD_GRAVITY

LESSON = load_lesson("silo-effect")
STEPS = {step.title: step for step in LESSON.steps}


def solved(title: str):
    step = STEPS[title]
    return step, Solver().solve(step.scene)


def quoted(text: str) -> list[float]:
    """The numbers a sentence quotes, in order."""
    return [float(x) for x in re.findall(r"\d+(?:\.\d+)?", text)]


def kpa(pa: float) -> float:
    return round(pa / 1e3)


# -- the format and its checks -------------------------------------------------------------

def test_the_shipped_lesson_has_the_steps_a_class_needs():
    assert "silo-effect" in lesson_names()
    assert len(LESSON.steps) >= 6
    views = [step.view for step in LESSON.steps]
    assert {"basecurve", "dem", "silo"} <= set(views)
    for step in LESSON.steps:
        assert 2 <= len(step.choices) <= 3 and step.answer in step.choices
        assert refusal(step.scene) is None  # every scene opens
        assert set(step.scene) == set(Scene.names())
        assert set(step.settings) == set(SessionSettings.names())
    dem = STEPS["Real grains"]
    # The DEM step's run ships with granpack: it appears at once.
    assert dem.settings["dem"] and grains.dem_key(dem.scene, dem.settings["protocol"]) in \
        grains.shipped_runs()


def test_a_step_is_the_presets_scene_over_the_defaults():
    step = STEPS["Water in a tube"]
    assert step.scene["phi"] == 0.0 and step.scene["layers"] == 200
    assert step.scene["grain_mm"] == Scene().grain_mm  # not given: the default


GOOD_STEP = {"title": "A step", "view": "basecurve", "scene": {"phi": 10.0},
             "text": "Some words.", "question": "What next?", "choices": ["this", "that"],
             "answer": "this", "reveal": "This."}


def lesson_of(**changes) -> dict:
    return {"title": "T", "steps": [dict(GOOD_STEP), {**GOOD_STEP, **changes}]}


@pytest.mark.parametrize(("changes", "words"), [
    ({"view": "nowhere"}, "step 2 (A step), field view: one of basecurve"),
    ({"scene": {"phi": 95.0}}, "step 2 (A step), field scene: phi must lie in [0, 90)"),
    ({"scene": {"phi": 80.0, "eps": 0.0}},
     "step 2 (A step), field scene: the model refuses it"),
    ({"scene": {"wind": 3}}, "field scene: no parameter 'wind'"),
    ({"scene": {"solid": "gravel"}}, "field scene: solid must be one of"),
    ({"answer": "the other"}, "field answer: one of the choices"),
    ({"choices": ["only"]}, "field choices: a list of 2 or 3"),
    ({"choices": ["a", "a"], "answer": "a"}, "field choices: two answers are the same"),
    ({"text": "word " * 31}, "field text: at most 30 words; this has 31"),
    ({"question": ""}, "field question: text is needed"),
    ({"hint": "x"}, "step 2 (A step), field hint: not a field of a step"),
])
def test_a_bad_step_is_refused_naming_the_file_the_step_and_the_field(changes, words):
    with pytest.raises(LessonError) as caught:
        parse_lesson(lesson_of(**changes), "mine", "mine.yml")
    assert str(caught.value).startswith("mine.yml, step 2")
    assert words in str(caught.value)


def test_a_bad_lesson_is_refused_naming_the_file(tmp_path: Path):
    with pytest.raises(LessonError, match=r"^mine.yml, field steps: a list of at least 2"):
        parse_lesson({"title": "T", "steps": [GOOD_STEP]}, "mine", "mine.yml")
    with pytest.raises(LessonError, match=r"^mine.yml, field title"):
        parse_lesson({"steps": [GOOD_STEP, GOOD_STEP]}, "mine", "mine.yml")
    (tmp_path / "broken.yml").write_text("title: [unclosed\n", encoding="utf-8")
    with pytest.raises(LessonError, match=r"^broken.yml: not YAML"):
        load_lesson("broken", tmp_path)
    with pytest.raises(LessonError, match=r"no lesson '\.\./secret'"):
        load_lesson("../secret", tmp_path)  # a name that is no file of the folder


def test_a_teachers_file_in_a_folder_loads(tmp_path: Path):
    (tmp_path / "mine.yml").write_text(yaml.safe_dump(lesson_of()), encoding="utf-8")
    assert lesson_names(tmp_path) == ("mine",)
    lesson = load_lesson("mine", tmp_path)
    assert lesson.key == "mine" and len(lesson.steps) == 2
    assert lesson.steps[1].scene["phi"] == 10.0 and lesson.steps[1].view in tab_views()


def test_every_shipped_lesson_loads():
    for name in lesson_names():
        assert load_lesson(name).steps
    assert all(p.suffix == ".yml" for p in LESSONS_DIR.iterdir())


# -- links ---------------------------------------------------------------------------------

def test_a_lessons_link_opens_its_step_with_the_links_own_values_over_it():
    link = lesson_link({"lesson": "silo-effect", "step": "3"})
    assert link.lesson == LESSON and link.step == 2 and link.note == ""
    assert link.query == LESSON.steps[2].query()
    moved = lesson_link({"lesson": "silo-effect", "step": "1", "layers": "150"})
    assert moved.query["layers"] == "150" and moved.query["phi"] == "0"


@pytest.mark.parametrize(("query", "step", "note"), [
    ({"lesson": "silo-effect", "step": "99"}, 6, "step lies outside [1, 7]; took 7"),
    ({"lesson": "silo-effect", "step": "0"}, 0, "step lies outside [1, 7]; took 1"),
    ({"lesson": "silo-effect", "step": "three"}, 0, "step is not a whole number in [1, 7]"),
    ({"lesson": "silo-effect"}, 0, ""),
])
def test_a_step_out_of_range_opens_the_nearest(query, step, note):
    link = lesson_link(query)
    assert link.step == step and note in link.note
    assert "three" not in link.note  # a link's own text is never shown


def test_an_unknown_lesson_opens_the_explorer_and_says_so():
    link = lesson_link({"lesson": "<b>evil</b>", "presenter": "1"})
    assert link.lesson is None and link.presenter
    assert "evil" not in link.note and "not one of silo-effect" in link.note
    assert not lesson_link({}).presenter
    assert "presenter is not 1 or 0" in lesson_link({"presenter": "maybe"}).note



def test_a_lessons_title_is_read_again_once_its_file_changed(tmp_path: Path):
    shipped = (LESSONS_DIR / "silo-effect.yml").read_text(encoding="utf-8")
    path = tmp_path / "mine.yml"
    path.write_text(shipped, encoding="utf-8")
    assert lesson_titles(tmp_path) == {"mine": LESSON.title}
    path.write_text(shipped.replace("title: The silo effect", "title: Friction at the walls"),
                    encoding="utf-8")
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))
    assert lesson_titles(tmp_path) == {"mine": "Friction at the walls"}


def test_a_refused_lesson_is_left_out_of_the_header_and_its_link_says_why(tmp_path: Path):
    """A teacher's file with a mistake never takes the explorer down: the header leaves
    it out, and its own link opens the explorer with what is wrong in it."""
    shipped = (LESSONS_DIR / "silo-effect.yml").read_text(encoding="utf-8")
    (tmp_path / "good.yml").write_text(shipped, encoding="utf-8")
    (tmp_path / "mine.yml").write_text(shipped.replace("view: basecurve", "view: nowhere", 1),
                                       encoding="utf-8")
    assert lesson_titles(tmp_path) == {"good": LESSON.title}
    link = lesson_link({"lesson": "mine", "step": "2"}, tmp_path)
    assert link.lesson is None and link.step == 0
    assert "the lesson was refused (mine.yml, step 1 (Water in a tube), field view" in link.note
    assert "this is the explorer without a lesson" in link.note
    assert lesson_link({"lesson": "good"}, tmp_path).lesson.title == LESSON.title


def address(page) -> dict[str, str]:
    """The page's address bar query, as the explorer writes it."""
    return {k: v[0] for k, v in parse_qs(page.explorer.query()).items()}


def press(page, label: str) -> None:
    """Click the header's button of ``label``."""
    button = next(item for item in page[0] if getattr(item, "label", None) == label)
    button.clicks += 1


def test_the_header_opens_the_lesson_on_the_page_and_leaves_it_at_the_scene_on_screen():
    """No new page, so no new session: the door puts the bar on top of the pictures at
    the first step's scene, and takes it away again, leaving the scene as it is and the
    pictures as they were; the address follows, presenter mode kept."""
    from app.page import make_page

    page = make_page({}, lazy=True)
    place, explorer = page.lessons, page.explorer
    main, pictures = place.main, place.pictures
    styles, classes = dict(pictures.styles), list(pictures.css_classes)
    assert place.bar is None and [d.label for d in place.doors.values()] == ["Lesson"]
    press(page, "Presenter mode")
    press(page, "Lesson")
    bar = place.bar
    assert bar is not None and bar.index == 0 and main[0] is bar.panel
    assert explorer.scene.values() == LESSON.steps[0].scene
    assert explorer.settings.values() == LESSON.steps[0].settings
    assert address(page) == {"lesson": "silo-effect", "step": "1", "presenter": "1"}
    assert DIMMED_CLASS in pictures.css_classes
    bar.go(2)
    explorer.scene.phi = 21.0
    explorer.settings.ensemble = True
    settings = explorer.settings.values()
    press(page, "Leave the lesson")
    assert place.bar is None and bar.panel not in main
    assert pictures.styles == {**styles, **SHOWN} and pictures.css_classes == classes
    assert explorer.scene.values() == {**LESSON.steps[2].scene, "phi": 21.0}
    assert explorer.settings.values() == settings
    query = address(page)
    assert "lesson" not in query and query["presenter"] == "1" and query["phi"] == "21"
    assert [d.label for d in place.doors.values()] == ["Lesson"]
    # The address out of the lesson opens the same picture.
    out = make_page(query, lazy=True)
    assert out.lessons.bar is None and out.explorer.message == ""
    assert out.explorer.scene.values() == explorer.scene.values()
    assert out.explorer.settings.values() == settings
    press(page, "Lesson")  # in again: the first step
    assert page.lessons.bar.index == 0 and main[0] is page.lessons.bar.panel
    assert explorer.scene.values() == LESSON.steps[0].scene
    for shown in (page, out):
        shown.explorer.release()


def test_a_lesson_refused_as_its_door_is_pressed_is_said_and_the_page_stays(monkeypatch):
    """The lesson is read again at the press (the teacher may have changed its file)."""
    from app import lessonbar
    from app.page import make_page

    page = make_page({}, lazy=True)
    before = page.explorer.scene.values()

    def refused(key: str) -> None:
        raise LessonError(f"{key}.yml, step 2 (Wall friction), field choices: two or three")

    monkeypatch.setattr(lessonbar, "load_lesson", refused)
    press(page, "Lesson")
    assert page.lessons.bar is None and page.explorer.scene.values() == before
    assert page.explorer.message == ("The lesson was refused (silo-effect.yml, step 2 "
                                     "(Wall friction), field choices: two or three).")
    page.explorer.release()


def test_a_lessons_link_opens_the_page_in_the_lesson_with_its_door_out():
    from app.page import make_page

    page = make_page({"lesson": "silo-effect", "step": "3", "phi": "20"}, lazy=True)
    place = page.lessons
    assert place.bar.index == 2 and page.explorer.scene.phi == 20.0
    assert [d.label for d in place.doors.values()] == ["Leave the lesson"]
    press(page, "Leave the lesson")
    assert place.bar is None and page.explorer.scene.phi == 20.0
    page.explorer.release()


@pytest.mark.parametrize("order", ["forward", "back", "jumps"])
def test_every_step_opens_without_a_refusal_whatever_step_came_before(order):
    """A step's switches that are off go off before its scene: the DEM of step 6 is
    never asked to run step 7's (or step 5's) deep column, refused, its message left
    standing over the next step's picture."""
    from app.page import make_page

    page = make_page({"lesson": "silo-effect"}, lazy=True)
    bar, explorer = page.lessons.bar, page.explorer
    n = len(LESSON.steps)
    path = {"forward": range(n), "back": range(n - 1, -1, -1),
            "jumps": [5, 6, 5, 4, 5, 0, 5, 2]}[order]
    for index in path:
        bar.go(index)
        step = LESSON.steps[index]
        assert bar.index == index
        assert explorer.message == "", (index, explorer.message)
        assert explorer.scene.values() == step.scene
        assert explorer.settings.values() == step.settings
        # Step 6's DEM is the shipped run, there at once; no other step runs one.
        assert (explorer.dem_progress == 100) == step.settings["dem"]
        assert not explorer.dem_running
    explorer.release()


# -- the physics of every sentence ---------------------------------------------------------

def test_water_in_a_tube_doubles_with_depth():
    step, solution = solved("Water in a tube")
    c = solution.curves
    assert step.scene["phi"] == 0.0 and c.saturation is None  # no saturation without friction
    half, full = c.network[99], c.network[199]
    assert full == pytest.approx(2 * half, rel=1e-9)
    assert np.allclose(c.network, c.hydrostatic, rtol=1e-9)  # the base carries every grain
    assert quoted(step.reveal) == [kpa(half), 100, kpa(full), 200]
    assert step.answer == "doubles"


def test_wall_friction_levels_the_pressure_off():
    step, solution = solved("Wall friction")
    c = solution.curves
    at200, at400 = c.network[199], c.network[399]
    assert at400 < 1.3 * at200  # twice as deep, far from twice the pressure
    assert [kpa(c.saturation), kpa(at200), 200, kpa(at400), 400, kpa(c.hydrostatic[399])] \
        == quoted(step.reveal)
    assert step.scene["phi"] == 15.0 and "φ = 15°" in step.text
    assert step.answer == "levels off"


def test_force_chains_push_hardest_deep_down():
    step, solution = solved("Force chains")
    forces = solution.contacts.forces
    ratio = forces[-1].mean() / forces[9].mean()  # the base against 10 layers down
    assert quoted(step.reveal) == [round(ratio), 10]
    means = forces.mean(axis=1)
    assert np.all(np.diff(means) > 0)  # stronger layer by layer
    assert step.answer == "deep down"


def test_a_point_load_runs_out_along_two_chains_to_the_walls():
    step, solution = solved("A point load")
    forces = solution.contacts.forces
    half = forces.shape[1] // 2
    share = forces / forces.max(axis=1, keepdims=True)
    # The first layer where the chains reach both walls (contacts 0 and 2m - 1).
    reach = int(np.argmax((share[:, 0] > 0.9) & (share[:, -1] > 0.9))) + 1
    assert quoted(step.reveal) == [reach]
    for row in range(reach):  # the chain moves one contact towards the wall a layer
        assert np.argmax(forces[row, :half]) == half - 2 - row
        assert np.allclose(forces[row], forces[row, ::-1])  # and its mirror image
    # Below the top two layers, next to nothing goes straight down under the load.
    assert np.all(share[2:reach, half - 1:half + 1] < 0.1)
    assert step.scene["magnitude"] == 1000.0 and "1000 grains' weight" in step.text
    assert step.answer == "out along two chains"


def test_where_the_model_stops_it_says_which_layer():
    step, solution = solved("Where the model stops")
    valid = solution.curves.valid_layers
    assert solution.contacts.tension > 0 and valid < step.scene["layers"]
    assert quoted(step.reveal)[0] == valid
    assert "θ + ε below 90°" in step.reveal
    assert solution.limits["theta_max"] + step.scene["eps"] < 90.0  # this scene holds it
    assert quoted(step.text) == [step.scene["spread"], step.scene["eps"]]
    assert step.answer == "no, they only push"


def test_real_grains_carry_less_than_the_model():
    step = STEPS["Real grains"]
    run = grains.shipped_runs()[grains.dem_key(step.scene, step.settings["protocol"])]
    ratio = grains.model_over_dem(run)
    assert ratio > 1.0
    # In two digits, as the DEM's tab says it (grains.dem_curve).
    assert quoted(step.reveal) == [int(run.fills[-1]), float(f"{ratio:.2g}")]
    assert int(run.fills[-1]) == step.scene["layers"]
    assert step.answer == "more"


def test_a_real_silo_in_kpa():
    step = STEPS["A real silo"]
    silo = silo_of(step.scene, step.settings)
    weight = silo.inputs["rho_kg_m3"] * STANDARD_GRAVITY * step.settings["silo_height"]
    floor = silo.janssen_en[-1]
    assert quoted(step.text) == [step.settings["silo_D"], step.settings["silo_height"],
                                 kpa(weight)]
    assert quoted(step.reveal) == [kpa(floor), 1991, 4, kpa(silo.frictionless[-1])]
    assert kpa(silo.frictionless[-1]) == kpa(weight)  # the plot's line is the text's 180
    assert abs(floor / weight - 0.25) < 0.05  # a quarter: the walls carry the rest
    assert step.answer == "about 45 kPa" and abs(kpa(floor) - 45) < 5
    assert step.settings["solid"] == "wheat"


def test_the_default_scene_shows_the_base_pressure_level_off():
    solution = Solver().solve(Scene())
    c = solution.curves
    assert c.network[-1] > 0.85 * c.saturation  # close to saturation at the base
    assert c.hydrostatic[-1] > 2.5 * c.network[-1]  # the water-like line, far above
    # The last quarter of the column adds little: the curve has levelled off.
    quarter = len(c.network) // 4
    assert c.network[-1] - c.network[-quarter] < 0.1 * c.network[-1]
    assert solution.contacts.packing.segments is not None  # every contact drawn
