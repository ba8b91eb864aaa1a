"""Dial's settings stored in .blend files: ``scene.dial`` and ``material.dial``."""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty

# (identifier passed to dial_core.Session, UI name, tooltip).
# To add an integrator, append a row here; the CLI's --integrator choices follow this table.
INTEGRATORS = (
    ("path", "Path Tracing (reference)", "Unbiased unidirectional path tracing, the reference solution"),
)

INTEGRATOR_IDS = tuple(identifier for identifier, _name, _description in INTEGRATORS)

# Used when a render in background mode has neither a pass nor a time limit.
BACKGROUND_FALLBACK_PASSES = 64


class DialSceneSettings(bpy.types.PropertyGroup):
    integrator: EnumProperty(
        name="Integrator",
        description="Light transport algorithm",
        items=INTEGRATORS,
        default=INTEGRATOR_IDS[0],
    )
    passes: IntProperty(
        name="Passes",
        description="Number of progressive passes to render; 0 renders until stopped or the time limit",
        default=64,
        min=0,
        soft_max=4096,
    )
    time_limit: FloatProperty(
        name="Time Limit",
        description="Stop after this many seconds; 0 means no time limit",
        default=0.0,
        min=0.0,
        subtype='TIME_ABSOLUTE',
        unit='TIME_ABSOLUTE',
    )
    seed: IntProperty(
        name="Seed",
        description="Seed of the random number generator",
        default=0,
        min=0,
    )
    max_bounces: IntProperty(
        name="Max Bounces",
        description="Maximum number of scattering events along a light path",
        default=12,
        min=0,
        soft_max=128,
        max=1024,
    )


class DialMaterialSettings(bpy.types.PropertyGroup):
    dispersion_abbe: FloatProperty(
        name="Abbe Number",
        description="Dispersion of refracting layers as an Abbe number (lower disperses more); 0 means no dispersion",
        default=0.0,
        min=0.0,
        soft_max=100.0,
    )


classes = (
    DialSceneSettings,
    DialMaterialSettings,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.dial = PointerProperty(type=DialSceneSettings)
    bpy.types.Material.dial = PointerProperty(type=DialMaterialSettings)


def unregister():
    del bpy.types.Material.dial
    del bpy.types.Scene.dial
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
