"""A render's session: sync the depsgraph and build the core scene (stoppable), run passes
until a halt condition or Esc, and turn the session's image into a RenderOutcome.
``render_scene`` is this path without a RenderEngine (the tests' and benchmarks' pixels)."""

import threading
import time

import bpy
import numpy as np

from .. import sync
from ..properties import BACKGROUND_FALLBACK_PASSES, TECHNIQUE_PASSES
from .core import import_core
from .outcome import RenderOutcome, rgba_alpha, rgba_to_rgb
from .settings import RenderFrame, RenderSettings
from .stats import stat

# A render without a pass limit runs until Esc; dial_core wants some halt condition, so
# "unlimited" is a pass count nobody waits for.
UNLIMITED_PASSES = 1 << 30

POLL_SECONDS = 0.02  # how often the session's stats are read
IMAGE_UPDATE_SECONDS = 0.25  # the interactive render result is refreshed at most this often


def build_core_scene(data, specular_threshold=None):
    """SceneData -> dial_core.Scene (``specular_threshold`` None: the core's)."""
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
        uv_maps=geometry.uv_maps,
        color_attributes=geometry.attributes,
        tangents=geometry.tangents,
        images=data.images,
        environment=data.environment,
        instanced_meshes=geometry.instanced_meshes,
    )


def build_core_scene_stoppable(data, specular_threshold=None, should_stop=None):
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
            if stat(stats, "passes") > shown_passes:
                shown_passes = stat(stats, "passes")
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
    if on_progress is not None and stat(stats, "passes") > shown_passes:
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
    return settings.replace(passes=BACKGROUND_FALLBACK_PASSES)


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
        passes=int(stat(stats, "passes")),
        elapsed=float(stat(stats, "elapsed", 0.0)),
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
