"""One session's explorer: the scene on screen, what a person asks of it, and the answer.

Data flow one way: the :class:`~app.scene.Scene` -> ``Solver.solve`` (the one caller of
granpack) -> a :class:`~app.solution.Solution` -> each view's ``update``. The explorer
keeps the last scene the model accepted; a change that the model (or the explorer's own
drawing cap) refuses leaves the picture as it was, puts the parameters back to what it
was drawn with, and says why. The ensemble of K packings (fidelity level 4) runs off
the event loop while its switch is on, and its partial statistics join the Solution as
they arrive.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any
from urllib.parse import urlencode

import param

from granpack.dem import DemRun
from granpack.dem3d import Dem3DRun

from . import grains, solve
from .background import JobRunner
from .dem_runner import DemRunner
from .scene import (
    Dem3DSettings,
    DemSettings,
    EnsembleSettings,
    Scene,
    SessionSettings,
    check_ensemble,
    fmt,
    load_presets,
)
from .solution import Dem3DCurve, Dem3DStatus, DemStatus, EnsembleCurve, SliceContacts, Solution
from .solve import Solver
from .views import Views

SETTINGS = SessionSettings.names()
#: The settings each side computation follows.
ENSEMBLE_SETTINGS = EnsembleSettings.names()
DEM_SETTINGS = DemSettings.names()
DEM3D_SETTINGS = Dem3DSettings.names()


class Explorer(param.Parameterized):
    """Reacts to a :class:`Scene`: solves it, shows it, keeps the last good picture."""

    message = param.String("", doc="Why the last change was refused, or how a link was "
                                   "adjusted; empty when all is well.")
    status = param.String("", doc="What the last redraw showed and how long it took.")
    caption = param.String("", doc="What the preset on screen shows; cleared once the "
                                   "scene moves away from it.")
    drawn = param.Dict({}, doc="The scene the picture on screen was drawn with.")
    progress = param.Integer(0, bounds=(0, 100), doc="Share of the ensemble's packings "
                                                     "solved so far, percent.")
    dem_progress = param.Integer(0, bounds=(0, 100), doc="Share of the DEM's fills done, "
                                                         "percent; 100 once it is shown.")
    dem_running = param.Boolean(False, doc="Whether a DEM of the scene is on its way.")
    dem3d_progress = param.Integer(0, bounds=(0, 100), doc="Share of the 3-D DEM's fills "
                                                           "done, percent; 100 once shown.")
    dem3d_running = param.Boolean(False, doc="Whether a 3-D DEM of the scene's cylinder is "
                                             "on its way.")

    def __init__(self, scene: Scene | None = None, views: Views | None = None,
                 solver: Solver | None = None, **params: Any) -> None:
        super().__init__(**params)
        self.scene = scene if scene is not None else Scene()
        self.settings = SessionSettings()
        self.solver = solver if solver is not None else Solver()
        self.views = views if views is not None else Views()
        self.presets = load_presets()
        #: Inline until ``serving.attach`` moves it onto the shared workers of a session.
        self.runner = JobRunner()
        #: Inline until the page moves it onto the room's DEM worker process.
        self.dem_runner = DemRunner()
        self._dem_run: DemRun | None = None
        #: The DEM asked for and not shown yet (on its way, or refused), or None.
        self._dem_status: DemStatus | None = None
        #: The 3-D DEM of Fig. 7: a runner of its own, so that neither DEM supersedes the
        #: other; inline until the page moves it onto the room's DEM worker process.
        self.dem3d_runner = DemRunner()
        self._dem3d_run: Dem3DRun | None = None
        self._dem3d_slice: SliceContacts | None = None
        #: The run's curve and the scene it was drawn for: a scene that keeps the
        #: cylinder keeps its objects, so the views send nothing again.
        self._dem3d_curve: tuple[dict[str, Any], Dem3DCurve] | None = None
        self._dem3d_status: Dem3DStatus | None = None
        #: The cylinder (``grains.dem3d_key``) run or on its way, or None.
        self._dem3d_key: tuple | None = None
        self._preset: dict[str, Any] | None = None
        self._silo_shown = False  # the silo is computed only while its tab is shown
        self._reverting = False
        #: What leads the address bar's query (a lesson, its step, presenter mode), and
        #: the values that lead implies, left out of the query while they hold.
        self.address_lead: dict[str, str] = {}
        self.address_base: dict[str, str] = {}
        self.good = self.scene.values()
        self.solution: Solution | None = None
        self._draw(self._with_dem3d(self._solve(self.good)))
        self.scene.param.watch(self._changed, list(Scene.names()))
        self.settings.param.watch(self._settings_changed, list(SETTINGS))

    def owner(self, name: str) -> Scene | SessionSettings:
        """The parameter object that holds parameter ``name``."""
        return self.settings if name in SETTINGS else self.scene

    # -- what a person does ----------------------------------------------------------------

    def request(self, name: str, value: object) -> bool:
        """Set one parameter from a control; False (with a message) if it is refused.

        ``name`` is a :class:`Scene` parameter or one of the ensemble's settings.
        """
        owner = self.owner(name)
        try:
            value = type(owner).check(name, value)
        except (TypeError, ValueError) as exc:
            kept = getattr(owner, name) if owner is self.settings else self.good[name]
            self.message = f"Refused: {exc}. The picture still shows {name} = {fmt(kept)}."
            return False
        owner.param.update(**{name: value})
        return getattr(owner, name) == value

    def refuse(self, name: str, value: object) -> None:
        """Say that ``value`` for parameter ``name`` was refused, in the words of its
        range, and apply nothing: for a value refused before it reached the parameter
        (by Bokeh's typed property, or as no index of a button group)."""
        owner = type(self.owner(name))
        try:
            owner.check(name, value)
            reason = f"{name} must be {owner.describe(name)}; got {value!r}"
        except (TypeError, ValueError) as exc:
            reason = str(exc)
        kept = getattr(self.owner(name), name) if name in SETTINGS else self.good[name]
        self.message = f"Refused: {reason}. The picture still shows {name} = {fmt(kept)}."

    def release(self) -> None:
        """Let go of every array: the session is gone. Stops its ensemble at once."""
        self.runner.cancel()
        self.dem_runner.cancel()
        self.dem3d_runner.cancel()
        self.solver.release()
        self.solution = None
        self._dem_run = None
        self._dem3d_run = self._dem3d_slice = self._dem3d_curve = None

    def apply_preset(self, key: str) -> None:
        """Show one of the paper's figures: the preset's scene over the defaults.

        What would stop its figure is cleared first, and the caption says so: the real
        grains are switched off when the DEM cannot run the preset's column."""
        preset = self.presets[key]
        values = {**Scene().values(), **preset["scene"]}
        cleared = ""
        reason = grains.dem_refusal(values) if self.settings.dem else None
        if reason is not None:
            self.settings.dem = False
            cleared = f" Real grains (DEM) switched off: {reason}."
        self._preset = values
        self.scene.param.update(**values)
        if self.good == values:
            self.caption = f"{preset['label']}: {preset['title']}.{cleared}"

    # -- what reacts -----------------------------------------------------------------------

    def _changed(self, *events: param.parameterized.Event) -> None:
        if self._reverting:
            return
        values = self.scene.values()
        if values == self.good:
            return
        try:
            solution = self._solve(values)
        except (TypeError, ValueError) as exc:  # ModelLimitError is a ValueError
            self._refuse(values, exc)
            return
        self.good = values
        self.message = ""
        if values != self._preset:
            self.caption = ""
        self._draw(self._with_dem3d(solution))
        self._start_silo()  # the scene's grains fill the silo too
        self._start_ensemble()
        self._start_dem()
        self._start_dem3d()

    def _solve(self, values: dict[str, Any]) -> Solution:
        # P(f) and Fig. 7's lines only once a view built draws them.
        return self.solver.solve(values, skip=[part for part in solve.ON_DEMAND
                                               if not self.views.draws(part)])

    def show_tab(self, key: str) -> None:
        """Build the views of tab ``key`` the first time it is shown, and draw the picture
        on screen on them, with the parts computed that they are the first to draw."""
        solution = self.solution
        if solution is not None and key not in self.views.shown:
            for part in solve.ON_DEMAND:
                if getattr(solution, part) is None and self.views.draws(part, tab=key):
                    solution = self.solver.on_demand(
                        solution, part, self._dem_run if solution.dem is not None else None)
        if self.views.show(key, solution) and solution is not self.solution:
            self._redraw(solution)  # the P(f) sentence, and what the next redraw compares

    def _refuse(self, values: dict[str, Any], exc: Exception) -> None:
        changed = [n for n in values if values[n] != self.good[n]]
        asked = ", ".join(f"{n} = {fmt(values[n])}" for n in changed)
        kept = ", ".join(f"{n} = {fmt(self.good[n])}" for n in changed)
        self.message = f"Refused {asked}: {exc}. The picture still shows {kept}."
        self._reverting = True
        try:
            self.scene.param.update(**{n: self.good[n] for n in changed})
        finally:
            self._reverting = False

    def _draw(self, solution: Solution) -> None:
        """Send a new scene's solution to the views, then say how long it all took."""
        start = time.perf_counter()
        self.views.update(solution)
        self._say(replace(solution, seconds=solution.seconds + time.perf_counter() - start))

    def _redraw(self, solution: Solution) -> None:
        """Send a solution that differs from the one on screen in its ensemble only."""
        self.views.update(solution)
        self._say(solution)

    def query(self) -> str:
        """The picture on screen as a URL query: the scene and every setting, so that a
        link opens the same picture (the settings of views added later come along)."""
        values = {**Scene.query_of(self.good), **Scene.query_of(self.settings.values())}
        base = self.address_base
        return urlencode({**self.address_lead,
                          **{k: v for k, v in values.items() if base.get(k) != v}})

    def readdress(self) -> None:
        """Send the address bar the query again, once its lead or base has changed."""
        if self.solution is not None and self.solution.query != self.query():
            self._say(self.solution)

    def _say(self, solution: Solution) -> None:
        solution = replace(solution, query=self.query())
        self.solution = solution
        self.views.status.update(solution)
        self.status = self.views.status.text
        self.drawn = dict(solution.scene)

    # -- the ensemble (fidelity level 4), only while its switch is on --------------------

    def show_silo(self, shown: bool) -> None:
        """Compute the silo while its view is on screen, and only then."""
        self._silo_shown = shown
        self._start_silo()

    def _start_silo(self) -> None:
        solution = self.solution
        if solution is None:
            return
        if not self._silo_shown:
            if solution.silo is not None:
                self._redraw(replace(solution, silo=None))
            return
        try:
            silo = solve.silo_of(self.good, self.settings.values())
        except (TypeError, ValueError) as exc:
            self.message = f"Silo refused: {exc}."
            return
        self._redraw(replace(solution, silo=silo))

    def _settings_changed(self, *events: param.parameterized.Event) -> None:
        if self.solution is not None and self.solution.query != self.query():
            self._say(self.solution)  # the address bar holds every setting
        names = {e.name for e in events}
        if names & set(solve.SILO_SETTINGS):
            self._start_silo()
        if names & set(ENSEMBLE_SETTINGS):
            self._start_ensemble()
        if names & set(DEM_SETTINGS):
            self._start_dem()
        if names & set(DEM3D_SETTINGS):
            self._start_dem3d()

    def _start_ensemble(self) -> None:
        """Solve the ensemble of the scene on screen, superseding any older one; or drop
        it if its switch is off. Partial results arrive in :meth:`_ensemble_arrived`."""
        self.progress = 0
        if self.solution is None:
            return
        if not self.settings.ensemble:
            self.runner.cancel()
            self._show_ensemble(None)
            return
        K = self.settings.packings
        try:
            check_ensemble(self.good, K)
        except ValueError as exc:
            self.runner.cancel()
            self.message = f"Ensemble refused: {exc}."
            self._show_ensemble(None)
            return
        self._show_ensemble(EnsembleCurve.waiting(K))
        self.runner.start(self.solver.ensemble(self.good, K), self._ensemble_arrived,
                          self._ensemble_refused)

    def _show_ensemble(self, curve: EnsembleCurve | None) -> None:
        if self.solution is None or (curve is None and self.solution.ensemble is None):
            return
        self._redraw(replace(self.solution, ensemble=curve))

    def _ensemble_arrived(self, curve: EnsembleCurve) -> None:
        self.progress = 100 * curve.done // curve.total
        self._show_ensemble(curve)

    def _ensemble_refused(self, exc: Exception) -> None:
        self.message = f"Ensemble refused: {exc}."
        self._show_ensemble(None)

    # -- real grains: the DEM of the scene on screen, only while its switch is on ----------

    def _start_dem(self) -> None:
        """Run (or take from the room's cache) the DEM of the scene on screen, superseding
        any older one; or drop it if its switch is off."""
        self._dem_run = None
        self._dem_status = None
        self.dem_progress = 0
        if self.solution is None:
            return
        if not self.settings.dem:
            self.dem_runner.cancel()
            self.dem_running = False
            self._show_dem()
            return
        protocol = self.settings.protocol
        fills = grains.dem_fills(self.good)
        reason = grains.dem_refusal(self.good)
        if reason is not None:
            self.dem_runner.cancel()
            self.dem_running = False
            self.message = f"Real grains refused: {reason}."
            self._dem_status = DemStatus(protocol, fills, 0, refused=reason)
            self._show_dem()
            return
        # The old scene's DEM is gone from the picture at once; its tab says what runs.
        self._dem_status = DemStatus(protocol, fills, 0)
        self._show_dem()
        self.dem_running = True
        self.dem_runner.start(self.good, protocol, self._dem_progressed,
                              self._dem_arrived, self._dem_refused)

    def _dem_progressed(self, fraction: float) -> None:
        self.dem_progress = min(99, int(100 * fraction))
        status = self._dem_status
        if status is not None and status.refused is None:
            done = min(len(status.fills), round(fraction * len(status.fills)))
            if done != status.done:
                self._dem_status = replace(status, done=done)
                self._show_dem()

    def _dem_arrived(self, run: DemRun) -> None:
        self._dem_run = run
        self._dem_status = None
        self.dem_running = False
        self.dem_progress = 100
        self._show_dem()

    def _dem_refused(self, exc: Exception) -> None:
        self.dem_running = False
        self.message = f"Real grains refused: {exc}."
        if self._dem_status is not None:
            self._dem_status = replace(self._dem_status, refused=str(exc))
            self._show_dem()

    def _show_dem(self) -> None:
        """Put the DEM run (or none) into the solution on screen, with P(f) of the DEM's
        beside the model's; or, while there is none, what became of the one asked for.
        Each force map keeps its own colour scale: the model's never moves for the DEM."""
        solution = self.solution
        if solution is None:
            return
        run, status = self._dem_run, self._dem_status
        if run is None and solution.dem is None:
            if status != solution.dem_status:
                self._redraw(replace(solution, dem_status=status))
            return
        dem = None if run is None else grains.dem_curve(run, solution)
        solution = replace(solution, dem=dem, dem_status=status, distribution=None)
        if self.views.draws("distribution"):
            solution = self.solver.on_demand(solution, "distribution", run)
        self._redraw(solution)

    # -- real grains in 3-D: Fig. 7's cylinder, only while its switch is on ---------------

    def _key3d(self, values: dict[str, Any]) -> tuple | None:
        """The cylinder of ``values`` for the 3-D DEM, or None where it is not run."""
        if not self.settings.dem3d or grains.dem3d_refusal(values) is not None:
            return None
        return grains.dem3d_key(values)

    def _with_dem3d(self, solution: Solution) -> Solution:
        """``solution`` with the 3-D DEM's parts as they stand: the shipped run's slice,
        and the scene's run (or what became of it) while its cylinder is the scene's."""
        dem3d, status = None, None
        key = self._dem3d_key
        if key is not None and key == self._key3d(dict(solution.scene)):
            status = self._dem3d_status
            run = self._dem3d_run
            if run is not None and self._dem3d_slice is not None:
                made = self._dem3d_curve
                if made is None or made[0] != solution.scene:
                    made = (dict(solution.scene), grains.dem3d_curve(run, solution,
                                                                     self._dem3d_slice))
                    self._dem3d_curve = made
                dem3d = made[1]
        elif self._dem3d_status is not None and self._dem3d_status.refused is not None:
            status = self._dem3d_status  # why the scene's cylinder is not run
        return replace(solution, dem3d=dem3d, dem3d_status=status,
                       dem3d_shipped=grains.shipped_slice())

    def _start_dem3d(self) -> None:
        """Run (or take from the room's cache) the 3-D DEM of the scene's cylinder,
        superseding any older one; or drop it if its switch is off. A scene that keeps
        the cylinder (another m, say) keeps the run on screen or on its way."""
        if self.solution is None:
            return
        if not self.settings.dem3d:
            self._drop_dem3d(None)
            return
        reason = grains.dem3d_refusal(self.good)
        if reason is not None:
            fills = grains.dem3d_fills(self.good)
            self.message = f"Real grains in 3-D refused: {reason}."
            self._drop_dem3d(Dem3DStatus(grains.dem3d_spheres(self.good["r_ratio"]),
                                         fills, 0, refused=reason))
            return
        key = grains.dem3d_key(self.good)
        if key == self._dem3d_key and (self._dem3d_run is not None or self.dem3d_running):
            self._show_dem3d()
            return
        self.dem3d_runner.cancel()
        self._dem3d_key, self._dem3d_run, self._dem3d_slice = key, None, None
        self._dem3d_curve = None
        fills = grains.dem3d_fills(self.good)
        self._dem3d_status = Dem3DStatus(fills[-1], fills, 0)
        self.dem3d_progress = 0
        self.dem3d_running = True
        self._show_dem3d()  # the old cylinder's point and slice are gone at once
        self.dem3d_runner.start_scene(grains.cylinder_of(self.good), grains.PROTOCOL_3D,
                                      self._dem3d_progressed, self._dem3d_arrived,
                                      self._dem3d_refused)

    def _drop_dem3d(self, status: Dem3DStatus | None) -> None:
        self.dem3d_runner.cancel()
        self._dem3d_key, self._dem3d_run, self._dem3d_slice = None, None, None
        self._dem3d_curve = None
        self._dem3d_status = status
        self.dem3d_running = False
        self.dem3d_progress = 0
        self._show_dem3d()

    def _dem3d_progressed(self, fraction: float) -> None:
        self.dem3d_progress = min(99, int(100 * fraction))
        status = self._dem3d_status
        if status is not None and status.refused is None:
            done = min(len(status.fills), round(fraction * len(status.fills)))
            if done != status.done:
                self._dem3d_status = replace(status, done=done)
                self._show_dem3d()

    def _dem3d_arrived(self, run: DemRun | Dem3DRun) -> None:
        assert isinstance(run, Dem3DRun)
        try:
            cut = grains.dem3d_slice(run)
            assert self.solution is not None
            curve = grains.dem3d_curve(run, self.solution, cut)
        except (TypeError, ValueError) as exc:  # a saturation granpack cannot estimate
            self._dem3d_refused(exc)
            return
        self._dem3d_run, self._dem3d_slice = run, cut
        self._dem3d_curve = (dict(self.solution.scene), curve)
        self._dem3d_status = None
        self.dem3d_running = False
        self.dem3d_progress = 100
        self._show_dem3d()

    def _dem3d_refused(self, exc: Exception) -> None:
        self.dem3d_running = False
        self.message = f"Real grains in 3-D refused: {exc}."
        status = self._dem3d_status
        if status is not None:
            self._dem3d_status = replace(status, refused=str(exc))
            self._show_dem3d()

    def _show_dem3d(self) -> None:
        """Put the 3-D DEM's parts as they stand into the solution on screen."""
        solution = self.solution
        if solution is None:
            return
        shown = self._with_dem3d(solution)
        parts = ("dem3d", "dem3d_status", "dem3d_shipped")
        if any(getattr(shown, p) is not getattr(solution, p) for p in parts):
            self._redraw(shown)

    # -- effective parameters: the network fitted to the DEM or to a file ----------------
    # A fit belongs to the scene it was made on: a new scene's solution comes without it.

    def fit_dem(self) -> bool:
        """Fit the network to the DEM on screen; False (with a message) if there is none."""
        run = self._dem_run
        if run is None or self.solution is None or self.solution.dem is None:
            self.message = ("Fit: the real grains (DEM) are still being poured; fit once "
                            "they are drawn." if self.dem_running
                            else "Fit: run the real grains (DEM) first.")
            return False
        dem = self.solution.dem
        source = f"the DEM ({grains.PROTOCOL_WORDS[dem.protocol]})"
        return self._fit(run.fills, run.base_load, source, loaded=False)

    def fit_file(self, text: str, name: str) -> bool:
        """Fit the network to a curve file's text; a malformed file leaves all as it was
        and says, in granpack's words, which line and column is wrong."""
        try:
            fills, load = grains.read_curve(text, self.good)
        except (TypeError, ValueError) as exc:
            self.message = f"Refused {name}: {exc}. The picture is as it was."
            return False
        return self._fit(fills, load, name, loaded=True)

    def clear_fit(self) -> None:
        if self.solution is not None and self.solution.fit is not None:
            self._redraw(replace(self.solution, fit=None))

    def _fit(self, fills: object, load: object, source: str, loaded: bool) -> bool:
        vary = ("phi", "eps") if self.settings.fit_eps else ("phi",)
        try:
            fit = grains.fit_curve(self.good, fills, load, source, vary, loaded)
        except (TypeError, ValueError) as exc:  # ModelLimitError is a ValueError
            self.message = f"Fit refused: {exc}. The picture is as it was."
            return False
        assert self.solution is not None
        self.message = ""
        self._redraw(replace(self.solution, fit=fit))
        return True
