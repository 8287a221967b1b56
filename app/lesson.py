"""A lesson for a class: a sequence of scenes, each with a question to predict first.

A lesson is a small YAML file in ``app/lessons/`` (its name, less ``.yml``, is its key:
``/app?lesson=silo-effect``), written by a teacher in the format its first lines
describe (``app/lessons/silo-effect.yml``). Each step is a scene (a preset-like dict of
the :class:`~app.scene.Scene`'s parameters and the session's settings, the rest taking
the defaults), the tab that shows beside the force map, one or two short sentences, a
question with two or three answers, and what the picture shows once revealed.

:func:`load_lesson` checks everything on load, with errors that name the file, the step
and the field: a lesson that loads opens on every step. This module knows no widgets.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .scene import Scene, SessionSettings
from .solve import refusal
from .views import registered

log = logging.getLogger("granpack.serving.lessons")  # through serving's handler
LESSONS_DIR = Path(__file__).with_name("lessons")
#: Words at most in each text of a step: PhET's "very little text on screen".
MAX_WORDS = {"title": 6, "text": 30, "question": 16, "reveal": 35}
MAX_CHOICE_WORDS = 6
CHOICES = (2, 3)  # a step offers two or three answers
STEP_FIELDS = ("title", "view", "scene", "text", "question", "choices", "answer", "reveal")


class LessonError(ValueError):
    """A lesson file that cannot be shown; the message names the file, step and field."""


def tab_views() -> tuple[str, ...]:
    """The keys of the views that have a tab of their own (a step's ``view``)."""
    return tuple(cls.key for cls in registered() if cls.tab is not None and cls.host is None)


@dataclass(frozen=True)
class Step:
    """One step: the scene and settings it shows (complete: the defaults filled in),
    the tab beside the force map, and its words."""

    title: str
    view: str
    scene: Mapping[str, Any]
    settings: Mapping[str, Any]
    text: str
    question: str
    choices: tuple[str, ...]
    answer: str
    reveal: str

    def query(self) -> dict[str, str]:
        """The step's scene and settings as URL query values."""
        return {**Scene.query_of(self.scene), **Scene.query_of(self.settings)}


@dataclass(frozen=True)
class Lesson:
    """A lesson's key (its file's name), title and steps, in order."""

    key: str
    title: str
    steps: tuple[Step, ...] = field(default_factory=tuple)


def lesson_names(folder: Path = LESSONS_DIR) -> tuple[str, ...]:
    """The keys of the lessons in ``folder``, sorted: each ``<key>.yml``."""
    return tuple(sorted(p.stem for p in folder.glob("*.yml")))


def lesson_titles(folder: Path = LESSONS_DIR) -> dict[str, str]:
    """Each lesson's title by its key, for the header's doors into them; a lesson
    refused on load is left out (and logged: its own link, ``?lesson=<key>``, says
    why). A file is read again only once it has changed: a page is built for every tab
    that opens, and a lesson takes about 10 ms to read and check."""
    paths = {key: folder / f"{key}.yml" for key in lesson_names(folder)}
    titles = {key: _title(path, path.stat().st_mtime_ns) for key, path in paths.items()}
    return {key: title for key, title in titles.items() if title is not None}


@functools.lru_cache(maxsize=64)
def _title(path: Path, mtime_ns: int) -> str | None:
    try:
        return load_lesson(path.stem, path.parent).title
    except LessonError as exc:  # once a version of the file
        log.warning("lesson refused: %s", exc)
        return None


def load_lesson(key: str, folder: Path = LESSONS_DIR) -> Lesson:
    """The lesson ``<key>.yml`` of ``folder``, checked; LessonError names what is wrong.

    ``key`` must be one of :func:`lesson_names` (a link's text never becomes a path).
    """
    if key not in lesson_names(folder):
        raise LessonError(f"no lesson {key!r}; the lessons are "
                          f"{', '.join(lesson_names(folder)) or 'none'}")
    path = folder / f"{key}.yml"
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise LessonError(f"{path.name}: not YAML ({exc})") from exc
    return parse_lesson(data, key, path.name)


def parse_lesson(data: object, key: str, source: str) -> Lesson:
    """A lesson from the parsed YAML ``data`` of the file named ``source``."""
    if not isinstance(data, dict):
        raise LessonError(f"{source}: a lesson is a mapping with a title and steps")
    unknown = set(data) - {"title", "steps"}
    if unknown:
        raise LessonError(f"{source}: unknown field {', '.join(sorted(map(str, unknown)))}; "
                          "a lesson has a title and steps")
    title = data.get("title")
    if not isinstance(title, str) or not title.strip():
        raise LessonError(f"{source}, field title: a lesson needs a title (text)")
    steps = data.get("steps")
    if not isinstance(steps, list) or len(steps) < 2:
        raise LessonError(f"{source}, field steps: a list of at least 2 steps")
    return Lesson(key, title.strip(),
                  tuple(_step(raw, f"{source}, step {n}") for n, raw in enumerate(steps, 1)))


def _words(text: str) -> int:
    return len(text.split())


def _text(raw: Mapping[str, Any], name: str, where: str) -> str:
    value = raw.get(name)
    if not isinstance(value, str) or not value.strip():
        raise LessonError(f"{where}, field {name}: text is needed")
    limit = MAX_WORDS[name]
    if _words(value) > limit:
        raise LessonError(f"{where}, field {name}: at most {limit} words; this has "
                          f"{_words(value)}")
    return " ".join(value.split())


def _step(raw: object, where: str) -> Step:
    if not isinstance(raw, dict):
        raise LessonError(f"{where}: a step is a mapping of {', '.join(STEP_FIELDS)}")
    if isinstance(raw.get("title"), str):
        where = f"{where} ({raw['title'].strip()})"
    unknown = set(raw) - set(STEP_FIELDS)
    if unknown:
        raise LessonError(f"{where}, field {', '.join(sorted(map(str, unknown)))}: not a "
                          f"field of a step ({', '.join(STEP_FIELDS)})")
    words = {name: _text(raw, name, where) for name in MAX_WORDS}
    view = raw.get("view")
    if view not in tab_views():
        raise LessonError(f"{where}, field view: one of {', '.join(tab_views())}; "
                          f"got {view!r}")
    choices = raw.get("choices")
    if (not isinstance(choices, list) or len(choices) not in CHOICES
            or not all(isinstance(c, str) and c.strip() for c in choices)):
        raise LessonError(f"{where}, field choices: a list of {CHOICES[0]} or {CHOICES[-1]} "
                          "answers (text)")
    choices = [" ".join(c.split()) for c in choices]
    for choice in choices:
        if _words(choice) > MAX_CHOICE_WORDS:
            raise LessonError(f"{where}, field choices: at most {MAX_CHOICE_WORDS} words an "
                              f"answer; {choice!r} has {_words(choice)}")
    if len(set(choices)) != len(choices):
        raise LessonError(f"{where}, field choices: two answers are the same")
    answer = raw.get("answer")
    if not isinstance(answer, str) or " ".join(answer.split()) not in choices:
        raise LessonError(f"{where}, field answer: one of the choices, word for word; "
                          f"got {answer!r}")
    scene, settings = _scene(raw.get("scene"), where)
    return Step(title=words["title"], view=view, scene=scene, settings=settings,
                text=words["text"], question=words["question"], choices=tuple(choices),
                answer=" ".join(answer.split()), reveal=words["reveal"])


def _scene(raw: object, where: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """A step's scene and settings over the defaults, each value and the whole checked."""
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise LessonError(f"{where}, field scene: a mapping of parameter names to values")
    scene, settings = Scene().values(), SessionSettings().values()
    for name, value in raw.items():
        owner = Scene if name in scene else SessionSettings if name in settings else None
        if owner is None:
            raise LessonError(f"{where}, field scene: no parameter {name!r}")
        try:
            value = owner.check(name, value)
        except (TypeError, ValueError) as exc:
            raise LessonError(f"{where}, field scene: {exc}") from exc
        (scene if owner is Scene else settings)[name] = value
    reason = refusal(scene)
    if reason is not None:
        raise LessonError(f"{where}, field scene: the model refuses it ({reason})")
    return scene, settings
