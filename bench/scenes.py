"""Opening a benchmark scene and rendering it with Dial or Cycles, timed the same way.

Every render here is timed as the user waits for it: from the start of the render call to
the finished image, scene export and acceleration structure included (Dial: sync, BVH and
passes; Cycles: its own sync, BVH and samples). Reading the image back is not timed.
"""

import pathlib
import sys
import time
from dataclasses import dataclass, field

import bpy
import numpy as np

REPO = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))
from cycles_reference import render_cycles_timed  # noqa: E402  (the cross-check's fair settings)

BOUNCES = 12  # Dial's default; Cycles gets the same limits


@dataclass
class Render:
    renderer: str  # "dial", "path" or "cycles"
    budget: int  # passes (Dial) or samples (Cycles)
    seconds: float  # wall time of the render itself
    image: np.ndarray  # float32 (H, W, 3), linear, top row first
    stats: dict = field(default_factory=dict)


def open_scene(path, size):
    ensure_dial()  # before loading, so the file's render engine DIAL exists
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    scene.render.resolution_x = size
    scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.use_border = False
    return scene


def ensure_dial():
    import dial

    if not dial.is_registered():
        dial.register()


def render_dial(integrator, passes, seed, size, **dial_settings):
    """A fresh Dial render of the open scene with `passes` passes (defaults unless given)."""
    ensure_dial()
    from dial.engine import session
    from dial.engine.settings import RenderSettings

    depsgraph = bpy.context.evaluated_depsgraph_get()
    settings = RenderSettings(integrator=integrator, passes=passes, seed=seed, max_bounces=BOUNCES, **dial_settings)
    start = time.perf_counter()
    outcome = session.render_scene(depsgraph, settings, size, size)
    seconds = time.perf_counter() - start
    return Render(integrator, passes, seconds, outcome.image, dict(outcome.stats))


def render_cycles(samples, seed, size, threads=2):
    """A fresh Cycles render of the open scene (CPU, the cross-check's fair settings)."""
    image, seconds = render_cycles_timed(bpy.context.scene, samples, seed, BOUNCES, threads)
    return Render("cycles", samples, seconds, image)


def render(renderer, budget, seed, size, **dial_settings):
    """`renderer`: "dial", "path", "cycles", or "dial_compensated" (dial with bias
    compensation, for references of scenes `path` cannot converge in the time)."""
    if renderer == "cycles":
        return render_cycles(budget, seed, size)
    if renderer == "dial_compensated":
        return render_dial("dial", budget, seed, size, bias_compensation=True, **dial_settings)
    return render_dial(renderer, budget, seed, size, **dial_settings)
