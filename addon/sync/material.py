"""Blender materials -> Dial's layered materials.

Dial's core knows a material as an emission colour plus *components* (picked at random
with their constant weight, as a Mix Shader does) made of *layers*, listed top to bottom.
Each layer reflects or transmits with a glossiness kappa (0 = Lambertian, 1 = perfect
specular; a GGX microfacet lobe in between) and takes, of the mass the
layers above left, the fraction ``weight`` (times the dielectric Fresnel term at its
``ior`` when ``fresnel`` is set). Component weights add up to at most 1; what is missing
is absorbed.

This module follows the Surface input of the active Material Output (target All or
Cycles) and converts the node found there with the converter table ``SHADER_CONVERTERS``
(``bl_idname`` -> function). Reroutes, muted nodes and node groups are followed
(``nodes.py`` reads the graph; this module maps what it finds onto layers). An input that
image textures, attributes or maths drive is compiled into the material's texture program
(``texture.py``): the layer keeps the input's own value as its constant, and a binding
names the operation that sets it per shading point; Metallic and Mix Shader factors drive
component weights. Inputs linked to nodes Dial cannot evaluate (procedural textures, ...)
fall back to the socket's own value, with a warning naming the material and the input.
A textured emission (Emission Color or Strength, or a Mix Shader factor over an emission)
makes each triangle an emitter with the texture's mean power over it (the core's).

Roughness to glossiness (``kappa_from_roughness``): Dial's core gives a layer of glossiness
kappa a GGX lobe of width alpha^2 = (1 - kappa) / (410 kappa + 1) (rust/dial/src/material/ggx.rs),
and Blender's GGX width is alpha = roughness^2, so kappa = (1 - r^4) / (1 + 410 r^4): the lobe
Blender draws for that roughness, with the energy of multiple scattering given back as Cycles'
Multiscatter GGX does. Roughness 0 is a perfect mirror (kappa 1), 0.1 gives kappa 0.96, 0.2 0.60,
0.3 0.23; from 0.314 up kappa <= 0.2, the paper's diffuse class (0.5 gives 0.035); 1 the widest
lobe, alpha = 1 (kappa is kept at 1e-6 or more: kappa 0 is a Lambertian layer, which a rough
metal or rough glass is not). Below roughness 0.03 the core keeps alpha at 1e-3. The node's distribution (GGX or Multiscatter GGX, Beckmann,
Ashikhmin-Shirley) is not read: every rough layer is Multiscatter GGX.

| Blender node            | Dial layers (top to bottom)                                                     |
|-------------------------|---------------------------------------------------------------------------------|
| Principled BSDF         | component *metal*, weight = Metallic:                                           |
|                         |   [coat]?, reflect(kappa_r, Base Color)                                         |
|                         | component *dielectric*, weight = 1 - Metallic:                                  |
|                         |   [coat]?  reflect(kappa(Coat Roughness), white, ior = Coat IOR,                |
|                         |            weight = Coat Weight, fresnel) if Coat Weight > 0                    |
|                         |   [specular]? reflect(kappa_r, Specular Tint, ior = ior_s, fresnel)             |
|                         |            if Specular IOR Level > 0                                            |
|                         |   [transmission]? transmit(kappa_r, Base Color, ior = IOR,                      |
|                         |            weight = Transmission Weight) if Transmission Weight > 0             |
|                         |   diffuse  reflect(0, Base Color)                                               |
|                         | emission = Emission Color x Emission Strength                                   |
|                         | Alpha < 1: all of the above x Alpha, transparency 1 - Alpha                     |
| Diffuse BSDF            | reflect(0, Color)                                                               |
| Glossy BSDF             | reflect(kappa_r, Color)                                                         |
| Metallic BSDF           | reflect(kappa_r, Base Color)                                                    |
| Glass BSDF              | reflect(kappa_r, Color, IOR, fresnel), transmit(kappa_r, Color, IOR)            |
| Refraction BSDF         | transmit(kappa_r, Color, IOR)                                                   |
| Translucent BSDF        | transmit(0, Color, ior 1)                                                       |
| Transparent BSDF        | a grey Color c (white for cut-outs): transparency c, the rest absorbed;          |
|                         |   a coloured or textured Color: transmit(1, Color, ior 1) (straight through)    |
| Subsurface Scattering   | reflect(0, Color), with a warning (no subsurface transport)                     |
| Emission                | no layers, emission = Color x Strength                                          |
| Holdout                 | no layers, holdout 1: camera rays see nothing, the pixel's alpha drops          |
| Mix Shader              | components of both inputs, weights x (1 - Fac) and x Fac; emission mixed alike  |
| Add Shader              | components of both inputs, weights scaled to sum <= 1 (warning); emission added |
| anything else           | reflect(0, grey 0.8), with a warning (Toon, Hair, Sheen, Volume, ...)           |
| Dispersion (material)   | dispersion = 1/V_d: the Dispersion input of a Glass, Principled (Transmission   |
|                         |   Weight > 0) or Refraction BSDF where Blender has one and it is > 0, else      |
|                         |   1 / material.dial.dispersion_abbe (the Abbe number V_d; 0 = none); 0 when no  |
|                         |   layer refracts (transmit with ior != 1)                                       |

Specular IOR Level: Blender scales the normal-incidence reflectance F0 = ((IOR-1)/(IOR+1))^2
by 2 x level (0.5 leaves it unchanged, 0 removes the specular lobe). Dial converts the
scaled reflectance back to an index: ior_s = (1 + sqrt(F0')) / (1 - sqrt(F0')) with
F0' = min(2 x level x F0, 0.99). The refraction of the transmission layer keeps IOR itself.

Dispersion: Dial's core takes one inverse Abbe number 1/V_d per material (Blender's own
convention for its Dispersion input) and, for paths that meet it, replaces every layer's
``ior`` (the index at 587.6 nm) by a Cauchy fit with that Abbe number at the path's
wavelength (rust/dial/src/spectral.rs). Blender 5.0 has no Dispersion input on its BSDFs, so
there the material's Dial setting (Material Properties > Dial: Abbe Number) is what counts;
where a node has the input and it is above 0, the node wins. Mixing shaders of different
dispersions keeps the largest (with a warning). A material that refracts nowhere (no transmit
layer with ior != 1) is exported with dispersion 0, so it never costs spectral sampling.

Transparency (cut-outs: leaves, fences, decals): the share of the surface light crosses
unchanged, from Principled's Alpha and white or grey Transparent BSDFs mixed in (a Mix
Shader's factor, as Blender's glTF importer wires alpha, textured or not). The core lets rays
through that share of the surface, camera, shadow, VPL and photon rays alike
(rust/dial/src/material/cutout.rs); a coloured Transparent BSDF stays a straight-through
layer, which camera and path rays cross but shadow rays and VPLs' visibility do not.

A Normal Map on a BSDF's Normal input becomes the material's shading normal (one per
material), and so does a Bump node (its Height compiled like any input; the core
differentiates it along the surface).

Not represented (warned about when used): Coat Normal inputs (bump and
normal maps), Coat Tint, Sheen, Subsurface (treated as diffuse), Anisotropic, Thin Film.
Materials without a node tree use their viewport ``diffuse_color`` as a Lambertian colour.
"""

import math

from .image import ImageTable
from .nodes import (
    MAX_SHADER_DEPTH,
    active_output,
    active_surface_socket,
    find_source,
    input_is_linked,
    output_input_is_linked,
    uses_nodes,
)
from .texture import (
    GraphCompiler,
    Program,
    SurfaceInputs,
    Tex,
    add_colors,
    add_scalars,
    constant_of,
    material_input,
    scale_color,
)

# ---------------------------------------------------------------------------
# The material model handed to dial_core

DEFAULT_GREY = (0.8, 0.8, 0.8)
DEFAULT_MATERIAL_NAME = "Dial Default"


WIDEST_GLOSSY_KAPPA = 1e-6
GGX_WIDTH_SCALE = 410.0  # the core's ggx::WIDTH_SCALE


def kappa_from_roughness(roughness):
    """Dial's glossiness kappa for a Blender roughness (see the module docstring); for a
    textured roughness a ``TexturedKappa`` that the layer binds."""
    if isinstance(roughness, Tex):
        return TexturedKappa(roughness)
    r4 = min(max(float(roughness), 0.0), 1.0) ** 4
    return max((1.0 - r4) / (1.0 + GGX_WIDTH_SCALE * r4), WIDEST_GLOSSY_KAPPA)


def roughness_from_kappa(kappa):
    """The Blender roughness that ``kappa_from_roughness`` maps to ``kappa`` (0 <= kappa <= 1)."""
    k = min(max(float(kappa), 0.0), 1.0)
    return ((1.0 - k) / (GGX_WIDTH_SCALE * k + 1.0)) ** 0.25


class TexturedKappa:
    """A layer's kappa from a textured roughness: the core maps it as ``kappa_from_roughness``."""

    def __init__(self, roughness):
        self.roughness = roughness
        self.fallback = kappa_from_roughness(roughness.fallback)


class TexturedSpecularIor:
    """A specular layer's index from a textured Specular IOR Level and the node's IOR."""

    def __init__(self, level, ior):
        self.level = level
        self.ior = float(ior)
        self.fallback = specular_ior(ior, level.fallback)


def reflect_layer(kappa, color, weight=1.0, ior=1.5, fresnel=False):
    return _layer("reflect", kappa, color, weight, ior, fresnel)


def transmit_layer(kappa, color, ior=1.5, weight=1.0, fresnel=False):
    return _layer("transmit", kappa, color, weight, ior, fresnel)


def _layer(kind, kappa, color, weight, ior, fresnel):
    """A layer dict; textured values (Tex, TexturedKappa, TexturedSpecularIor) are kept under
    "_bind" as (binding input, Tex, extra fields) and replaced by their constants."""
    bind = []
    if isinstance(kappa, TexturedKappa):
        bind.append(("layer_roughness", kappa.roughness, {}))
    if isinstance(color, Tex):
        bind.append(("layer_color", color, {}))
    if isinstance(weight, Tex):
        bind.append(("layer_weight", weight, {}))
    if isinstance(ior, TexturedSpecularIor):
        bind.append(("layer_specular_level", ior.level, {"ior": ior.ior}))
    elif isinstance(ior, Tex):
        bind.append(("layer_ior", ior, {}))
    layer = {
        "kind": kind,
        "kappa": _clamp01(constant_of(kappa)),
        "color": _reflectance(constant_of(color)),
        "ior": max(float(constant_of(ior)), 0.01),
        "weight": _clamp01(constant_of(weight)),
        "fresnel": bool(fresnel),
    }
    if bind:
        layer["_bind"] = bind
    return layer


def specular_ior(ior, level):
    """The index whose Fresnel reflectance at normal incidence is Blender's F0 scaled by 2*level
    (a ``TexturedSpecularIor`` for a textured level)."""
    if isinstance(level, Tex):
        return TexturedSpecularIor(level, ior)
    n = max(float(ior), 1e-3)
    f0 = ((n - 1.0) / (n + 1.0)) ** 2
    scaled = min(max(2.0 * float(level) * f0, 0.0), 0.99)
    root = math.sqrt(scaled)
    return (1.0 + root) / (1.0 - root)


class Shader:
    """What a shader socket carries: weighted components (each a list of layers) and emission."""

    __slots__ = ("components", "emission", "dispersion", "holdout", "transparency", "normal")

    def __init__(self, components=None, emission=(0.0, 0.0, 0.0), dispersion=0.0, holdout=0.0, transparency=0.0):
        self.components = components or []  # list of (weight: float or Tex, layers)
        self.emission = emission if isinstance(emission, Tex) else tuple(float(c) for c in emission)
        self.dispersion = _dispersion_value(dispersion)  # inverse Abbe number, 0 = none
        self.holdout = _clamp01(holdout)  # share of the surface that is a Holdout shader
        # Share of the surface light crosses unchanged (a float or a Tex; the core clamps it).
        self.transparency = transparency if isinstance(transparency, Tex) else max(float(transparency), 0.0)
        self.normal = None  # a Tex: the shading normal a Normal Map gives (one per material)

    @classmethod
    def single(cls, *layers, emission=(0.0, 0.0, 0.0), dispersion=0.0):
        return cls([(1.0, list(layers))], emission, dispersion)

    def scaled(self, factor):
        """Weights and emission times ``factor`` (a float or a Tex); holdout, which is not
        textured, times its constant."""
        constant = constant_of(factor)
        transparency = self.transparency
        if isinstance(transparency, Tex) or transparency > 0.0:
            transparency = transparency * factor
        return Shader(
            [(weight * factor, layers) for weight, layers in self.components],
            scale_color(self.emission, factor),
            self.dispersion if isinstance(factor, Tex) or constant > 0.0 else 0.0,
            self.holdout * constant,
            transparency,
        ).with_normal(self.normal)

    def with_normal(self, normal):
        self.normal = normal
        return self

    def plus(self, other):
        """Both shaders' components; the larger dispersion (a material has one)."""
        return Shader(
            self.components + other.components,
            add_colors(self.emission, other.emission),
            max(self.dispersion, other.dispersion),
            self.holdout + other.holdout,
            add_scalars(self.transparency, other.transparency),
        ).with_normal(self.normal or other.normal)

    def total_weight(self):
        """The components' and the transparency's weights (constants), which Blender adds."""
        return sum(constant_of(weight) for weight, _layers in self.components) + constant_of(self.transparency)


def emits(material):
    """Whether a material dict emits light (a constant or textured emission)."""
    bindings = material.get("textures", {}).get("bindings", ())
    return any(c > 0.0 for c in material["emission"]) or any(b["input"] == "emission" for b in bindings)


def material_dict(name, shader, dispersion=None, program=None):
    """The dict dial_core reads; ``dispersion`` (1/V_d) overrides the shader's when not None.
    Textured values become bindings into ``program`` (the material's), under "textures"."""
    components, bindings = [], []
    for weight, layers in shader.components:
        if not layers or not (isinstance(weight, Tex) or weight > 0.0):
            continue
        index = len(components)
        if isinstance(weight, Tex):
            bindings.append({"input": "component_weight", "component": index, "value": weight.reg})
        components.append({"weight": float(constant_of(weight)), "layers": []})
        for layer_index, layer in enumerate(layers):
            for input_name, tex, extra in layer.get("_bind", ()):
                binding = {"input": input_name, "component": index, "layer": layer_index, "value": tex.reg}
                bindings.append({**binding, **extra})
            components[-1]["layers"].append({k: v for k, v in layer.items() if k != "_bind"})
    dispersion = _dispersion_value(shader.dispersion if dispersion is None else dispersion)
    refracts = any(
        layer["kind"] == "transmit" and layer["ior"] != 1.0 for component in components for layer in component["layers"]
    )
    if isinstance(shader.emission, Tex):
        bindings.append({"input": "emission", "value": shader.emission.reg})
    if shader.normal is not None:
        bindings.append({"input": "normal", "value": shader.normal.reg})
    if isinstance(shader.transparency, Tex):
        bindings.append({"input": "transparency", "value": shader.transparency.reg})
    result = {
        "name": name,
        "emission": tuple(max(c, 0.0) for c in constant_of(shader.emission)),
        "components": components,
        "dispersion": dispersion if refracts else 0.0,
    }
    if shader.holdout > 0.0:
        result["holdout"] = shader.holdout
    transparency = _clamp01(constant_of(shader.transparency))
    if transparency > 0.0 or isinstance(shader.transparency, Tex):
        result["transparency"] = transparency
    if bindings:
        result["textures"] = program.as_dict(bindings)
    return result


def camera_variant(material, holdout, camera_visible):
    """``material`` (a dial_core material dict) as an object's camera settings make it: Holdout
    (object or collection) makes the whole surface a holdout for camera rays; Ray Visibility >
    Camera off lets camera rays pass. Other rays see the material unchanged."""
    variant = dict(material)
    if holdout:
        variant["holdout"] = 1.0
    if not camera_visible:
        variant["camera_visible"] = False
    return variant


def _dispersion_value(x):
    """A usable inverse Abbe number: finite and >= 0, else 0."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return 0.0
    return x if math.isfinite(x) and x > 0.0 else 0.0


def dispersion_from_abbe(abbe):
    """Blender's Dispersion value (1/V_d) for an Abbe number V_d; 0 (none) for V_d <= 0."""
    v = _dispersion_value(abbe)
    return 1.0 / v if v > 0.0 else 0.0


def node_dispersion(node, groups, ctx):
    """The node's Dispersion input (1/V_d) where this Blender has one, else 0."""
    if node.inputs.get("Dispersion") is None:
        return 0.0
    return _dispersion_value(constant_input(node, "Dispersion", groups, ctx, 0.0))


def material_setting_dispersion(material):
    """1/V_d from ``material.dial.dispersion_abbe`` (0 without the property or with V_d = 0)."""
    settings = getattr(material, "dial", None)
    return dispersion_from_abbe(getattr(settings, "dispersion_abbe", 0.0)) if settings is not None else 0.0


def diffuse_material_dict(name, color):
    return material_dict(name, Shader.single(reflect_layer(0.0, color)))


def default_material_dict():
    """What Cycles renders an object without a material with, its default surface: a Principled
    BSDF with the node's defaults (Base Color 0.8, Roughness 0.5, IOR 1.5, Specular IOR Level
    0.5; Cycles' ShaderManager::add_default), as ``convert_principled`` converts it."""
    specular = reflect_layer(kappa_from_roughness(0.5), (1.0, 1.0, 1.0), ior=specular_ior(1.5, 0.5), fresnel=True)
    return material_dict(DEFAULT_MATERIAL_NAME, Shader.single(specular, reflect_layer(0.0, DEFAULT_GREY)))


# ---------------------------------------------------------------------------
# Converting the node graph (read with nodes.py)


class NodeContext:
    """Per-material state while converting: the material name, warnings, group nesting and the
    material's texture program (its compiler reads ``surface_inputs``, the scene's)."""

    def __init__(self, material_name, warnings, surface_inputs=None):
        self.material_name = material_name
        self.warnings = warnings
        self.depth = 0
        inputs = surface_inputs if surface_inputs is not None else SurfaceInputs(ImageTable(warnings))
        self.compiler = GraphCompiler(Program(), inputs, self)

    def warn(self, message):
        self.warnings.add(f"Material '{self.material_name}': {message}")


def shader_from_socket(socket, groups, ctx):
    """Convert what is plugged into a shader socket; an empty Shader when nothing is."""
    node, _out, node_groups, _value = find_source(socket, groups)
    if node is None:
        return Shader()
    if ctx.depth > MAX_SHADER_DEPTH:
        ctx.warn("the shader graph is nested too deeply; the rest is ignored")
        return Shader()
    converter = SHADER_CONVERTERS.get(node.bl_idname)
    if converter is None:
        ctx.warn(f"Dial cannot render the {node.bl_label} node '{node.name}'; using a grey diffuse surface instead")
        return Shader.single(reflect_layer(0.0, DEFAULT_GREY))
    ctx.depth += 1
    try:
        shader = converter(node, node_groups, ctx)
    finally:
        ctx.depth -= 1
    if input_is_linked(node, "Normal", node_groups):
        normal = material_input(node, "Normal", node_groups, ctx, "vector")
        if isinstance(normal, Tex):
            if shader.normal is not None and shader.normal.reg != normal.reg:
                ctx.warn(f"'{node.name}': one normal map per material; the first one found is used")
            else:
                shader.normal = normal
    return shader


def color_input(node, name, groups, ctx, default=DEFAULT_GREY):
    """A colour input: RGB, or a Tex when textures drive it; ``default`` when the node lacks it."""
    value = material_input(node, name, groups, ctx, "color")
    return default if value is None else value


def float_input(node, name, groups, ctx, default=0.0):
    """A scalar input: a float, or a Tex when textures drive it; ``default`` when the node lacks it."""
    value = material_input(node, name, groups, ctx, "float")
    return default if value is None else value


def constant_input(node, name, groups, ctx, default=0.0):
    """A scalar input Dial takes as one constant (a textured one gives its own value, warned)."""
    value = float_input(node, name, groups, ctx, default)
    if isinstance(value, Tex):
        ctx.warn(f"'{node.name}': a texture on {name} is not supported; using the input's own value")
        return value.fallback
    return value


def _weight(value):
    """A weight held to [0, 1]: a float clamped, a Tex clamped per shading point."""
    return value.clamped() if isinstance(value, Tex) else _clamp01(value)


def _present(value):
    """Whether a weight may be above 0 somewhere: a textured one may."""
    return isinstance(value, Tex) or value > 0.0


# ---------------------------------------------------------------------------
# Converters, one per node type


def convert_principled(node, groups, ctx):
    base_color = color_input(node, "Base Color", groups, ctx)
    metallic = _weight(float_input(node, "Metallic", groups, ctx))
    roughness = float_input(node, "Roughness", groups, ctx, 0.5)
    ior = float_input(node, "IOR", groups, ctx, 1.5)
    specular_level = float_input(node, "Specular IOR Level", groups, ctx, 0.5)
    specular_tint = color_input(node, "Specular Tint", groups, ctx, (1.0, 1.0, 1.0))
    transmission = _weight(float_input(node, "Transmission Weight", groups, ctx))
    coat_weight = _weight(float_input(node, "Coat Weight", groups, ctx))
    emission = _emission(node, "Emission Color", "Emission Strength", groups, ctx)
    _warn_unsupported_principled_inputs(node, groups, ctx)

    kappa = kappa_from_roughness(roughness)
    coat = []
    if _present(coat_weight):
        coat_kappa = kappa_from_roughness(float_input(node, "Coat Roughness", groups, ctx, 0.03))
        coat_ior = constant_input(node, "Coat IOR", groups, ctx, 1.5)
        coat = [reflect_layer(coat_kappa, (1.0, 1.0, 1.0), weight=coat_weight, ior=coat_ior, fresnel=True)]

    components = []
    if _present(metallic):
        components.append((metallic, coat + [reflect_layer(kappa, base_color)]))
    if isinstance(metallic, Tex) or metallic < 1.0:
        layers = list(coat)
        if _present(specular_level):
            level_ior = constant_of(ior)
            if isinstance(ior, Tex) and isinstance(specular_level, Tex):
                ctx.warn(f"'{node.name}': with Specular IOR Level textured, the specular layer takes IOR's own value")
            layers.append(
                reflect_layer(kappa, specular_tint, ior=specular_ior(level_ior, specular_level), fresnel=True)
            )
        if _present(transmission):
            layers.append(transmit_layer(kappa, base_color, ior=ior, weight=transmission))
        layers.append(reflect_layer(0.0, base_color))
        components.append((1.0 - metallic, layers))
    refracts = _present(transmission) and (isinstance(metallic, Tex) or metallic < 1.0)
    dispersion = node_dispersion(node, groups, ctx) if refracts else 0.0
    return _with_alpha(Shader(components, emission, dispersion), _weight(float_input(node, "Alpha", groups, ctx, 1.0)))


def _with_alpha(shader, alpha):
    """Principled's Alpha: the surface is the BSDF (and emission) times Alpha, and transparent
    for the rest (a mix with a white Transparent BSDF, as Cycles builds it)."""
    if not isinstance(alpha, Tex) and alpha >= 1.0:
        return shader
    opaque = shader.scaled(alpha)
    opaque.transparency = add_scalars(opaque.transparency, 1.0 - alpha)
    return opaque


def _warn_unsupported_principled_inputs(node, groups, ctx):
    label = f"'{node.name}'"
    if input_is_linked(node, "Coat Normal", groups):
        ctx.warn(f"{label}: the Coat Normal input is ignored (the coat takes the surface's normal)")
    checks = (
        ("Subsurface Weight", "subsurface scattering is rendered as diffuse"),
        ("Sheen Weight", "sheen is ignored"),
        ("Anisotropic", "anisotropy is ignored"),
        ("Thin Film Thickness", "thin film interference is ignored"),
    )
    for name, message in checks:
        if node.inputs.get(name) is not None and constant_input(node, name, groups, ctx) > 0.0:
            ctx.warn(f"{label}: {message}")


def convert_diffuse(node, groups, ctx):
    return Shader.single(reflect_layer(0.0, color_input(node, "Color", groups, ctx)))


def convert_glossy(node, groups, ctx):
    kappa = kappa_from_roughness(float_input(node, "Roughness", groups, ctx, 0.5))
    return Shader.single(reflect_layer(kappa, color_input(node, "Color", groups, ctx)))


def convert_metallic(node, groups, ctx):
    kappa = kappa_from_roughness(float_input(node, "Roughness", groups, ctx, 0.5))
    return Shader.single(reflect_layer(kappa, color_input(node, "Base Color", groups, ctx)))


def convert_glass(node, groups, ctx):
    color = color_input(node, "Color", groups, ctx, (1.0, 1.0, 1.0))
    kappa = kappa_from_roughness(float_input(node, "Roughness", groups, ctx, 0.0))
    ior = float_input(node, "IOR", groups, ctx, 1.5)
    return Shader.single(
        reflect_layer(kappa, color, ior=ior, fresnel=True),
        transmit_layer(kappa, color, ior=ior),
        dispersion=node_dispersion(node, groups, ctx),
    )


def convert_refraction(node, groups, ctx):
    color = color_input(node, "Color", groups, ctx, (1.0, 1.0, 1.0))
    kappa = kappa_from_roughness(float_input(node, "Roughness", groups, ctx, 0.0))
    ior = float_input(node, "IOR", groups, ctx, 1.5)
    return Shader.single(transmit_layer(kappa, color, ior=ior), dispersion=node_dispersion(node, groups, ctx))


def convert_translucent(node, groups, ctx):
    return Shader.single(transmit_layer(0.0, color_input(node, "Color", groups, ctx), ior=1.0))


def convert_transparent(node, groups, ctx):
    """A grey colour is a cut-out (transparency, the rest absorbed); other colours tint what
    crosses, which a straight-through layer does for camera and path rays."""
    color = color_input(node, "Color", groups, ctx, (1.0, 1.0, 1.0))
    if not isinstance(color, Tex):
        grey = _reflectance(color)
        if max(grey) - min(grey) <= 1e-6:
            return Shader(transparency=grey[0])
    return Shader.single(transmit_layer(1.0, color, ior=1.0))


def convert_subsurface(node, groups, ctx):
    ctx.warn(f"'{node.name}': subsurface scattering is rendered as diffuse")
    return Shader.single(reflect_layer(0.0, color_input(node, "Color", groups, ctx)))


def convert_holdout(node, groups, ctx):
    """Camera rays see nothing there and the pixel's alpha drops; other rays find no BSDF."""
    return Shader(holdout=1.0)


def convert_emission(node, groups, ctx):
    return Shader(emission=_emission(node, "Color", "Strength", groups, ctx))


def convert_mix_shader(node, groups, ctx):
    fac = _weight(float_input(node, "Fac", groups, ctx, 0.5))
    first = shader_from_socket(node.inputs[1], groups, ctx)
    second = shader_from_socket(node.inputs[2], groups, ctx)
    _warn_mixed_dispersion(node, first, second, ctx)
    if first.normal is not None and second.normal is not None and first.normal.reg != second.normal.reg:
        ctx.warn(f"'{node.name}': mixes two normal maps; Dial uses one per material, the first")
    return first.scaled(1.0 - fac).plus(second.scaled(fac))


def convert_add_shader(node, groups, ctx):
    first = shader_from_socket(node.inputs[0], groups, ctx)
    second = shader_from_socket(node.inputs[1], groups, ctx)
    _warn_mixed_dispersion(node, first, second, ctx)
    total = first.plus(second)
    weight = total.total_weight()
    if weight > 1.0:
        ctx.warn(f"'{node.name}': Add Shader is approximated by a mix with weights scaled to sum to 1")
        components = [(w * (1.0 / weight), layers) for w, layers in total.components]
        transparency = total.transparency * (1.0 / weight)
        return Shader(components, total.emission, total.dispersion, total.holdout, transparency).with_normal(
            total.normal
        )
    return total


def _warn_mixed_dispersion(node, first, second, ctx):
    a, b = first.dispersion, second.dispersion
    if a > 0.0 and b > 0.0 and not math.isclose(a, b, rel_tol=1e-6):
        ctx.warn(
            f"'{node.name}': mixes shaders of dispersion {a:g} and {b:g}; Dial gives a material one "
            f"dispersion and uses {max(a, b):g}"
        )


SHADER_CONVERTERS = {
    "ShaderNodeBsdfPrincipled": convert_principled,
    "ShaderNodeBsdfDiffuse": convert_diffuse,
    "ShaderNodeBsdfAnisotropic": convert_glossy,  # Blender 4.0+ "Glossy BSDF"
    "ShaderNodeBsdfGlossy": convert_glossy,  # Blender 3.x "Glossy BSDF"
    "ShaderNodeBsdfMetallic": convert_metallic,
    "ShaderNodeBsdfGlass": convert_glass,
    "ShaderNodeBsdfRefraction": convert_refraction,
    "ShaderNodeBsdfTranslucent": convert_translucent,
    "ShaderNodeBsdfTransparent": convert_transparent,
    "ShaderNodeSubsurfaceScattering": convert_subsurface,
    "ShaderNodeEmission": convert_emission,
    "ShaderNodeHoldout": convert_holdout,
    "ShaderNodeMixShader": convert_mix_shader,
    "ShaderNodeAddShader": convert_add_shader,
}


# ---------------------------------------------------------------------------
# Whole materials


def _surface_shader(tree, surface, ctx):
    """The shader of the Surface input, with the Volume and Displacement inputs Dial does not model warned about."""
    output = active_output(tree)
    has_volume = output_input_is_linked(output, "Volume")
    if output_input_is_linked(output, "Displacement"):
        ctx.warn("displacement is not modelled; the surface is rendered undisplaced")
    if has_volume:
        ctx.warn("volumes are not modelled; the Volume input is ignored")
    return shader_from_socket(surface, (), ctx)


def is_volume_only(material):
    """A material with a Volume shader and nothing on Surface: Cycles renders its surface as a
    transparent boundary that light crosses unchanged."""
    tree = material.node_tree
    if tree is None or not uses_nodes(material):
        return False
    output = active_output(tree)
    surface = output.inputs.get("Surface") if output is not None else None
    unlinked = surface is None or find_source(surface)[0] is None
    return unlinked and output_input_is_linked(output, "Volume")


def convert_material(material, warnings, surface_inputs=None):
    """One Blender material -> a dial_core material dict (its textures read ``surface_inputs``)."""
    name = material.name
    ctx = NodeContext(name, warnings, surface_inputs)
    tree = material.node_tree
    if tree is None or not uses_nodes(material):
        return diffuse_material_dict(name, tuple(material.diffuse_color)[:3])
    surface = active_surface_socket(tree)
    if surface is None:
        ctx.warn("no active Material Output with a Surface input; using the viewport display colour")
        return diffuse_material_dict(name, tuple(material.diffuse_color)[:3])
    try:
        shader = _surface_shader(tree, surface, ctx)
    except Exception as error:  # a node layout we did not foresee must not stop the render
        ctx.warn(f"could not be read ({type(error).__name__}: {error}); using a grey diffuse surface")
        shader = Shader.single(reflect_layer(0.0, DEFAULT_GREY))
    # The nodes' Dispersion input where it exists and is set, else the material's Dial setting.
    dispersion = shader.dispersion or material_setting_dispersion(material)
    return material_dict(name, shader, dispersion, ctx.compiler.program)


PASS_THROUGH = -1  # MaterialTable.index_of for surfaces that are left out


class MaterialTable:
    """Global material indices for the triangles, each Blender material converted once."""

    def __init__(self, warnings, surface_inputs=None):
        self.warnings = warnings
        # What the materials' textures read: the geometry export writes the UV maps and
        # attributes it names for every triangle, and the images go to the core.
        self.surface_inputs = surface_inputs if surface_inputs is not None else SurfaceInputs(ImageTable(warnings))
        self.materials = []
        self._index_by_key = {}

    def index_for_object(self, material, holdout=False, camera_visible=True):
        """``index_of``, for an object whose Holdout or camera visibility changes what camera
        rays see: such objects get a variant of the material (one per combination)."""
        index = self.index_of(material)
        if index == PASS_THROUGH or (not holdout and camera_visible):
            return index
        key = ("camera", index, bool(holdout), bool(camera_visible))
        if key not in self._index_by_key:
            self._index_by_key[key] = len(self.materials)
            self.materials.append(camera_variant(self.materials[index], holdout, camera_visible))
        return self._index_by_key[key]

    def index_of(self, material):
        """Index of a Blender material (None: the default grey diffuse), or PASS_THROUGH for a
        surface light crosses unchanged (a volume-only material): its triangles are left out,
        which renders exactly what a white straight-through surface would, with no rays spent."""
        if material is None:
            key = None
        else:
            original = getattr(material, "original", None) or material
            key = original.session_uid if hasattr(original, "session_uid") else original.name_full
        index = self._index_by_key.get(key)
        if index is None:
            if material is not None and is_volume_only(material):
                NodeContext(material.name, self.warnings).warn(
                    "volumes are not modelled; the volume-only material is rendered as a transparent boundary "
                    "(its surface is left out)"
                )
                self._index_by_key[key] = PASS_THROUGH
                return PASS_THROUGH
            if material is None:
                converted = default_material_dict()
            else:
                converted = convert_material(material, self.warnings, self.surface_inputs)
            index = len(self.materials)
            self.materials.append(converted)
            self._index_by_key[key] = index
        return index

    def slots_read(self, indices):
        """(UV, attribute, tangent slots) the textures of the materials at ``indices`` read."""
        uv, attributes, tangents = set(), set(), set()
        for index in indices:
            if index == PASS_THROUGH:
                continue
            for op in self.materials[index].get("textures", {}).get("ops", ()):
                if op["op"] == "uv":
                    uv.add(op["map"])
                elif op["op"] == "attribute":
                    attributes.add(op["attribute"])
                elif op["op"] == "normal_map" and op["space"] == "tangent":
                    tangents.add(op["tangent"])
                elif op["op"] == "normal_map" and op["space"] == "object":
                    attributes.update(op["axes"])
        return sorted(uv), sorted(attributes), sorted(tangents)

    def __len__(self):
        return len(self.materials)


# ---------------------------------------------------------------------------
# Helpers


def _emission(node, color_name, strength_name, groups, ctx):
    color = color_input(node, color_name, groups, ctx, (1.0, 1.0, 1.0))
    strength = float_input(node, strength_name, groups, ctx, 0.0)
    if isinstance(color, Tex) or isinstance(strength, Tex):
        return scale_color(color, strength)  # the core holds a textured emission to >= 0
    return tuple(max(c, 0.0) * max(strength, 0.0) for c in color)


def _clamp01(x):
    x = float(x)
    if not math.isfinite(x):
        return 0.0
    return min(max(x, 0.0), 1.0)


def _reflectance(color):
    return tuple(_clamp01(c) for c in tuple(color)[:3])
