"""render_final: the RenderEngine's render() (F12, ``blender -b``, ``bpy.ops.render.render``).

Checks memory before anything is allocated, syncs and builds the scene once, then renders
each view (stereo, multiview) over the render border's pixels into its own view of Blender's
render result, with progress, stats and Esc. Nothing escapes: errors become reports and a
black image. Returns the outcomes (outcome.RenderOutcomes).
"""

import sys
import traceback

import bpy
import numpy as np

from .. import sync
from ..sync.errors import SyncError
from . import result as render_result
from . import session
from .core import CoreMissingError
from .outcome import RenderOutcome, RenderOutcomes, rgba_alpha, rgba_to_rgb
from .settings import RenderFrame, RenderSettings, check_render_memory, render_views
from .stats import console_progress_line, progress_fraction, stats_line

MAX_WARNING_REPORTS = 25  # more sync warnings than this are summarised in one line


def render_final(engine, depsgraph):
    """RenderEngine.render for one view layer: never raises; errors become reports and a black
    image. Returns RenderOutcomes with an outcome per view of ``depsgraph.view_layer``.

    The scene is synced and built once; each multiview eye is then rendered with its own
    camera into its own view of the render result, covering the render border's pixels only.
    """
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
        return RenderOutcomes.of_view_layer([outcome])

    prepared, error_message = None, ""
    engine.update_stats("", "Dial | Syncing scene")
    try:
        settings = session.resolve_halt_condition(settings, not background, warn)
        prepared = session.prepare_scene(depsgraph, settings, frame, engine.test_break, warn)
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
                render_result.write_render_result(result, outcome.image, outcome.alpha, outcome.techniques)
            except Exception as error:  # nothing may escape render()
                if not outcome.error:
                    outcome.error = failed(error)
            engine.end_result(result)
        outcomes.append(outcome)
    report_warning(None)
    return RenderOutcomes.of_view_layer(outcomes)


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
        engine.update_progress(progress_fraction(stats, settings.replace(passes=shown_max)))
        if background:
            print(console_progress_line(stats, shown_max), flush=True)

    def on_image(rgba, _stats):
        render_result.write_render_result(result, rgba_to_rgb(rgba), rgba_alpha(rgba) if with_alpha else None)
        engine.update_result(result)

    outcome = session.render_view(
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


USER_FACING_ERRORS = (SyncError, CoreMissingError)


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
