"""Blender's render result, written: the Combined pass and a pass per technique (what Cycles
calls its output driver), and the passes the RenderEngine registers for them."""

import numpy as np

from ..properties import TECHNIQUE_PASSES
from .settings import uses_technique_passes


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
