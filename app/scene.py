"""What a person can ask the explorer for: the scene, its bounds, links and presets.

A :class:`Scene` is a bounded parameter object: each bound is granpack's own, capped
for a served room, and lives on the parameter, so a value is refused wherever it comes
from (a slider, a link, a value sent straight over the websocket) with a message that
names the parameter and its range. This module computes no physics: whether the model
accepts a whole scene is asked of a ``refusal`` function (``solve.refusal``).

Load magnitude is counted in grain weights (``granpack.loads.top_load``): "uniform"
puts ``magnitude`` grain weights on each of the m top grains, "point" on the central one.
"""

from __future__ import annotations

import functools
import math
import numbers
import unicodedata
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import param
import yaml

from granpack import geometry, loads
from granpack.silo import WALL_NAMES, WALL_TYPES

from .caps import (
    MAX_DEM3D_SECONDS,
    MAX_DEM_SECONDS,
    MAX_DENSITY,
    MAX_DRAWN_CONTACTS,
    MAX_DRAWN_COST,
    MAX_ENSEMBLE_CONTACTS,
    MAX_ENSEMBLE_ENTRIES,
    MAX_ENSEMBLE_LAYERS,
    MAX_GRAIN_MM,
    MAX_LINK_CHARS,
    MAX_MAGNITUDE,
    MAX_R_RATIO,
    MAX_ROOM_PACKINGS,
    MAX_SCENE_LAYERS,
    MAX_SCENE_M,
    MAX_SEED,
)

#: The model's angles lie in [0, 90) degrees; sliders stop one step short of 90.
RIGHT_ANGLE = 90.0
ANGLE_STEP = 0.5
#: Where the sliders stop, inside what the model accepts for every packing (typed
#: values still go up to the bounds, and are refused with the reason): theta <= 60
#: degrees for any radii, so eps < 30 always holds; phi < theta + eps holds up to
#: 45 degrees for every spread at the default eps; (R - r_a) / r_m >= sqrt(3) needs
#: R / r_a >= 1 + sqrt(3) r_m / r_a: 2.73 for equal grains, about 3.2 at spread 0.4.
EPS_SLIDER_END = 29.5
PHI_SLIDER_END = 45.0
R_RATIO_SLIDER_START = 3.5
PRESETS_FILE = Path(__file__).with_name("presets.yml")
#: The bulk solids of EN 1991-4 Annex E that granpack ships (``silo.bulk_solids``,
#: which the scene may not call: tests/test_app_meaning.py checks the two agree).
SOLIDS = ("default solid", "wheat", "maize", "sand", "cement")
#: Fractions of the load magnitude, and of m, of the compared base curves (``compare``).
COMPARE_LOADS = (0.0, 0.25, 0.5, 0.75)
COMPARE_WIDTHS = (0.5, 0.75)
#: Base curves drawn beside the scene's own for each choice of ``compare``, at most
#: (a width that rounds to the scene's m, or to another's, is drawn once).
COMPARED_CURVES = {"none": 0, "loads": len(COMPARE_LOADS), "widths": len(COMPARE_WIDTHS)}

#: Why the model (or the explorer's own drawing cap) refuses a scene, or None.
Refusal = Callable[[Mapping[str, Any]], "str | None"]


def link_text(text: str) -> str:
    """The text of a link's value with control and format characters (bidi overrides)
    dropped; ValueError if it is longer than MAX_LINK_CHARS."""
    text = "".join(c for c in text if unicodedata.category(c)[0] != "C")
    if len(text) > MAX_LINK_CHARS:
        raise ValueError(f"a value of at most {MAX_LINK_CHARS} characters")
    return text


_VULGAR = {Fraction(1, 4): "¼", Fraction(1, 2): "½", Fraction(3, 4): "¾"}


def fractions_text(values: Sequence[float], unit: str = "") -> str:
    """Fractions as a help text says them: ``0, ¼, ½ and ¾``, each followed by ``unit``."""
    words = []
    for value in values:
        f = Fraction(value).limit_denominator(100)
        word = _VULGAR.get(f, f"{f.numerator}/{f.denominator}" if f.denominator > 1
                           else str(f.numerator))
        words.append(f"{word} {unit}" if unit else word)
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else "".join(words)


def _shown(value: Any) -> str:
    try:
        return f"{value:g}"
    except (OverflowError, TypeError, ValueError):  # an integer too long for a float
        return f"an integer of {len(str(abs(value)))} digits"


def fmt(value: Any) -> str:
    """A parameter value as a message shows it: 15.5, 1e+06, uniform."""
    return f"{value:g}" if isinstance(value, float) else str(value)


def _bound(value: float) -> str:
    """A bound as a range shows it: a whole number in full (the seed's 9007199254740991,
    not 9.0072e+15, which reads as a bound the seed may pass), else 1e+06 or 0.5."""
    return str(value) if isinstance(value, int) else f"{value:g}"


class Bounded(param.Parameterized):
    """Parameters refused outside their bounds with a message naming the valid range."""

    #: Units of parameters, for messages: "[0, 90) degrees".
    units: ClassVar[dict[str, str]] = {}

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The parameter names, without param's own ``name``."""
        return tuple(p for p in cls.param if p != "name")

    @classmethod
    def describe(cls, name: str) -> str:
        """The valid range of a parameter, as a person reads it: ``[0, 90) degrees``."""
        p = cls.param[name]
        if isinstance(p, param.Selector):
            return "one of " + ", ".join(map(str, p.objects))
        if isinstance(p, param.Boolean):
            return "true or false"
        lo, hi = p.bounds
        inc_lo, inc_hi = p.inclusive_bounds
        text = f"{'[' if inc_lo else '('}{_bound(lo)}, {'∞' if hi is None else _bound(hi)}" \
            f"{']' if inc_hi and hi is not None else ')'}"
        unit = cls.units.get(name)
        return f"{text} {unit}" if unit else text

    @classmethod
    def check(cls, name: str, value: object) -> Any:
        """Return ``value`` if parameter ``name`` can take it, else raise naming its range."""
        if name not in cls.names():
            raise KeyError(f"no {cls.__name__} parameter {name!r}")
        p = cls.param[name]
        if isinstance(p, param.Selector):
            if value not in p.objects:
                raise ValueError(f"{name} must be {cls.describe(name)}; got {value!r}")
            return value
        if isinstance(p, param.Boolean):
            if not isinstance(value, bool | np.bool_):
                raise TypeError(f"{name} must be true or false; got {value!r}")
            return bool(value)
        integral = isinstance(p, param.Integer)
        if not integral and isinstance(value, numbers.Real) and not isinstance(value, bool):
            # A slider sends 15.499999999999998 for 15.5: keep nine decimals.
            try:
                value = round(float(value), 9) if math.isfinite(value) else value
            except OverflowError:  # an integer of hundreds of digits: past every bound
                value = math.inf if value > 0 else -math.inf
        kind = numbers.Integral if integral else numbers.Real
        if isinstance(value, bool | np.bool_) or not isinstance(value, kind):
            raise TypeError(f"{name} must be a {'whole' if integral else 'real'} number in "
                            f"{cls.describe(name)}; got {value!r}")
        if not integral and not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number in {cls.describe(name)}; "
                             f"got {value}")
        lo, hi = p.bounds
        inc_lo, inc_hi = p.inclusive_bounds
        if (lo is not None and (value < lo or (value == lo and not inc_lo))) or (
            hi is not None and (value > hi or (value == hi and not inc_hi))
        ):
            raise ValueError(f"{name} must lie in {cls.describe(name)}; got {_shown(value)}")
        return int(value) if integral else float(value)

    def values(self) -> dict[str, Any]:
        """The parameters as a plain dict, name -> value."""
        return {name: getattr(self, name) for name in self.names()}

    @classmethod
    def parse(cls, name: str, text: str) -> Any:
        """Read parameter ``name`` from the text of a link; raise ValueError if unreadable
        (also if longer than MAX_LINK_CHARS once control characters are dropped)."""
        text = link_text(text)
        p = cls.param[name]
        if isinstance(p, param.Selector):
            return text.strip().strip('"')
        if isinstance(p, param.Boolean):
            word = text.strip().lower()
            if word not in ("true", "false", "1", "0", "on", "off"):
                raise ValueError(f"{name} must be true or false")
            return word in ("true", "1", "on")
        number = float(text)
        if isinstance(p, param.Integer):
            if not number.is_integer():
                raise ValueError(f"{name} must be a whole number")
            return int(number)
        return number

    @classmethod
    def from_query(cls, query: Mapping[str, str]) -> tuple[dict[str, Any], list[str]]:
        """The values of a link for this class's parameters (defaults where the link has
        none or an unreadable one), and a note for each value it could not take."""
        values, notes = cls().values(), []
        for name in values:
            if name not in query:
                continue
            try:
                values[name] = cls.check(name, cls.parse(name, query[name]))
            except (TypeError, ValueError):  # the link's text is never shown
                notes.append(f"{name} is not {cls.describe(name)}; kept {fmt(values[name])}")
        return values, notes


class Scene(Bounded):
    """Everything a person sets in the explorer; the bounds are granpack's own, capped
    for a served room (see MAX_SCENE_M)."""

    units: ClassVar[dict[str, str]] = {"phi": "degrees", "eps": "degrees",
                                       "magnitude": "grain weights", "grain_mm": "mm",
                                       "density": "kg/m^3"}
    #: The parameters that are ``granpack.Column2D`` keywords of the same name.
    column_inputs: ClassVar[tuple[str, ...]] = ("m", "layers", "phi", "eps", "spread", "seed",
                                                "density")
    #: Numbers that name something rather than measure it: a link's nearest valid
    #: scene never moves them (seed 7 is no nearer to seed 8 than seed 1000 is).
    discrete: ClassVar[tuple[str, ...]] = ("seed",)

    phi = param.Number(
        15.0, bounds=(0.0, RIGHT_ANGLE), inclusive_bounds=(True, False),
        softbounds=(0.0, PHI_SLIDER_END), step=ANGLE_STEP,
        label="Wall friction φ (°)",
        doc="Friction angle between grains and wall, degrees. The wall pushes a border "
            "grain at φ above the horizontal (eq. 4); φ must stay below θ + ε.",
    )
    eps = param.Number(
        15.0, bounds=(0.0, RIGHT_ANGLE), inclusive_bounds=(True, False),
        softbounds=(0.0, EPS_SLIDER_END), step=ANGLE_STEP,
        label="Internal friction ε (°)",
        doc="Friction angle between grains, degrees: every contact force leans ε off "
            "the line of centres (eq. 6). θ + ε must stay below 90° (θ = 60° for equal "
            "grains, so ε < 30°).",
    )
    m = param.Integer(
        10, bounds=(1, MAX_SCENE_M), softbounds=(1, 60), label="Grains per layer m",
        doc="Grains in the narrow layers; the wide layers, which touch the walls, hold m + 1.",
    )
    # 400 layers by default: deep enough (about 30 widths) that the base pressure is
    # seen to level off, at 90 % of its saturation, beside the no-friction line.
    layers = param.Integer(
        400, bounds=(1, MAX_SCENE_LAYERS), softbounds=(1, 1000), label="Layers",
        doc="Number of layers in the column, counted from the top.",
    )
    load = param.Selector(
        objects=list(loads.LOADS), default="none", label="Top load",
        doc="none; uniform (every top grain loaded); point (the central top grain).",
    )
    magnitude = param.Number(
        100.0, bounds=(0.0, MAX_MAGNITUDE), softbounds=(0.0, 1000.0), step=1.0,
        label="Load (grain weights)",
        doc="Load on each loaded top grain, counted in weights of one top grain: "
            "100 puts 100 grains' weight on it.",
    )
    # The slider stops at 0.2: there 12 % of packings (m = 20) pull somewhere between
    # 900 and 2800 layers, and from 0.3 every packing does, so most of a deep column
    # would lie past the model. Typed values and links still reach granpack's 0.4,
    # the part past the first tensile contact greyed.
    spread = param.Number(
        0.05, bounds=(0.0, geometry.MAX_SPREAD), softbounds=(0.0, 0.2), step=0.01,
        label="Radius spread",
        doc="Layer radii are r_m (1 − spread · u), u uniform in [0, 1), one draw per "
            "layer; 0 gives equal grains.",
    )
    seed = param.Integer(
        1, bounds=(0, MAX_SEED), softbounds=(0, 100), label="Seed",
        doc="Seed of the radius draw: the same seed gives the same column.",
    )
    r_ratio = param.Number(
        20.0, bounds=(1.0, MAX_R_RATIO), inclusive_bounds=(False, True),
        softbounds=(R_RATIO_SLIDER_START, 40.0),
        step=0.5, label="3-D: R / r_a",
        doc="Container radius over mean grain radius for the 3-D model (Fig. 7). "
            "It needs (R − r_a) / r_m ≥ √3 (eq. 18).",
    )
    grain_mm = param.Number(
        15.0, bounds=(0.0, MAX_GRAIN_MM), inclusive_bounds=(False, True),
        softbounds=(0.5, 30.0), step=0.5, label="Grain diameter (mm)",
        doc="Nominal diameter 2 r_m of one grain, mm; discs are as thick as they are wide. "
            "Sets the column's width and height in metres and every force in newtons.",
    )
    density = param.Number(
        2500.0, bounds=(0.0, MAX_DENSITY), inclusive_bounds=(False, True),
        softbounds=(500.0, 8000.0), step=50.0, label="Grain density (kg/m³)",
        doc="Density of the grains' material, kg/m^3 (glass 2500, quartz sand 2650, "
            "wheat about 1400, steel 7850).",
    )
    compare = param.Selector(
        objects=["none", "loads", "widths"], default="none", label="Compare base curves",
        doc=f"loads: the same column under {fractions_text(COMPARE_LOADS)} of the load; "
            f"widths: the same scene with {fractions_text(COMPARE_WIDTHS, 'm')} grains per "
            "layer.",
    )

    @classmethod
    def continuous(cls) -> tuple[str, ...]:
        """The numbers a link's nearest valid scene may move towards a valid value."""
        return tuple(n for n in cls.names() if n not in cls.discrete
                     and isinstance(cls.param[n], param.Number))

    @classmethod
    def nearest(cls, name: str, value: float) -> float:
        """The value in the range of ``name`` nearest to ``value`` (one step inside an
        open bound)."""
        p = cls.param[name]
        lo, hi = p.bounds
        inc_lo, inc_hi = p.inclusive_bounds
        step = p.step if p.step is not None else 1
        if lo is not None and (value < lo or (value == lo and not inc_lo)):
            value = lo if inc_lo else lo + step
        if hi is not None and (value > hi or (value == hi and not inc_hi)):
            value = hi if inc_hi else hi - step
        return int(value) if isinstance(p, param.Integer) else float(value)

    @staticmethod
    def query_of(values: Mapping[str, Any]) -> dict[str, str]:
        """Scene values as URL query values."""
        return {name: fmt(v) for name, v in values.items()}

    def to_query(self) -> dict[str, str]:
        """The scene as URL query values."""
        return self.query_of(self.values())


class EnsembleSettings(Bounded):
    """The ensemble of K packings (fidelity level 4) drawn beside the scene's one."""

    ensemble = param.Boolean(
        False, label="Ensemble of packings",
        doc="Draw the mean base curve and the 5-95 % band of K packings (seeds seed to "
            "seed + K − 1) on the base-pressure plot. Computed only while on.",
    )
    packings = param.Integer(
        200, bounds=(2, MAX_ROOM_PACKINGS), softbounds=(2, MAX_ROOM_PACKINGS),
        label="Packings K",
        doc="Number of packings in the ensemble, each drawn with a seed of its own.",
    )


class DemSettings(Bounded):
    """The DEM of real grains run on the scene's column."""

    dem = param.Boolean(
        False, label="Real grains (DEM)",
        doc="Pour the scene's column as discs (a 2-D discrete-element simulation, no top "
            "load) and draw its contact forces and base pressures beside the model's. "
            f"Runs in the background, a few seconds to about {MAX_DEM_SECONDS} s.",
    )
    protocol = param.Selector(
        objects=["mobilised", "poured"], default="mobilised", label="DEM walls",
        doc="mobilised: the walls slide up past the grains until their friction is "
            "fully used, as the model assumes; poured: as the grains come to rest (not a "
            "reference: its answer moves with the solver's settings).",
    )


class Dem3DSettings(Bounded):
    """The 3-D DEM of Fig. 7: a small cylinder of spheres matching the scene."""

    dem3d = param.Boolean(
        False, label="Real grains in 3-D",
        doc="Pour a cylinder of spheres matching the scene (R = R / r_a times the grain "
            "radius, the scene's φ, ε, spread and density) in a 3-D discrete-element "
            "simulation with mobilised walls, and put its saturation pressure on Fig. 7 "
            "beside eq. (19). Runs in the background, a few seconds to about "
            f"{MAX_DEM3D_SECONDS} s.",
    )


class FitSettings(Bounded):
    """What a fit of the network to the DEM or to a curve file varies."""

    fit_eps = param.Boolean(
        False, label="Fit ε too",
        doc="Fit the internal friction ε as well as the wall friction φ.",
    )


class SiloSettings(Bounded):
    """A silo in real units (EN 1991-4 Annex E solids): its own tab, computed only while
    that tab is shown; the grains' size and eps are the scene's."""

    silo_D = param.Number(
        4.0, bounds=(0.0, 100.0), inclusive_bounds=(False, True), softbounds=(0.5, 40.0),
        step=0.5, label="Silo diameter D (m)",
        doc="Inner diameter of the cylindrical silo, m.",
    )
    silo_height = param.Number(
        20.0, bounds=(0.0, 200.0), inclusive_bounds=(False, True), softbounds=(1.0, 60.0),
        step=0.5, label="Fill height H (m)",
        doc="Height of the fill, m: the plot runs from its top surface down to the floor.",
    )
    solid = param.Selector(
        objects=list(SOLIDS), default="wheat", label="Bulk solid (EN 1991-4 Annex E)",
        doc="A solid of EN 1991-4 Table E.1: its unit weight, wall friction and K.",
    )
    wall = param.Selector(
        objects=list(WALL_TYPES), default="D2", label="Wall type",
        doc=", ".join(f"{w} {WALL_NAMES[w]}" for w in WALL_TYPES)
        + ": sets the wall friction μ (EN 1991-4 Table 4.1).",
    )
    silo_rho = param.Number(
        0.0, bounds=(0.0, 1e5), softbounds=(0.0, 2500.0), step=10.0,
        label="Bulk density (kg/m³; 0: the solid's)",
        doc="Bulk density of the fill, kg/m^3; 0 takes the solid's upper unit weight of "
            "EN 1991-4 over g (wheat: 9 kN/m³, 917 kg/m³).",
    )


# param lists the parameters of the last base first: these bases in reverse give the
# ensemble's, the DEM's, the 3-D DEM's, the fit's and the silo's, in the sidebar's order.
class SessionSettings(SiloSettings, FitSettings, Dem3DSettings, DemSettings,
                      EnsembleSettings):
    """Everything a session sets beside its scene: the ensemble, the DEM in 2-D and in
    3-D, the fit and the silo (one link holds them all with the scene)."""


def check_drawable(values: Mapping[str, Any]) -> None:
    """Refuse a scene of more than MAX_DRAWN_CONTACTS contacts, or past MAX_DRAWN_COST
    with its compared curves, naming the cap."""
    contacts = values["layers"] * 2 * values["m"]
    if contacts > MAX_DRAWN_CONTACTS:
        raise ValueError(
            f"layers × 2m must be at most {MAX_DRAWN_CONTACTS:,} contacts for the explorer "
            f"to draw; got {values['layers']:,} × 2 × {values['m']:,} = {contacts:,}"
        )
    curves = 1 + COMPARED_CURVES.get(values.get("compare", "none"), 0)
    if contacts * curves > MAX_DRAWN_COST:
        raise ValueError(
            f"layers × 2m × (1 + compared curves) must be at most {MAX_DRAWN_COST:,} for the "
            f"explorer to draw; got {contacts:,} × {curves} = {contacts * curves:,}"
        )


def check_ensemble(values: Mapping[str, Any], K: int) -> None:
    """Refuse an ensemble too large for a served room (MAX_ENSEMBLE_LAYERS,
    MAX_ENSEMBLE_CONTACTS and MAX_ENSEMBLE_ENTRIES), naming the cap."""
    layers, row = values["layers"], 2 * values["m"]
    if layers > MAX_ENSEMBLE_LAYERS:
        raise ValueError(f"the ensemble is drawn for columns of at most "
                         f"{MAX_ENSEMBLE_LAYERS:,} layers; this one has {layers:,}")
    contacts = K * layers * row
    if contacts > MAX_ENSEMBLE_CONTACTS:
        raise ValueError(
            f"K × layers × 2m must be at most {MAX_ENSEMBLE_CONTACTS:,} contact forces; "
            f"got {K:,} × {layers:,} × {row:,} = {contacts:,}"
        )
    if K * layers > MAX_ENSEMBLE_ENTRIES:
        raise ValueError(
            f"K × layers must be at most {MAX_ENSEMBLE_ENTRIES:,} curve entries; "
            f"got {K:,} × {layers:,} = {K * layers:,}"
        )


@functools.cache
def load_presets(path: Path = PRESETS_FILE) -> dict[str, dict[str, Any]]:
    """The paper's figures as scenes: key -> {label, title, scene}; every scene is checked.

    Read once a process: every session shares the answer, which nothing changes."""
    with path.open(encoding="utf-8") as fh:
        presets = yaml.safe_load(fh)
    for key, preset in presets.items():
        for name, value in preset["scene"].items():
            try:
                Scene.check(name, value)
            except (KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"{path.name}, preset {key}: {exc}") from exc
    return presets
