"""Dial's settings stored in .blend files: ``scene.dial`` and ``material.dial``.

The render settings of the core's Session are made from settings_table (their defaults and
limits read from dial_core when the add-on registers); the integrator, the specular threshold
and the material settings are written here."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

from . import settings_table
from .engine.core import import_core

# (identifier passed to dial_core.Session, UI name, tooltip, number).
# To add an integrator, add a row here; the CLI's --integrator choices follow this table.
# The number is what a .blend file stores for the choice: never change or reuse one (files
# that store 0 chose "path", files that store 1 chose "dial", 2 "auto").
INTEGRATORS = (
    (
        "auto",
        "Auto",
        "Dial's renderer where the scene needs it (mirrors or smooth glass, or much interreflection), "
        "path tracing where it is lit directly; the stats line says which it chose",
        2,
    ),
    (
        "dial",
        "Dial (progressive point-light GI)",
        "The paper's progressive renderer: emitters seen along eye paths, virtual point lights (VPLs) "
        "with stochastic culling, specular gathering and caustic photons",
        1,
    ),
    ("path", "Path Tracing (reference)", "Unbiased unidirectional path tracing, the reference solution", 0),
)

INTEGRATOR_IDS = tuple(row[0] for row in INTEGRATORS)
# The integrators that render Technique Passes: dial's techniques, and auto, which takes dial
# when they are asked for.
TECHNIQUE_INTEGRATORS = ("dial", "auto")
DEFAULT_INTEGRATOR = "auto"

# Render passes per technique of the dial integrator, in dial_core's order:
# (dial_core technique name, Blender pass name, path space it holds). Their sum is Combined.
TECHNIQUE_PASSES = (
    ("direct", "Dial Direct", "ES*L: emitters seen directly or through specular bounces only"),
    ("vpl", "Dial VPL", "EDL, EDD(S|D)*L: the VPLs gathered at directly visible surfaces"),
    ("specular", "Dial Specular Gathering", "ES+D(S|D)*L: VPLs and caustics gathered behind specular surfaces"),
    ("caustic", "Dial Caustic", "EDS(S|D)*L: caustic photons at directly visible surfaces"),
)

# Used when a render in background mode has neither a pass nor a time limit.
BACKGROUND_FALLBACK_PASSES = 64


def _update_render_passes(self, _context):
    """Which passes Dial registers depends on these settings: Blender asks again (compositor sockets)."""
    for view_layer in self.id_data.view_layers:
        view_layer.update_render_passes()


def _setting_property(row, info):
    """The scene property of a settings-table row: the core's default and limits (settings_table.limits)."""
    options = dict(name=row.label, description=settings_table.describe(row.tooltip, info))
    if row.updates_render_passes:
        options["update"] = _update_render_passes
    default = settings_table.default_value(info)
    if info["kind"] == "bool":
        return BoolProperty(default=default, **options)
    limits = settings_table.limits(info)
    from_core = sorted({"default", "min", "max"} & set(row.ui))
    if from_core:
        raise ValueError(f"settings_table's row {row.name!r}: {', '.join(from_core)} come from the core, not the row")
    options.update(default=default, min=limits.min, max=limits.max, **row.ui)
    return IntProperty(**options) if info["kind"] == "int" else FloatProperty(**options)


def scene_settings_class():
    """DialSceneSettings (scene.dial), made when the add-on registers: the integrator, a property
    per row of settings_table with the core's default and limits, the specular threshold."""
    annotations = {
        "integrator": EnumProperty(
            name="Integrator",
            description="Light transport algorithm",
            items=INTEGRATORS,
            default=DEFAULT_INTEGRATOR,
            update=_update_render_passes,
        )
    }
    core = settings_table.core_settings()
    for row in settings_table.property_rows():
        annotations[row.attr] = _setting_property(row, settings_table.core_info(row, core))
    # A setting of the core's Scene, not of its Session: its default is dial_core.SPECULAR_THRESHOLD.
    threshold = float(import_core().SPECULAR_THRESHOLD)
    annotations["specular_threshold"] = FloatProperty(
        name="Specular Threshold",
        description=(
            "Layers with a glossiness κ above this are specular: seen through eye paths (specular "
            "gathering) and caustic photons; at or below it, lit by VPLs. Changes the time to a "
            f"clean image, not the converged one (default {threshold:g}, the paper's)"
        ),
        default=threshold,
        min=0.0,
        max=0.99,
    )
    return type(
        "DialSceneSettings",
        (bpy.types.PropertyGroup,),
        {"__annotations__": annotations, "__module__": __name__},
    )


class DialMaterialSettings(bpy.types.PropertyGroup):
    dispersion_abbe: FloatProperty(
        name="Abbe Number",
        description=(
            "Dispersion of this material's refraction as an Abbe number V_d: the IOR is the index at 587.6 nm "
            "and varies with wavelength as a Cauchy fit with this Abbe number. Lower disperses more (crown "
            "glass about 60, dense flint about 25, 20 and below exaggerates); 0 means no dispersion. Dial "
            "exports 1/V_d, Blender's convention for a Dispersion input; a shader node's own Dispersion "
            "input, where Blender has one and it is above 0, takes precedence"
        ),
        default=0.0,
        min=0.0,
        soft_max=100.0,
    )


_registered = []  # the classes register() registered, for unregister()


def register():
    classes = (scene_settings_class(), DialMaterialSettings)
    for cls in classes:
        bpy.utils.register_class(cls)
    _registered[:] = classes
    bpy.types.Scene.dial = PointerProperty(type=classes[0])
    bpy.types.Material.dial = PointerProperty(type=DialMaterialSettings)


def unregister():
    del bpy.types.Material.dial
    del bpy.types.Scene.dial
    for cls in reversed(_registered):
        bpy.utils.unregister_class(cls)
    _registered.clear()
