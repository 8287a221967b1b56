"""A link's scene: what it asks for, made valid, with a note on what was changed.

A link's values are read by the Scene's own parsing (``Bounded.parse``: control and
bidi characters dropped, long values refused), so a link can ask only for what a slider
can; a value out of range goes to the nearest one in range, and a combination the model
refuses to the nearest it accepts (``nearest_valid``). The note names parameters and the
values taken, never the link's own text. A link may also open a lesson at one of its
steps (``?lesson=silo-effect&step=3``) and presenter mode (``presenter=1``):
:func:`lesson_link`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import param

from .lesson import LESSONS_DIR, Lesson, LessonError, lesson_names, load_lesson
from .scene import Refusal, Scene, fmt, link_text


def nearest_valid(target: dict[str, Any], good: dict[str, Any],
                  refusal: Refusal) -> tuple[dict[str, Any], str]:
    """The scene ``refusal`` accepts that lies nearest ``target`` on the way from ``good``.

    If putting back one parameter alone makes ``target`` valid, only that one moves,
    from its value in ``target`` towards its value in ``good`` (a valid scene), and the
    one that moves least is taken. Otherwise every continuous parameter moves together
    on the straight line from ``good`` to ``target``. Either way the last valid point,
    kept on each parameter's step grid, is returned with the reason ``target`` was
    refused ("" if it was not).
    """
    reason = refusal(target)
    if reason is None:
        return dict(target), ""
    moving = [n for n in Scene.continuous() if target[n] != good[n]]
    best: tuple[float, dict[str, Any]] | None = None
    for name in moving:
        if refusal({**target, name: good[name]}) is None:
            t, scene = _last_valid(target, good, [name], refusal)
            if best is None or t > best[0]:
                best = (t, scene)
    if best is not None:
        return best[1], reason
    if refusal(_towards(target, good, moving, 0.0)) is not None:
        return dict(good), reason
    return _last_valid(target, good, moving, refusal)[1], reason


def _towards(target: dict[str, Any], good: dict[str, Any], moving: list[str],
             t: float) -> dict[str, Any]:
    """``target`` with the ``moving`` parameters a share ``t`` of the way from ``good``."""
    out = dict(target)
    for name in moving:
        step = Scene.param[name].step or 1
        # Whole steps from the good value, rounded towards it: the path stays valid.
        steps = math.trunc(t * (target[name] - good[name]) / step)
        value = good[name] + steps * step
        out[name] = int(value) if isinstance(Scene.param[name], param.Integer) else value
    return out


def _last_valid(target: dict[str, Any], good: dict[str, Any], moving: list[str],
                refusal: Refusal) -> tuple[float, dict[str, Any]]:
    # Bisection: refused at t = 1 (target), accepted at t = 0.
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if refusal(_towards(target, good, moving, mid)) is None:
            lo = mid
        else:
            hi = mid
    return lo, _towards(target, good, moving, lo)


def scene_from_query(query: Mapping[str, str], refusal: Refusal) -> tuple[Scene, str]:
    """The scene a link asks for, made valid: values out of range go to the nearest one
    in range, a combination ``refusal`` refuses to the nearest one it accepts. Returns
    the scene and a note saying what was changed ("" if nothing)."""
    good = Scene().values()
    target = dict(good)
    notes = []
    for name, text in query.items():
        if name not in good:
            continue
        try:
            target[name] = Scene.check(name, Scene.parse(name, text))
        except (TypeError, ValueError):
            choice = isinstance(Scene.param[name], param.Selector)
            if choice or not _is_number(text):
                kind = "" if choice else "a number in "
                notes.append(f"{name} is not {kind}{Scene.describe(name)}; "
                             f"kept {fmt(good[name])}")
                continue
            target[name] = Scene.nearest(name, Scene.parse(name, _whole(name, text)))
            notes.append(f"{name} lies outside {Scene.describe(name)}; "
                         f"took {fmt(target[name])}")
    values, reason = nearest_valid(target, good, refusal)
    if reason:
        moved = ", ".join(f"{n} = {fmt(values[n])}" for n in values if values[n] != target[n])
        notes.append(f"the model refuses this scene ({reason}); took the nearest it "
                     f"accepts: {moved}")
    note = ("The link was adjusted: " + "; ".join(notes) + ".") if notes else ""
    return Scene(**values), note


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(link_text(text)))
    except ValueError:
        return False


def _whole(name: str, text: str) -> str:
    # An integer parameter given as 12.7 in a link: round it, then clamp.
    text = link_text(text)
    return str(round(float(text))) if isinstance(Scene.param[name], param.Integer) else text


#: The words a link may use beside the scene: a lesson, its step, presenter mode.
LESSON_WORDS = ("lesson", "step", "presenter")


@dataclass(frozen=True)
class LessonLink:
    """What a link asks beside its scene: a lesson (or None) at ``step`` (0-based), and
    presenter mode; ``query`` is the link's scene over the step's, ``note`` what was
    changed ("" if nothing)."""

    lesson: Lesson | None
    step: int
    presenter: bool
    query: dict[str, str]
    note: str


def lesson_link(query: Mapping[str, str], folder: Path = LESSONS_DIR) -> LessonLink:
    """Read ``lesson``, ``step`` and ``presenter`` from a link's query.

    An unknown lesson of ``folder`` opens the explorer without one, as does one whose
    file is refused (the note says what is wrong in it, naming the file, the step and
    the field), a step out of range the nearest step, each with a note that never
    repeats the link's text. The query returned is the step's scene and settings with
    the link's own values over them, so that ``?lesson=silo-effect&step=3`` alone opens
    step 3 as the lesson wrote it.
    """
    rest = {k: v for k, v in query.items() if k not in LESSON_WORDS}
    notes = []
    presenter = False
    if "presenter" in query:
        try:
            presenter = _flag(query["presenter"])
        except ValueError:
            notes.append("presenter is not 1 or 0; kept 0")
    lesson = None
    if "lesson" in query:
        try:
            key = link_text(query["lesson"]).strip()
        except ValueError:
            key = ""
        if key in lesson_names(folder):
            try:
                lesson = load_lesson(key, folder)
            except LessonError as exc:  # the teacher's file, named with what is wrong
                notes.append(f"the lesson was refused ({exc}); this is the explorer "
                             "without a lesson")
        else:
            notes.append(f"the link's lesson is not one of {', '.join(lesson_names(folder))}; "
                         "this is the explorer without a lesson")
    step = 0
    if lesson is not None:
        count = len(lesson.steps)
        if "step" in query:
            try:
                asked = int(float(link_text(query["step"])))
            except (ValueError, OverflowError):
                asked = 1
                notes.append(f"step is not a whole number in [1, {count}]; took 1")
            else:
                if not 1 <= asked <= count:
                    notes.append(f"step lies outside [1, {count}]; took "
                                 f"{min(max(asked, 1), count)}")
            step = min(max(asked, 1), count) - 1
        rest = {**lesson.steps[step].query(), **rest}
    note = ("The link was adjusted: " + "; ".join(notes) + ".") if notes else ""
    return LessonLink(lesson, step, presenter, rest, note)


def _flag(text: str) -> bool:
    word = link_text(text).strip().lower()
    if word not in ("1", "0", "true", "false", "on", "off"):
        raise ValueError("presenter must be 1 or 0")
    return word in ("1", "true", "on")
