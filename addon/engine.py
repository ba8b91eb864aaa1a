"""Final renders: sync the depsgraph, run a dial_core session, fill Blender's render result.

The same path serves F12, ``bpy.ops.render.render()`` in background mode (the CLI) and
code that wants pixels without a RenderEngine (``render_scene`` / ``render_scene_to_array``).
"""

import sys
import threading
import time
import traceback
from dataclasses import dataclass, field, replace

import bpy
import numpy as np

from . import sync
from .properties import BACKGROUND_FALLBACK_PASSES, DEFAULT_INTEGRATOR, TECHNIQUE_PASSES

# A render without a pass limit runs until Esc; dial_core wants some halt condition, so
# "unlimited" is a pass count nobody waits for.
UNLIMITED_PASSES = 1 << 30

POLL_SECONDS = 0.02  # how often the session's stats are read
IMAGE_UPDATE_SECONDS = 0.25  # the interactive render result is refreshed at most this often
MAX_WARNING_REPORTS = 25  # more sync warnings than this are summarised in one line


@dataclass
class RenderSettings:
    integrator: str = DEFAULT_INTEGRATOR
    passes: int = 64
    time_limit: float = 0.0
    seed: int = 0
    max_bounces: int = 12
    threads: int = 0  # 0: all cores
    # Light transport of the dial integrator (ignored by path); the paper's defaults.
    vpl_paths: int = 16
    photons: int = 100_000
    clamp_distance: float = 0.1  # fraction of the scene's bounding radius
    bias_compensation: bool = False
    culling: bool = True
    projection_maps: bool = True
    indirect_caustic_depth: int = 0  # 0: off
    noise_target: float = 0.0  # stop when the noise estimate (relative MSE) is below; 0: none
    specular_threshold: float = 0.2  # κ above it is specular (a scene setting in the core)
    technique_passes: bool = False  # a render pass per technique (dial only)

    @classmethod
    def from_scene(cls, scene):
        dial = scene.dial
        threads = scene.render.threads if scene.render.threads_mode == "FIXED" else 0
        return cls(
            integrator=dial.integrator,
            passes=int(dial.passes),
            time_limit=float(dial.time_limit),
            seed=int(dial.seed),
            max_bounces=int(dial.max_bounces),
            threads=int(threads),
            vpl_paths=int(dial.vpl_paths),
            photons=int(dial.photons),
            clamp_distance=float(dial.clamp_distance),
            bias_compensation=bool(dial.bias_compensation),
            culling=bool(dial.culling),
            projection_maps=bool(dial.projection_maps),
            indirect_caustic_depth=int(dial.indirect_caustic_depth),
            noise_target=float(dial.noise_target),
            specular_threshold=float(dial.specular_threshold),
            technique_passes=uses_technique_passes(scene),
        )

    def session_arguments(self):
        """Keyword arguments of dial_core.Session after (scene, width, height), max_passes aside."""
        return dict(
            integrator=self.integrator,
            seed=self.seed,
            time_limit=self.time_limit,
            threads=self.threads,
            max_bounces=self.max_bounces,
            vpl_paths=self.vpl_paths,
            photons=self.photons,
            clamp_distance=self.clamp_distance,
            bias_compensation=self.bias_compensation,
            culling=self.culling,
            projection_maps=self.projection_maps,
            indirect_caustic_depth=self.indirect_caustic_depth,
            noise_target=self.noise_target,
            technique_passes=self.technique_passes and self.integrator == "dial",
        )

    def has_halt_condition(self):
        return self.passes > 0 or self.time_limit > 0.0 or self.noise_target > 0.0


@dataclass
class RenderOutcome:
    """The result of one render: the image and what happened on the way."""

    image: np.ndarray  # float32 (H, W, 3), linear scene-referred RGB, top row first
    # float32 (H, W) coverage with Film > Transparent, else None (every pixel opaque)
    alpha: np.ndarray = None
    passes: int = 0
    elapsed: float = 0.0
    stats: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    error: str = ""
    cancelled: bool = False
    view_layer: str = ""
    view: str = ""  # the multiview eye ("left", "right"), "" without multiview
    # With technique passes: {dial_core technique name: float32 (H, W, 3)}, like ``image``.
    techniques: dict = field(default_factory=dict)


def uses_technique_passes(scene):
    """Whether renders of ``scene`` have Dial's per-technique passes (the dial integrator only)."""
    dial = scene.dial
    return bool(dial.technique_passes) and dial.integrator == "dial"


# The most recent outcomes of final renders through the RenderEngine: in background mode
# Blender's "Render Result" has no readable pixels, so the CLI takes the image from here.
last_outcome = None
outcomes_by_view_layer = {}  # view layer name -> its outcome (the first view's with multiview)
outcomes_by_view = {}  # (view layer name, view name) -> outcome; view "" without multiview


def render_resolution(scene):
    """Render size in pixels, resolution percentage applied (as Blender computes it)."""
    render = scene.render
    percentage = render.resolution_percentage
    width = max(1, render.resolution_x * percentage // 100)
    height = max(1, render.resolution_y * percentage // 100)
    return width, height


@dataclass
class RenderFrame:
    """The pixels a render covers: Blender's frame, or with a render border the window of it
    that Blender's render result holds (x, y_top: its top-left pixel, y from the top)."""

    full_width: int
    full_height: int
    x: int
    y_top: int
    width: int
    height: int

    @classmethod
    def from_scene(cls, scene):
        full_width, full_height = render_resolution(scene)
        render = scene.render
        if not render.use_border:
            return cls(full_width, full_height, 0, 0, full_width, full_height)
        # Blender's own rounding of the border to pixels (the render result's size).
        x0, x1 = (int(f * full_width) for f in (render.border_min_x, render.border_max_x))
        y0, y1 = (int(f * full_height) for f in (render.border_min_y, render.border_max_y))
        x0, y0 = min(max(x0, 0), full_width - 1), min(max(y0, 0), full_height - 1)
        x1, y1 = min(max(x1, x0 + 1), full_width), min(max(y1, y0 + 1), full_height)
        return cls(full_width, full_height, x0, full_height - y1, x1 - x0, y1 - y0)

    def camera_border(self):
        """The camera dict's "border" (None for the full frame)."""
        if (self.width, self.height) == (self.full_width, self.full_height):
            return None
        return {"full_width": self.full_width, "full_height": self.full_height, "x": self.x, "y": self.y_top}


def render_views(scene):
    """The views a final render makes: [""] without multiview, else each eye or view in use."""
    render = scene.render
    if not render.use_multiview:
        return [""]
    names = [view.name for view in render.views if view.use]
    if render.views_format == "STEREO_3D":
        names = [name for name in names if name in ("left", "right")]
    return names or [""]


# Bytes per pixel Dial's Python side and Blender allocate for a final render besides the core's
# buffers: Blender's render result (RGBA float per view, RGB per technique pass), the outcome's
# RGB and alpha, and the flipped copy written into each pass.
HOST_BYTES_PER_PIXEL = 16 + 12 + 4 + 16
HOST_BYTES_PER_TECHNIQUE_PIXEL = 12 + 12 + 12


def check_render_memory(frame, settings, views=1):
    """Refuses, before anything is allocated, a render that would not fit in memory
    (dial_core.InvalidSettingsError naming the size needed)."""
    dial_core = import_core()
    techniques = settings.technique_passes and settings.integrator == "dial"
    per_pixel = HOST_BYTES_PER_PIXEL + (4 * HOST_BYTES_PER_TECHNIQUE_PIXEL if techniques else 0)
    host = frame.width * frame.height * per_pixel * max(views, 1)
    dial_core.check_memory(frame.width, frame.height, settings.integrator, techniques, host)


class CoreMissingError(RuntimeError):
    """dial_core cannot be imported."""


def import_core():
    try:
        import dial_core
    except ImportError as error:
        raise CoreMissingError(
            "Dial's core module dial_core is not installed (the add-on ships it as a wheel): " + str(error)
        ) from error
    return dial_core


def build_core_scene(data, specular_threshold=0.2):
    """SceneData -> dial_core.Scene."""
    dial_core = import_core()
    geometry = data.geometry
    return dial_core.Scene(
        geometry.positions,
        geometry.triangles,
        geometry.material_ids,
        data.materials,
        normals=geometry.normals if geometry.triangle_count else None,
        lights=data.lights,
        world=data.world,
        camera=data.camera,
        specular_threshold=specular_threshold,
        transparent_background=bool(getattr(data, "transparent_background", False)),
    )


def build_core_scene_stoppable(data, specular_threshold=0.2, should_stop=None):
    """build_core_scene on a helper thread (the core releases the GIL while it builds the BVH),
    asking ``should_stop()`` every POLL_SECONDS: on True it returns None at once and leaves
    the build to finish and be dropped in the background, so Esc during the BVH build of a
    large scene does not wait for it. Errors of the build are raised here."""
    if should_stop is None:
        return build_core_scene(data, specular_threshold)
    outcome = {}

    def build():
        try:
            outcome["scene"] = build_core_scene(data, specular_threshold)
        except BaseException as error:  # re-raised on the caller's thread
            outcome["error"] = error

    worker = threading.Thread(target=build, name="dial-scene-build", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(POLL_SECONDS)
        if worker.is_alive() and should_stop():
            return None
    if "error" in outcome:
        raise outcome["error"]
    return outcome["scene"]


def _stat(stats, key, default=0):
    value = stats.get(key, default)
    return default if value is None else value


def run_session(
    core_scene, width, height, settings, on_progress=None, on_image=None, should_stop=None, techniques=None
):
    """Render passes until a halt condition or ``should_stop()``; returns (rgba, stats, cancelled).

    ``on_progress(stats)`` is called whenever the pass count rises; ``on_image(rgba, stats)``
    at most every IMAGE_UPDATE_SECONDS while rendering (the final image is returned instead).
    With ``settings.technique_passes`` (dial), the dict ``techniques`` (when given) receives
    each technique's final image: {name: float32 (H, W, 4)}.
    """
    dial_core = import_core()
    passes = settings.passes if settings.passes > 0 else (0 if settings.time_limit > 0.0 else UNLIMITED_PASSES)
    arguments = settings.session_arguments()
    session = dial_core.Session(core_scene, width, height, max_passes=passes, **arguments)
    shown_passes = 0
    last_image_time = time.monotonic()
    cancelled = False
    session.start()
    try:
        while True:
            # Returns as soon as the session ends, so a short render is not padded by the poll.
            session.wait(POLL_SECONDS)
            stats = session.stats()
            if _stat(stats, "passes") > shown_passes:
                shown_passes = _stat(stats, "passes")
                if on_progress is not None:
                    on_progress(stats)
                now = time.monotonic()
                if on_image is not None and now - last_image_time >= IMAGE_UPDATE_SECONDS and stats.get("running"):
                    on_image(session.image(), stats)
                    last_image_time = now
            if not stats.get("running", False):
                break
            if should_stop is not None and should_stop():
                cancelled = True
                break
    finally:
        session.stop()
        session.wait()  # re-raises an error of the render thread
    stats = session.stats()
    if on_progress is not None and _stat(stats, "passes") > shown_passes:
        on_progress(stats)
    if techniques is not None and arguments["technique_passes"]:
        for name, _pass_name, _what in TECHNIQUE_PASSES:
            image = session.technique_image(name)
            if image is not None:
                techniques[name] = image
    return session.image(), stats, cancelled


def resolve_halt_condition(settings, can_be_stopped, warn):
    """Settings with a halt condition: a render nobody can stop gets a fallback pass count."""
    if settings.has_halt_condition() or can_be_stopped:
        return settings
    warn(
        f"Neither a pass count nor a time limit is set and this render cannot be stopped: "
        f"rendering {BACKGROUND_FALLBACK_PASSES} passes"
    )
    return replace(settings, passes=BACKGROUND_FALLBACK_PASSES)


def prepare_scene(depsgraph, settings, frame, should_stop=None, warn=None):
    """Sync ``depsgraph`` and build its core scene for ``frame``: (core scene, camera dict,
    whether the image has alpha), or None when ``should_stop()`` turned True first."""
    try:
        data = sync.sync_depsgraph(depsgraph, should_stop)
    except sync.SyncCancelled:
        return None
    for message in data.warnings:
        if warn is not None:
            warn(message)
    border = frame.camera_border()
    if border is not None:
        data.camera = dict(data.camera, border=border)
    core_scene = build_core_scene_stoppable(data, settings.specular_threshold, should_stop)
    if core_scene is None:
        return None
    return core_scene, data.camera, bool(core_scene.has_alpha)


def render_view(
    core_scene, frame, settings, with_alpha, view_layer="", view="", on_progress=None, on_image=None, should_stop=None
):
    """Render one view of a built scene; returns its RenderOutcome (warnings left to the caller).
    ``with_alpha``: the outcome keeps the image's alpha (Film Transparent, holdouts)."""
    techniques = {}
    rgba, stats, cancelled = run_session(
        core_scene, frame.width, frame.height, settings, on_progress, on_image, should_stop, techniques=techniques
    )
    return RenderOutcome(
        image=rgba_to_rgb(rgba),
        alpha=rgba_alpha(rgba) if with_alpha else None,
        passes=int(_stat(stats, "passes")),
        elapsed=float(_stat(stats, "elapsed", 0.0)),
        stats=dict(stats),
        cancelled=cancelled,
        view_layer=view_layer,
        view=view,
        techniques={name: rgba_to_rgb(image) for name, image in techniques.items()},
    )


def render_scene(
    depsgraph,
    settings=None,
    width=None,
    height=None,
    on_progress=None,
    on_image=None,
    should_stop=None,
    on_warning=None,
):
    """Sync ``depsgraph`` and render it; returns a RenderOutcome. Exceptions propagate.

    Without ``width`` and ``height`` the scene's resolution and render border apply; with
    them, the whole frame at that size.
    """
    scene = depsgraph.scene
    if settings is None:
        settings = RenderSettings.from_scene(scene)
    if width is None or height is None:
        frame = RenderFrame.from_scene(scene)
    else:
        frame = RenderFrame(width, height, 0, 0, width, height)
    warnings = []

    def warn(message):
        warnings.append(message)
        if on_warning is not None:
            on_warning(message)

    can_be_stopped = should_stop is not None and not bpy.app.background
    settings = resolve_halt_condition(settings, can_be_stopped, warn)
    prepared = prepare_scene(depsgraph, settings, frame, should_stop, warn)
    if prepared is None:
        return RenderOutcome(
            image=np.zeros((frame.height, frame.width, 3), dtype=np.float32),
            warnings=warnings,
            cancelled=True,
            view_layer=depsgraph.view_layer.name,
        )
    core_scene, _camera, with_alpha = prepared
    outcome = render_view(
        core_scene, frame, settings, with_alpha, depsgraph.view_layer.name, "", on_progress, on_image, should_stop
    )
    outcome.warnings = warnings
    return outcome


def render_scene_to_array(depsgraph, settings=None, width=None, height=None, on_progress=None):
    """Render without a RenderEngine: float32 (H, W, 3) linear RGB, top row first."""
    return render_scene(depsgraph, settings, width, height, on_progress=on_progress).image


def rgba_to_rgb(rgba):
    image = np.asarray(rgba, dtype=np.float32)[..., :3]
    return np.ascontiguousarray(np.nan_to_num(image, nan=0.0, posinf=0.0, neginf=0.0))


def rgba_alpha(rgba):
    alpha = np.asarray(rgba, dtype=np.float32)[..., 3]
    return np.ascontiguousarray(np.clip(np.nan_to_num(alpha, nan=1.0), 0.0, 1.0))


# ---------------------------------------------------------------------------
# The RenderEngine side


# The dial integrator's techniques in stats()["techniques"]: (key of its seconds, key of its
# "ran" flag or None when it always runs, label in the stats line).
TECHNIQUE_TIMES = (
    ("eye_paths", None, "eye"),
    ("vpl", None, "VPL"),
    ("caustic", "caustics_ran", "caustic"),
    ("bias_compensation", "bias_compensation_ran", "bias comp."),
)


def technique_shares(stats):
    """[(label, fraction)] of the techniques that ran, largest first (the paper's Figure 11).

    The fractions are of the time all techniques took (the pass time without the film
    update), so they add up to 1. Empty for the path integrator (no techniques timed).
    """
    times = stats.get("techniques") or {}
    ran = []
    for key, flag, label in TECHNIQUE_TIMES:
        seconds = float(times.get(key) or 0.0)
        if seconds > 0.0 and (flag is None or times.get(flag)):
            ran.append((label, seconds))
    total = sum(seconds for _label, seconds in ran)
    if total <= 0.0:
        return []
    return sorted(((label, seconds / total) for label, seconds in ran), key=lambda item: -item[1])


def dial_stats_parts(stats):
    """The dial-only parts of the stats line: technique shares and VPLs kept per pass."""
    shares = technique_shares(stats)
    if not shares:
        return []
    parts = [" ".join(f"{label} {fraction:.0%}" for label, fraction in shares)]
    kept = stats.get("vpls_kept_per_pass")
    if kept is not None:
        parts.append(f"{float(kept):.0f} VPLs")
    return parts


def stats_line(stats, max_passes):
    passes = int(_stat(stats, "passes"))
    seconds = float(_stat(stats, "seconds_per_pass", 0.0))
    mrays = float(_stat(stats, "rays_per_second", 0.0)) / 1e6
    of = f"/{max_passes}" if max_passes > 0 else ""
    parts = ["Dial", f"Pass {passes}{of}", f"{seconds:.2f} s/pass", f"{mrays:.1f} M rays/s"] + noise_parts(stats)
    return " | ".join(parts + dial_stats_parts(stats))


def console_progress_line(stats, max_passes):
    passes = int(_stat(stats, "passes"))
    seconds = float(_stat(stats, "seconds_per_pass", 0.0))
    mrays = float(_stat(stats, "rays_per_second", 0.0)) / 1e6
    of = f"/{max_passes}" if max_passes > 0 else ""
    line = f"Dial: pass {passes}{of} {seconds:.2f} s/pass {mrays:.1f} Mrays/s"
    return " | ".join([line] + noise_parts(stats) + dial_stats_parts(stats))


def noise_parts(stats):
    """The film's noise estimate (squared error relative to the image's mean square), once known."""
    noise = stats.get("noise")
    return [f"noise {noise:.1e}"] if noise is not None else []


def progress_fraction(stats, settings):
    if settings.passes > 0:
        return min(_stat(stats, "passes") / settings.passes, 1.0)
    if settings.time_limit > 0.0:
        return min(float(_stat(stats, "elapsed", 0.0)) / settings.time_limit, 1.0)
    return 0.0


def write_render_result(result, rgb, alpha=None, techniques=None):
    """Write a top-row-first RGB image into the Combined pass (Blender's row 0 is the bottom).

    ``rgb`` covers the result (the render border's pixels when there is one). ``alpha``
    (H, W) goes into Combined's alpha (1 without it). ``techniques`` ({dial_core technique
    name: RGB image}) go into the passes update_render_passes registered ("Dial Direct", ...).
    """
    passes = result.layers[0].passes
    _write_pass(passes["Combined"], result, rgb, channels=4, alpha=alpha)
    for name, pass_name, _what in TECHNIQUE_PASSES:
        if techniques and name in techniques:
            render_pass = _find_pass(passes, pass_name)
            if render_pass is not None:
                _write_pass(render_pass, result, techniques[name], channels=render_pass.channels)


def _find_pass(passes, name):
    try:
        return passes[name]
    except KeyError:  # not registered (technique passes were switched on during the render)
        return None


def _write_pass(render_pass, result, rgb, channels, alpha=None):
    width, height = result.resolution_x, result.resolution_y
    region = rgb[::-1][:height, :width, :3]
    image = np.zeros((height, width, channels), dtype=np.float32)
    image[: region.shape[0], : region.shape[1], :3] = region
    if channels == 4:
        image[..., 3] = 1.0
        if alpha is not None:
            coverage = alpha[::-1][:height, :width]
            image[: coverage.shape[0], : coverage.shape[1], 3] = coverage
    image = np.nan_to_num(image, nan=0.0, posinf=0.0, neginf=0.0)
    render_pass.rect.foreach_set(image.reshape(-1))


def register_render_passes(engine, scene, view_layer):
    """RenderEngine.update_render_passes: Combined, plus a pass per technique when asked for.

    Combined must be registered too, or the compositor's Render Layers node loses its Image.
    """
    engine.register_pass(scene, view_layer, "Combined", 4, "RGBA", "COLOR")
    if scene is not None and getattr(scene, "dial", None) is not None and uses_technique_passes(scene):
        for _name, pass_name, _what in TECHNIQUE_PASSES:
            engine.register_pass(scene, view_layer, pass_name, 3, "RGB", "COLOR")


def render_final(engine, depsgraph):
    """RenderEngine.render: never raises; errors become reports and a black image.

    The scene is synced and built once; each multiview eye is then rendered with its own
    camera into its own view of the render result, covering the render border's pixels only.
    """
    global last_outcome
    scene = depsgraph.scene
    layer_name = depsgraph.view_layer.name
    frame = RenderFrame.from_scene(scene)
    settings = RenderSettings.from_scene(scene)
    views = render_views(scene)
    background = bpy.app.background
    report_warning = _warning_reporter(engine)
    warnings = []

    def warn(message):
        warnings.append(message)
        report_warning(message)

    def failed(error):
        message = _error_message(error)
        engine.report({"ERROR"}, message)
        if not _is_user_facing(error):
            traceback.print_exc()  # a bug: the traceback goes to the console
        return message

    try:
        check_render_memory(frame, settings, len(views))
    except Exception as error:  # refused before Blender or Dial allocate the image
        outcome = RenderOutcome(image=np.zeros((0, 0, 3), dtype=np.float32), error=failed(error), view_layer=layer_name)
        last_outcome = outcomes_by_view_layer[layer_name] = outcomes_by_view[(layer_name, "")] = outcome
        return

    prepared, error_message = None, ""
    engine.update_stats("", "Dial | Syncing scene")
    try:
        settings = resolve_halt_condition(settings, not background, warn)
        prepared = prepare_scene(depsgraph, settings, frame, engine.test_break, warn)
    except Exception as error:
        error_message = failed(error)
    outcomes = []
    for view in views:
        stopped = prepared is None or any(o.cancelled for o in outcomes)  # Esc: the views left stay black
        outcome = RenderOutcome(
            image=np.zeros((frame.height, frame.width, 3), dtype=np.float32),
            warnings=warnings,
            error=error_message,
            cancelled=stopped and not error_message,
            view_layer=layer_name,
            view=view,
        )
        result = engine.begin_result(0, 0, frame.full_width, frame.full_height, layer=layer_name, view=view)
        try:
            if not stopped and not error_message:
                outcome = _render_final_view(engine, depsgraph, prepared, frame, settings, view, result)
                outcome.warnings = warnings
        except Exception as error:
            outcome.error = error_message = failed(error)
        finally:
            try:
                write_render_result(result, outcome.image, outcome.alpha, outcome.techniques)
            except Exception as error:  # nothing may escape render()
                if not outcome.error:
                    outcome.error = failed(error)
            engine.end_result(result)
        outcomes.append(outcome)
    report_warning(None)
    last_outcome = outcomes[0]
    outcomes_by_view_layer[layer_name] = outcomes[0]
    for outcome in outcomes:
        outcomes_by_view[(layer_name, outcome.view)] = outcome


def _render_final_view(engine, depsgraph, prepared, frame, settings, view, result):
    """One view of render_final: progress, interactive refreshes and the console line."""
    core_scene, camera, with_alpha = prepared
    background = bpy.app.background
    if view:
        engine.active_view_set(view)
        camera_object = depsgraph.scene.camera
        matrix = engine.camera_model_matrix(camera_object, use_spherical_stereo=False)
        shift_x = engine.camera_shift_x(camera_object, use_spherical_stereo=False)
        core_scene = core_scene.with_camera(sync.camera_for_view(camera, matrix, shift_x))
    shown_max = settings.passes  # 0: until Esc (a render that cannot be stopped has a pass count by now)
    label = f"Dial | View {view}" if view else "Dial"

    def on_progress(stats):
        engine.update_stats("", stats_line(stats, shown_max).replace("Dial", label, 1))
        engine.update_progress(progress_fraction(stats, replace(settings, passes=shown_max)))
        if background:
            print(console_progress_line(stats, shown_max), flush=True)

    def on_image(rgba, _stats):
        write_render_result(result, rgba_to_rgb(rgba), rgba_alpha(rgba) if with_alpha else None)
        engine.update_result(result)

    outcome = render_view(
        core_scene,
        frame,
        settings,
        with_alpha,
        depsgraph.view_layer.name,
        view,
        on_progress,
        None if background else on_image,
        engine.test_break,
    )
    if background:
        state = "cancelled" if outcome.cancelled else "done"
        which = f" view {view}" if view else ""
        print(f"Dial: {state}{which}: {outcome.passes} passes in {outcome.elapsed:.2f} s", flush=True)
    return outcome


def _warning_reporter(engine):
    """report(message) puts a warning in Blender's report, the first MAX_WARNING_REPORTS of
    them; report(None) then summarises the rest in one line."""
    count = 0

    def report(message):
        nonlocal count
        if message is None:
            if count > MAX_WARNING_REPORTS:
                engine.report({"WARNING"}, f"... and {count - MAX_WARNING_REPORTS} more warnings")
            return
        count += 1
        if count <= MAX_WARNING_REPORTS:
            engine.report({"WARNING"}, message)  # Blender prints reports in background mode

    return report


USER_FACING_ERRORS = (sync.SyncError, CoreMissingError)


def _is_user_facing(error):
    """Errors whose message says it all (bad scene data, settings): no traceback needed."""
    if isinstance(error, USER_FACING_ERRORS):
        return True
    dial_core = sys.modules.get("dial_core")
    return dial_core is not None and isinstance(error, getattr(dial_core, "DialError", ()))


def _error_message(error):
    if isinstance(error, USER_FACING_ERRORS):
        return str(error)
    return f"Dial: {type(error).__name__}: {error}"
