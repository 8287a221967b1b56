"""The explorer's scene, a bounded parameter object, and what reacts to it.

Data flows one way: :class:`Scene` (what a person set) -> granpack (the column, its
solved force network, the mean-field and Janssen curves, the 3-D saturation model) ->
the views of ``views.py``. :class:`Explorer` keeps the last scene the model accepted;
a change that the model (or the explorer's own drawing limit) refuses leaves the
picture as it was, puts the parameters back to what it was drawn with, and says why.

Load magnitude is counted in grain weights: the weight of one top-layer grain.
"uniform" puts ``magnitude`` grain weights on each of the m top grains (total
``magnitude * m`` grain weights); "point" puts ``magnitude`` grain weights on the
central top grain (half on each of the two central ones when m is even).
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

import numpy as np
import param
import yaml
from adapters import base_area, janssen_slab_curve, meanfield3d_inputs
from background import EnsembleCurve, EnsembleRunner
from views import (
    BaseCurvePlot,
    Curves,
    Experiment,
    ForceMap,
    SaturationLine,
    SaturationPlot,
    StatusBar,
)

from granpack import (
    Column2D,
    MeanField3D,
    ModelLimitError,
    Network2D,
    base_curve,
    data,
    solve_network,
)
from granpack.geometry import MAX_SPREAD
from granpack.janssen import janssen_saturation, k_jaky
from granpack.meanfield2d import meanfield_curve, meanfield_saturation
from granpack.network import LOADS

#: The model's angles lie in [0, 90) degrees; sliders stop one step short of 90.
RIGHT_ANGLE = 90.0
ANGLE_STEP = 0.5
#: The explorer's own limit: it solves and draws at most this many contacts
#: (layers x 2m), so that a redraw stays within about a second on a small machine.
MAX_DRAWN_CONTACTS = 1_000_000
#: A million grain weights on each top grain: far beyond any load worth drawing, and
#: well inside the model's 1e12 N for every column the explorer draws.
MAX_MAGNITUDE = 1e6
MAX_SEED = 2**63 - 1
#: Caps on the scene for a served room, far inside the model's own limits (m <= 1e5,
#: layers <= 1e7): 1000 grains per layer is already past what the 420 px map can show,
#: and a column saturates within a few hundred layers, so 1e5 layers is far past it.
#: The product stays capped by MAX_DRAWN_CONTACTS: one picture holds at most about
#: 30 MB (the forces, the tension flags and their float32 copies for the browser).
MAX_SCENE_M = 1000
MAX_SCENE_LAYERS = 100_000
#: Containers up to 1000 mean grain radii: the experiments span about 7 to 35.
MAX_R_RATIO = 1000.0
#: The ensemble (fidelity level 4) for a served room: at most this many packings, of a
#: column at most MAX_ENSEMBLE_LAYERS deep (its sweep costs about 0.2 ms a row whatever
#: K, so that one chunk of packings takes at most about a second, and a superseded
#: ensemble stops within it); at most MAX_ENSEMBLE_CONTACTS contact forces (about 2 s
#: of one worker at 1e8 a second) and MAX_ENSEMBLE_ENTRIES base-curve entries K x
#: layers kept (16 MB), for one ensemble of one session.
MAX_PACKINGS = 1000
MAX_ENSEMBLE_LAYERS = 5000
MAX_ENSEMBLE_CONTACTS = 200_000_000
MAX_ENSEMBLE_ENTRIES = 2_000_000
#: Li et al. 2010 used 3 mm and 5 mm beads (diameters): their mean radii r_a, m.
GRAIN_RADII = {"3 mm grains": 1.5e-3, "5 mm grains": 2.5e-3}
#: Diameter range of the 3-D plot, mm: the experiments span 21 to 104 mm.
PLOT_DIAMETER_MM = 110.0
PRESETS_FILE = Path(__file__).with_name("presets.yml")

NO_SATURATION_3D = "no saturation without wall friction (φ = 0): Pₙ grows without bound"
#: Fractions of the load magnitude, and of m, drawn as comparison curves.
COMPARE_LOADS = (0.0, 0.25, 0.5, 0.75)
COMPARE_WIDTHS = (0.5, 0.75)

UNITS = {"phi": "degrees", "eps": "degrees", "magnitude": "grain weights"}


class Bounded(param.Parameterized):
    """Parameters refused outside their bounds with a message naming the valid range.

    The bounds live on the parameters themselves, so a value is refused wherever it
    comes from: a slider, a link, or a value sent straight over the websocket.
    """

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
        text = f"{'[' if inc_lo else '('}{lo:g}, {'∞' if hi is None else f'{hi:g}'}" \
            f"{']' if inc_hi and hi is not None else ')'}"
        unit = UNITS.get(name)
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
            value = round(float(value), 9) if math.isfinite(value) else value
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
            raise ValueError(f"{name} must lie in {cls.describe(name)}; got {value:g}")
        return int(value) if integral else float(value)


class Scene(Bounded):
    """Everything a person sets in the explorer; the bounds are the model's own, capped
    for a served room (see MAX_SCENE_M)."""

    phi = param.Number(
        15.0, bounds=(0.0, RIGHT_ANGLE), inclusive_bounds=(True, False),
        softbounds=(0.0, RIGHT_ANGLE - ANGLE_STEP), step=ANGLE_STEP,
        label="Wall friction φ (°)",
        doc="Friction angle between grains and wall, degrees. The wall pushes a border "
            "grain at φ above the horizontal (eq. 4); φ must stay below θ + ε.",
    )
    eps = param.Number(
        15.0, bounds=(0.0, RIGHT_ANGLE), inclusive_bounds=(True, False),
        softbounds=(0.0, RIGHT_ANGLE - ANGLE_STEP), step=ANGLE_STEP,
        label="Internal friction ε (°)",
        doc="Friction angle between grains, degrees: every contact force leans ε off "
            "the line of centres (eq. 6). θ + ε must stay below 90° (θ = 60° for equal "
            "grains, so ε < 30°).",
    )
    m = param.Integer(
        10, bounds=(1, MAX_SCENE_M), softbounds=(1, 60), label="Grains per layer m",
        doc="Grains in the narrow layers; the wide layers, which touch the walls, hold m + 1.",
    )
    layers = param.Integer(
        60, bounds=(1, MAX_SCENE_LAYERS), softbounds=(1, 1000), label="Layers",
        doc="Number of layers in the column, counted from the top.",
    )
    load = param.Selector(
        objects=list(LOADS), default="none", label="Load on top",
        doc="none; uniform (every top grain loaded); point (the central top grain).",
    )
    magnitude = param.Number(
        100.0, bounds=(0.0, MAX_MAGNITUDE), softbounds=(0.0, 1000.0), step=1.0,
        label="Load (grain weights)",
        doc="Load on each loaded top grain, counted in weights of one top grain: "
            "100 puts 100 grains' weight on it.",
    )
    spread = param.Number(
        0.05, bounds=(0.0, MAX_SPREAD), step=0.01, label="Radius spread",
        doc="Layer radii are r_m (1 − spread · u), u uniform in [0, 1), one draw per "
            "layer; 0 gives equal grains.",
    )
    seed = param.Integer(
        1, bounds=(0, MAX_SEED), softbounds=(0, 100), label="Seed",
        doc="Seed of the radius draw: the same seed gives the same column.",
    )
    r_ratio = param.Number(
        20.0, bounds=(1.0, MAX_R_RATIO), inclusive_bounds=(False, True), softbounds=(2.0, 40.0),
        step=0.5, label="3-D: R / r_a",
        doc="Container radius over mean grain radius for the 3-D model (Fig. 7). "
            "It needs (R − r_a) / r_m ≥ √3 (eq. 18).",
    )
    compare = param.Selector(
        objects=["none", "loads", "widths"], default="none", label="Compare base curves",
        doc="loads: the same column under 0, ¼, ½ and ¾ of the load; widths: the same "
            "scene with ½ m and ¾ m grains per layer.",
    )

    def values(self) -> dict[str, Any]:
        """The scene as a plain dict, parameter name -> value."""
        return {name: getattr(self, name) for name in SCENE_PARAMS}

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

    @classmethod
    def parse(cls, name: str, text: str) -> Any:
        """Read parameter ``name`` from the text of a link; raise ValueError if unreadable."""
        p = cls.param[name]
        if isinstance(p, param.Selector):
            return text.strip().strip('"')
        number = float(text)
        if isinstance(p, param.Integer):
            if not number.is_integer():
                raise ValueError(f"{name} must be a whole number; got {text!r}")
            return int(number)
        return number

    def to_query(self) -> dict[str, str]:
        """The scene as URL query values."""
        return {name: f"{v:g}" if isinstance(v, float) else str(v)
                for name, v in self.values().items()}


SCENE_PARAMS = Scene.names()


class EnsembleView(Bounded):
    """Whether the base-pressure plot shows the ensemble of K packings (fidelity level 4)."""

    ensemble = param.Boolean(
        False, label="Ensemble of K packings",
        doc="Draw the mean base curve and the 5-95 % band of K packings (seeds seed to "
            "seed + K − 1) on the base-pressure plot. Computed only while on.",
    )
    packings = param.Integer(
        200, bounds=(2, MAX_PACKINGS), softbounds=(2, MAX_PACKINGS), label="Packings K",
        doc="Number of packings in the ensemble, each drawn with a seed of its own.",
    )


VIEW_PARAMS = EnsembleView.names()
#: Parameters that can be moved continuously towards a valid scene (see ``nearest_valid``).
NUMERIC = ("phi", "eps", "m", "layers", "magnitude", "spread", "r_ratio")


def load_presets(path: Path = PRESETS_FILE) -> dict[str, dict[str, Any]]:
    """The paper's figures as scenes: key -> {label, title, scene}; every scene is checked."""
    with path.open(encoding="utf-8") as fh:
        presets = yaml.safe_load(fh)
    for key, preset in presets.items():
        for name, value in preset["scene"].items():
            try:
                Scene.check(name, value)
            except (KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"{path.name}, preset {key}: {exc}") from exc
    return presets


def top_load(column: Column2D, load: str, magnitude: float) -> float:
    """Total external load on the top layer, N, for a load counted in grain weights."""
    if load == "none":
        return 0.0
    grains = column.m if load == "uniform" else 1
    return magnitude * grains * float(column.particle_weights[0])


def experiments() -> list[Experiment]:
    """The measured saturation pressures and the paper's fitted lines (eq. 21-22)."""
    li, check = data.li2010(), data.validate_li2010()
    liu, liu_fit = data.liu2009(), data.validate_liu2009()

    def line(fit: data.LineFit) -> str:
        sign = "−" if fit.intercept < 0 else "+"
        return f"P = {fit.slope:.2f} D {sign} {abs(fit.intercept):.0f}"

    out = []
    for size, fit, name in ((3.0, check.fit_3mm, "fit"), (5.0, check.refit_5mm, "eq. 21")):
        rows = li.select(size)
        out.append(Experiment(
            label=f"Li 2010, {size:g} mm", diameter_mm=rows.diameter_mm,
            pressure=rows.pressure_pa, reconstructed=rows.status == "reconstructed",
            fit_label=f"{name} {line(fit)}", slope=fit.slope, intercept=fit.intercept,
        ))
    out.append(Experiment(
        label="Liu 2009", diameter_mm=liu.diameter_mm, pressure=liu.pressure_pa,
        reconstructed=liu.status == "reconstructed", fit_label=f"eq. 22 {line(liu_fit)}",
        slope=liu_fit.slope, intercept=liu_fit.intercept,
    ))
    return out


def _check_drawable(values: Mapping[str, Any]) -> None:
    contacts = values["layers"] * 2 * values["m"]
    if contacts > MAX_DRAWN_CONTACTS:
        raise ValueError(
            f"layers × 2m must be at most {MAX_DRAWN_CONTACTS:,} contacts for the explorer "
            f"to draw; got {values['layers']:,} × 2 × {values['m']:,} = {contacts:,}"
        )


def _column(values: Mapping[str, Any], m: int | None = None) -> Column2D:
    return Column2D(values["m"] if m is None else m, values["layers"], values["phi"],
                    values["eps"], spread=values["spread"], seed=values["seed"])


def probe(values: Mapping[str, Any]) -> str | None:
    """Why the model or the explorer would refuse ``values``, or None: without a solve."""
    try:
        for name in SCENE_PARAMS:
            Scene.check(name, values[name])
        _check_drawable(values)
        inputs = meanfield3d_inputs(_column(values))
        for r_a in GRAIN_RADII.values():
            MeanField3D(values["r_ratio"] * r_a, r_a, **inputs)
    except (TypeError, ValueError) as exc:
        return str(exc)
    return None


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def nearest_valid(target: dict[str, Any], good: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """The scene the model accepts that lies nearest ``target`` on the way from ``good``.

    If putting back one parameter alone makes ``target`` valid, only that one moves,
    from its value in ``target`` towards its value in ``good`` (a valid scene), and the
    one that moves least is taken. Otherwise every numeric parameter moves together on
    the straight line from ``good`` to ``target``. Either way the last valid point, kept
    on each parameter's step grid, is returned with the reason ``target`` was refused
    ("" if it was not).
    """
    reason = probe(target)
    if reason is None:
        return dict(target), ""
    moving = [n for n in NUMERIC if target[n] != good[n]]
    best: tuple[float, dict[str, Any]] | None = None
    for name in moving:
        if probe({**target, name: good[name]}) is None:
            t, scene = _last_valid(target, good, [name])
            if best is None or t > best[0]:
                best = (t, scene)
    if best is not None:
        return best[1], reason
    if probe(_towards(target, good, moving, 0.0)) is not None:
        return dict(good), reason
    return _last_valid(target, good, moving)[1], reason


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


def _last_valid(target: dict[str, Any], good: dict[str, Any],
                moving: list[str]) -> tuple[float, dict[str, Any]]:
    # Bisection: the model refuses at t = 1 (target) and accepts at t = 0.
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if probe(_towards(target, good, moving, mid)) is None else (lo, mid)
    return lo, _towards(target, good, moving, lo)


def scene_from_query(query: Mapping[str, str]) -> tuple[Scene, str]:
    """The scene a link asks for, made valid: values out of range go to the nearest one
    in range, a combination the model refuses to the nearest one it accepts. Returns the
    scene and a note saying what was changed ("" if nothing)."""
    good = Scene().values()
    target = dict(good)
    notes = []
    for name, text in query.items():
        if name not in SCENE_PARAMS:
            continue
        try:
            value = Scene.parse(name, text)
            target[name] = Scene.check(name, value)
        except (TypeError, ValueError):
            if isinstance(Scene.param[name], param.Selector) or not _is_number(text):
                kind = "" if isinstance(Scene.param[name], param.Selector) else "a number in "
                notes.append(f"{name} = {text} is not {kind}{Scene.describe(name)}; "
                             f"kept {_fmt(good[name])}")
                continue
            target[name] = Scene.nearest(name, Scene.parse(name, _whole(name, text)))
            notes.append(f"{name} = {text} lies outside {Scene.describe(name)}; "
                         f"took {_fmt(target[name])}")
    values, reason = nearest_valid(target, good)
    if reason:
        moved = ", ".join(f"{n} = {_fmt(values[n])}" for n in SCENE_PARAMS
                          if values[n] != target[n])
        notes.append(f"the model refuses this scene ({reason}); took the nearest it "
                     f"accepts: {moved}")
    scene = Scene(**values)
    note = ("The link was adjusted: " + "; ".join(notes) + ".") if notes else ""
    return scene, note


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _whole(name: str, text: str) -> str:
    # An integer parameter given as 12.7 in a link: round it, then clamp.
    return str(round(float(text))) if isinstance(Scene.param[name], param.Integer) else text


@dataclass(frozen=True)
class Picture:
    """One redraw: the scene it shows and everything the views need."""

    values: dict[str, Any]
    network: Network2D
    curves: Curves
    lines: list[SaturationLine]
    janssen_3d: tuple[np.ndarray, np.ndarray]
    title_3d: str
    seconds: float
    #: Seconds each fidelity level took for this picture: "network", "mean field",
    #: "Janssen" (the ensemble, level 4, comes later, off the event loop).
    levels: dict[str, float] = field(default_factory=dict)


class Explorer(param.Parameterized):
    """Reacts to a :class:`Scene`: solves with granpack, keeps the last good picture."""

    message = param.String("", doc="Why the last change was refused, or how a link was "
                                   "adjusted; empty when all is well.")
    status = param.String("", doc="What the last redraw showed and how long it took.")
    caption = param.String("", doc="What the preset on screen shows; cleared once the "
                                   "scene moves away from it.")
    drawn = param.Dict({}, doc="The scene the picture on screen was drawn with.")
    progress = param.Integer(0, bounds=(0, 100), doc="Share of the ensemble's packings "
                                                     "solved so far, percent.")

    def __init__(self, scene: Scene | None = None, **params: Any) -> None:
        super().__init__(**params)
        self.scene = scene if scene is not None else Scene()
        self.map = ForceMap()
        self.curve = BaseCurvePlot()
        self.saturation = SaturationPlot(experiments())
        self.status_bar = StatusBar()
        self.presets = load_presets()
        #: Force-network solves so far: a new load magnitude must not add one.
        self.solves = 0
        self._columns: dict[tuple, Column2D] = {}
        self._solved: tuple[tuple, Network2D] | None = None
        self._narrow: dict[tuple, float] = {}
        self._preset: dict[str, Any] | None = None
        self._reverting = False
        #: The ensemble view's settings and its runner: inline until ``serving.attach``
        #: moves it onto the shared workers of a served session.
        self.view = EnsembleView()
        self.runner = EnsembleRunner()
        self.ensemble: EnsembleCurve | None = None
        self.good = self.scene.values()
        self.picture: Picture | None = self.compute(self.good)
        self._show(self.picture)
        self.scene.param.watch(self._changed, list(SCENE_PARAMS))
        self.view.param.watch(self._view_changed, list(VIEW_PARAMS))

    # -- what a person does ----------------------------------------------------------------

    def request(self, name: str, value: object) -> bool:
        """Set one parameter from a control; False (with a message) if it is refused.

        ``name`` is a :class:`Scene` parameter or one of the ensemble view's.
        """
        owner = self.view if name in VIEW_PARAMS else self.scene
        try:
            value = type(owner).check(name, value)
        except (TypeError, ValueError) as exc:
            kept = getattr(owner, name) if owner is self.view else self.good[name]
            self.message = f"Refused: {exc}. The picture still shows {name} = {_fmt(kept)}."
            return False
        owner.param.update(**{name: value})
        return getattr(owner, name) == value

    def release(self) -> None:
        """Let go of every array: the session is gone. Stops its ensemble at once."""
        self.runner.cancel()
        self._columns, self._solved, self._narrow = {}, None, {}
        self.picture = self.ensemble = None

    def apply_preset(self, key: str) -> None:
        """Show one of the paper's figures: the preset's scene over the defaults."""
        preset = self.presets[key]
        values = {**Scene().values(), **preset["scene"]}
        self._preset = values
        self.scene.param.update(**values)
        if self.good == values:
            self.caption = f"{preset['label']}: {preset['title']}."

    # -- what reacts -----------------------------------------------------------------------

    def _changed(self, *events: param.parameterized.Event) -> None:
        if self._reverting:
            return
        values = self.scene.values()
        if values == self.good:
            return
        try:
            picture = self.compute(values)
        except (TypeError, ValueError) as exc:
            self._refuse(values, exc)
            return
        self.good, self.picture = values, picture
        self.message = ""
        if values != self._preset:
            self.caption = ""
        self.ensemble = None  # the old scene's ensemble is no longer what is drawn
        self._show(picture)
        self._start_ensemble()

    def _refuse(self, values: dict[str, Any], exc: Exception) -> None:
        changed = [n for n in SCENE_PARAMS if values[n] != self.good[n]]
        asked = ", ".join(f"{n} = {_fmt(values[n])}" for n in changed)
        kept = ", ".join(f"{n} = {_fmt(self.good[n])}" for n in changed)
        self.message = f"Refused {asked}: {exc}. The picture still shows {kept}."
        self._reverting = True
        try:
            self.scene.param.update(**{n: self.good[n] for n in changed})
        finally:
            self._reverting = False

    def compute(self, values: Mapping[str, Any]) -> Picture:
        """Everything the views show for ``values``; raises what the model refuses."""
        start = time.perf_counter()
        _check_drawable(values)
        column = self._column_for(values)
        load = values["load"]
        top = top_load(column, load, values["magnitude"])
        levels: dict[str, float] = {}
        network = self._network_for(column, load, top)
        levels["network"] = time.perf_counter() - start
        curves = self._curves(column, network, values, top, levels)
        lines, janssen_3d, title = self._saturation(column, values["r_ratio"])
        return Picture(dict(values), network, curves, lines, janssen_3d, title,
                       time.perf_counter() - start, levels)

    def _column_for(self, values: Mapping[str, Any]) -> Column2D:
        key = tuple(values[n] for n in ("m", "layers", "phi", "eps", "spread", "seed"))
        if key not in self._columns:
            self._columns = {key: _column(values)}  # keep one: columns can be large
        return self._columns[key]

    def _network_for(self, column: Column2D, load: str, top: float) -> Network2D:
        key = (id(column), load)
        if self._solved is not None and self._solved[0] == key:
            # The network is linear in the top load: no new solve for a new magnitude.
            return self._solved[1].with_top_load(top)
        network = solve_network(column, load, top)
        self.solves += 1
        self._solved = (key, network)
        return network

    def _curves(self, column: Column2D, network: Network2D, values: Mapping[str, Any],
                top: float, levels: dict[str, float] | None = None) -> Curves:
        levels = {} if levels is None else levels
        area = base_area(column)
        try:
            sat: float | None = meanfield_saturation(column) / area
        except ModelLimitError:  # phi = 0: the load grows without bound
            sat = None
        compare: list[tuple[str, np.ndarray]] = []
        if values["compare"] == "loads" and top > 0.0:
            for share in COMPARE_LOADS:
                label = f"{share * values['magnitude']:g} grain weights"
                compare.append((label, network.with_top_load(share * top).base_pressure))
        elif values["compare"] == "widths":
            for m in sorted({max(1, round(f * column.m)) for f in COMPARE_WIDTHS} - {column.m}):
                other = _column(values, m)
                curve = base_curve(other, values["load"],
                                   top_load(other, values["load"], values["magnitude"]))
                compare.append((f"m = {m}", curve.vertical_load / base_area(other)))
        start = time.perf_counter()
        meanfield = meanfield_curve(column, top) / area
        levels["mean field"] = time.perf_counter() - start
        start = time.perf_counter()
        janssen = janssen_slab_curve(column, top)
        levels["Janssen"] = time.perf_counter() - start
        return Curves(
            layers=np.arange(1, column.layers + 1),
            network=network.base_pressure,
            meanfield=meanfield,
            janssen=janssen,
            saturation=sat,
            compare=compare,
        )

    def _saturation(self, column: Column2D, r_ratio: float):
        inputs = meanfield3d_inputs(column)
        d_max = max(PLOT_DIAMETER_MM, 1.05 * 2e3 * r_ratio * max(GRAIN_RADII.values()))
        models = {label: MeanField3D(r_ratio * r_a, r_a, **inputs)  # refuses narrow ones
                  for label, r_a in GRAIN_RADII.items()}
        if column.phi == 0.0:
            # No wall friction: the model's pressure grows without bound, and so does
            # Janssen's; there is no saturation to draw.
            return [], (np.zeros(0), np.zeros(0)), NO_SATURATION_3D
        lines = []
        for label, at in models.items():
            # Eq. (19): P_n = A R + B r_a is a straight line in D = 2R, exactly (the model
            # tests the identity), so its two ends draw it: the narrowest container the
            # model accepts, and the right edge of the plot.
            r_a = at.r_a
            d = np.array([self._narrowest(r_a, inputs, d_max), d_max])
            p = np.array([MeanField3D(x / 2e3, r_a, **inputs).saturation_pressure for x in d])
            lines.append(SaturationLine(label, d, p, 2e3 * at.R, at.saturation_pressure))
        d = np.array([lines[0].diameter_mm[0], d_max])
        k, mu = k_jaky(column.eps), math.tan(column.phi_rad)
        janssen = (d, np.array([janssen_saturation(x / 1e3, at.rho, mu, k) for x in d]))
        b = at.coefficients[1]
        trend = "rises" if b > 0 else "falls" if b < 0 else "does not change"
        note = f"model Pₙ = A R + B r_a: B = {b / 1e3:+.1f} kPa/m, Pₙ {trend} with grain size"
        return lines, janssen, note

    def _narrowest(self, r_a: float, inputs: dict[str, float], d_max: float) -> float:
        """The narrowest container diameter (mm) the 3-D model accepts for grains of r_a.

        Found by bisection on the model's own refusal; it depends on the packing (eq. 18),
        not on friction, so it is kept per packing.
        """
        key = (r_a, inputs["theta"], inputs["k_r"], d_max)
        if key not in self._narrow:
            lo, hi = 2e3 * r_a, d_max  # no container is narrower than one grain
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                try:
                    MeanField3D(mid / 2e3, r_a, **inputs)
                except ModelLimitError:
                    lo = mid
                else:
                    hi = mid
            self._narrow[key] = hi
        return self._narrow[key]

    def _show(self, picture: Picture) -> None:
        """Send ``picture`` to the views, in place; then say what was drawn and how fast."""
        start = time.perf_counter()
        self.map.show(picture.network)
        self.curve.show(picture.curves)
        self.saturation.show(picture.lines, picture.janssen_3d, picture.title_3d)
        self._report(picture, picture.seconds + time.perf_counter() - start,
                     image=self.map.mode == "image")

    def _report(self, picture: Picture, seconds: float, image: bool = False) -> None:
        """Say what was drawn, by which fidelity level, and how long each took."""
        self._last_report = (picture, seconds, image)
        net = picture.network
        column = net.column
        tension = int(np.count_nonzero(net.tension))
        strain = (f"{tension:,} contacts in tension (blue): the model no longer holds there"
                  if tension else "no contact in tension")
        self.drawn = dict(picture.values)
        # Each fidelity level and its time; the map and the blue curve are the network's.
        levels = ", ".join(f"{name} {_duration(t)}" for name, t in picture.levels.items())
        self.status = status = (
            f"Computed in {1e3 * seconds:.0f} ms"
            f"{f' ({levels}{self._ensemble_status()})' if levels else ''} · "
            f"{column.m} × {column.layers} column, "
            f"{column.layers * column.contacts_per_row:,} contacts"
            f"{' (drawn as an image)' if image else ''} · "
            f"f_max = {float(np.abs(net.forces).max()):.3g} N · {strain}"
        )
        self.status_bar.show(status, urlencode(self.scene.to_query()))

    # -- the ensemble (fidelity level 4), only while its view is on -----------------------

    def _ensemble_status(self) -> str:
        if not self.view.ensemble:
            return ""
        curve = self.ensemble
        if curve is None:
            return f", ensemble of {self.view.packings} packings: waiting"
        if curve.complete:
            return f", ensemble of {curve.total} packings {_duration(curve.seconds)}"
        return (f", ensemble {curve.done} of {curve.total} packings "
                f"({100 * curve.done // curve.total} %)")

    def _view_changed(self, *events: param.parameterized.Event) -> None:
        self._start_ensemble()
        self._rereport()  # the status line says whether the ensemble is on

    def _start_ensemble(self) -> None:
        """Solve the ensemble of the scene on screen, superseding any older one; or drop
        it if its view is off. Partial results arrive in :meth:`_ensemble_arrived`."""
        self.ensemble = None
        self.progress = 0
        self.curve.clear_ensemble()
        if not self.view.ensemble or self.picture is None:
            self.runner.cancel()
            return
        column = self._column_for(self.good)
        K = self.view.packings
        try:
            check_ensemble(column, K)
        except ValueError as exc:
            self.runner.cancel()
            self.message = f"Ensemble refused: {exc}."
            return
        top = top_load(column, self.good["load"], self.good["magnitude"])
        self.runner.start(column, K, self.good["load"], top, self._ensemble_arrived,
                          self._ensemble_refused)

    def _ensemble_arrived(self, curve: EnsembleCurve) -> None:
        self.ensemble = curve
        self.progress = 100 * curve.done // curve.total
        self.curve.show_ensemble(curve.mean, curve.low, curve.high)
        self._rereport()

    def _ensemble_refused(self, exc: Exception) -> None:
        self.message = f"Ensemble refused: {exc}."
        self.curve.clear_ensemble()

    def _rereport(self) -> None:
        if getattr(self, "_last_report", None) is not None:
            self._report(*self._last_report)


def _duration(seconds: float) -> str:
    """A duration as a person reads it in a status line: 0.3 ms, 42 ms, 1.4 s."""
    if seconds >= 1.0:
        return f"{seconds:.1f} s"
    ms = 1e3 * seconds
    return f"{ms:.1f} ms" if ms < 10 else f"{ms:.0f} ms"


def check_ensemble(column: Column2D, K: int) -> None:
    """Refuse an ensemble too large for a served room (MAX_ENSEMBLE_LAYERS,
    MAX_ENSEMBLE_CONTACTS and MAX_ENSEMBLE_ENTRIES), naming the cap."""
    if column.layers > MAX_ENSEMBLE_LAYERS:
        raise ValueError(f"the ensemble is drawn for columns of at most "
                         f"{MAX_ENSEMBLE_LAYERS:,} layers; this one has {column.layers:,}")
    contacts = K * column.layers * column.contacts_per_row
    if contacts > MAX_ENSEMBLE_CONTACTS:
        raise ValueError(
            f"K × layers × 2m must be at most {MAX_ENSEMBLE_CONTACTS:,} contact forces; "
            f"got {K:,} × {column.layers:,} × {column.contacts_per_row:,} = {contacts:,}"
        )
    if K * column.layers > MAX_ENSEMBLE_ENTRIES:
        raise ValueError(
            f"K × layers must be at most {MAX_ENSEMBLE_ENTRIES:,} curve entries; "
            f"got {K:,} × {column.layers:,} = {K * column.layers:,}"
        )
