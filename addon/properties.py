"""Dial's settings stored in .blend files: ``scene.dial`` and ``material.dial``."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

# (identifier passed to dial_core.Session, UI name, tooltip, number).
# To add an integrator, add a row here; the CLI's --integrator choices follow this table.
# The number is what a .blend file stores for the choice: never change or reuse one (files
# that store 0 chose "path", files that store 1 chose "dial").
INTEGRATORS = (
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
DEFAULT_INTEGRATOR = "dial"

# Layers with a specularity κ above this are specular (the paper's default 0.2).
KAPPA_THRESHOLD = 0.2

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


class DialSceneSettings(bpy.types.PropertyGroup):
    integrator: EnumProperty(
        name="Integrator",
        description="Light transport algorithm",
        items=INTEGRATORS,
        default=DEFAULT_INTEGRATOR,
        update=_update_render_passes,
    )
    passes: IntProperty(
        name="Passes",
        description="Number of progressive passes to render; 0 renders until stopped or the time limit",
        default=64,
        min=0,
        soft_max=4096,
    )
    noise_target: FloatProperty(
        name="Noise Target",
        description=(
            "Stop once the estimated noise, the image's squared error relative to its mean square "
            "(from the difference of even and odd passes), is below this; 0 = no target. The "
            "estimate measures noise, not the small bias of the Dial integrator's approximations"
        ),
        default=0.0,
        min=0.0,
        soft_max=0.1,
        precision=4,
    )
    time_limit: FloatProperty(
        name="Time Limit",
        description="Stop after this many seconds; 0 means no time limit",
        default=0.0,
        min=0.0,
        subtype="TIME_ABSOLUTE",
        unit="TIME_ABSOLUTE",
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

    # --- Light transport of the dial integrator (the paper's defaults) ---------------------
    vpl_paths: IntProperty(
        name="VPL Paths",
        description="Light paths traced per pass to place virtual point lights (VPLs) in the scene",
        default=16,
        min=1,
        soft_max=256,
        max=1 << 20,
    )
    photons: IntProperty(
        name="Caustic Photons",
        description=(
            "Photons shot per pass from the primary VPLs towards specular surfaces for the caustic "
            "histograms; used only when the scene has specular surfaces. 0 disables caustics"
        ),
        default=100_000,
        min=0,
        soft_max=1_000_000,
        max=1 << 28,
        step=1000,
    )
    clamp_distance: FloatProperty(
        name="Clamp Distance",
        description=(
            "Geometry-term clamp between a surface and a VPL, as a fraction of the scene size (the radius "
            "of the scene's bounding sphere): closer than this, the geometry term is held at "
            "1/distance^2 to avoid bright splotches. 0 disables clamping"
        ),
        default=0.1,
        min=0.0,
        max=1.0,
        soft_max=0.1,
        precision=3,
        step=0.1,
    )
    bias_compensation: BoolProperty(
        name="Bias Compensation",
        description=(
            "Add back the light removed by the geometry-term clamp (Kollig and Keller's compensation): "
            "removes the darkening in corners at the cost of extra rays and noise"
        ),
        default=False,
    )
    culling: BoolProperty(
        name="Stochastic VPL Culling",
        description=(
            "Drop most of the VPLs that none of 256 sample points of the image can see (the kept "
            "ones are reweighted, so no bias): fewer shadow rays where light cannot reach the camera"
        ),
        default=True,
    )
    specular_threshold: FloatProperty(
        name="Specular Threshold",
        description=(
            "Layers with a glossiness κ above this are specular: seen through eye paths (specular "
            "gathering) and caustic photons; at or below it, lit by VPLs. Changes the time to a "
            "clean image, not the converged one (the paper's 0.2)"
        ),
        default=KAPPA_THRESHOLD,
        min=0.0,
        max=0.99,
    )
    indirect_caustic_depth: IntProperty(
        name="Indirect Caustics",
        description=(
            "Also send caustic photons from the VPLs of light paths up to this depth (caustics of "
            "indirect light, EDS+D+L). 0 (the paper's default) leaves them out: they add much noise "
            "for light most scenes barely show"
        ),
        default=0,
        min=0,
        max=16,
    )
    projection_maps: BoolProperty(
        name="Projection Maps",
        description="Aim caustic photons only at the directions of specular surfaces instead of the whole sphere",
        default=True,
    )

    # --- Render passes ------------------------------------------------------------------
    technique_passes: BoolProperty(
        name="Technique Passes",
        description=(
            "With the Dial integrator, add a render pass per light transport technique: "
            + ", ".join(f"{name} ({what.split(':')[0]})" for _id, name, what in TECHNIQUE_PASSES)
            + ". Their sum is the Combined pass"
        ),
        default=False,
        update=_update_render_passes,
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
