"""Dial: a physically based progressive renderer for Blender (Rust core, ``dial_core``).

Installed either as a Blender extension (``bl_ext.<repository>.dial``) or as the Python
package ``dial`` (``pip install -e .``, which also provides the ``dial`` command line).
Only relative imports inside this package.
"""

import bpy

from . import properties, ui
from .engine import final, outcome, result

# Legacy add-on metadata (Blender 4.2+ reads blender_manifest.toml instead).
bl_info = {
    "name": "Dial",
    "description": "Physically based progressive renderer with a Rust core",
    "author": "Dial developers",
    "version": (0, 1, 0),
    "blender": (4, 2, 0),
    "category": "Render",
}


class DialRenderEngine(bpy.types.RenderEngine):
    bl_idname = "DIAL"
    bl_label = "Dial"
    bl_use_preview = False
    bl_use_postprocess = True
    bl_use_shading_nodes_custom = False  # keep Cycles' shader nodes (Principled, ...) available
    bl_use_eevee_viewport = True  # Material Preview shading uses EEVEE

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)

    def render(self, depsgraph):
        # The outcomes go to the record_outcomes() block that called bpy.ops.render.render, if any.
        outcome.record(final.render_final(self, depsgraph))

    def update_render_passes(self, scene=None, renderlayer=None):
        result.register_render_passes(self, scene, renderlayer)


def is_registered():
    return bool(getattr(DialRenderEngine, "is_registered", False))


def register():
    properties.register()
    bpy.utils.register_class(DialRenderEngine)
    ui.register()


def unregister():
    ui.unregister()
    bpy.utils.unregister_class(DialRenderEngine)
    properties.unregister()
