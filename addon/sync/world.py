"""The scene world -> a constant background radiance (r, g, b) and an environment map.

Follows the Surface input of the active World Output: Background and Emission give
Color x Strength; Mix and Add Shader combine them. An Environment Texture (equirectangular)
on the Color becomes the core's environment light (importance-sampled, seen by camera rays
and lighting the scene): its image, Color x Strength as a scale, its interpolation, and the
rotation of a Mapping node between it and the direction (Texture Coordinate Generated or
Object, or nothing), as Cycles reads them. A Sky Texture of type Multiple Scattering or
Single Scattering (Nishita in Blender 4.x) becomes the same environment light, its settings
passed to the core, which bakes the sky once per render (with a Mapping rotation on its
Vector where Blender 4.x has one); so does a Preetham sky (its turbidity and sun direction).
Anything else Dial cannot represent (a Hosek / Wilkie sky, a Mirror Ball
projection, a second environment, ...) becomes its average colour
where that can be worked out (an environment image's mean pixel) or the world's viewport
colour, with a warning.
"""

import mathutils
import numpy as np

from .image import byte_colorspace, read_pixels
from .nodes import (
    MAX_SHADER_DEPTH,
    active_output,
    active_surface_socket,
    find_source,
    input_value,
    output_input_is_linked,
    uses_nodes,
)


class _WorldContext:
    def __init__(self, world, warnings):
        self.world = world
        self.warnings = warnings

    def warn(self, message):
        self.warnings.add(f"World '{self.world.name}': {message}")

    def fallback(self):
        return np.array(self.world.color[:3], dtype=np.float64)


def _srgb_to_linear(c):
    c = np.clip(c, 0.0, None)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _image_average(image):
    """Mean linear RGB of an image, or None if its pixels are not available."""
    if image is None:
        return None
    try:
        width, height = image.size
        channels = image.channels
        if width * height == 0 or channels < 3:
            return None
        pixels = np.empty(width * height * channels, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    except (RuntimeError, ValueError):
        return None
    mean = pixels.reshape(-1, channels)[:, :3].astype(np.float64).mean(axis=0)
    if not image.is_float and image.colorspace_settings.name.lower().startswith("srgb"):
        mean = _srgb_to_linear(mean)  # byte images read back in their file colour space
    return mean if np.all(np.isfinite(mean)) else None


class Light:
    """What a world shader emits: constant radiance plus at most one environment map (a dict for
    dial_core, its "strength" the scale of its texels)."""

    def __init__(self, constant, environment=None):
        self.constant = np.asarray(constant, dtype=np.float64)
        self.environment = environment

    def scaled(self, factor):
        environment = None
        if self.environment is not None and factor > 0.0:
            environment = dict(self.environment, strength=np.asarray(self.environment["strength"]) * factor)
        return Light(self.constant * factor, environment)

    def plus(self, other, ctx):
        environment = self.environment or other.environment
        if self.environment is not None and other.environment is not None:
            # Keep a sky (whose average the export cannot know), and average an image.
            kept, dropped = (other, self) if self.environment["pixels_mean"] is not None else (self, other)
            if dropped.environment["pixels_mean"] is None:
                ctx.warn("mixes two skies; Dial renders one and drops the other")
            else:
                ctx.warn("mixes two environment textures; Dial renders one, the other as its average colour")
            average = _image_average_of(dropped.environment)
            return Light(self.constant + other.constant + average, kept.environment)
        return Light(self.constant + other.constant, environment)


def _image_average_of(environment):
    mean = environment["pixels_mean"]
    return np.zeros(3) if mean is None else np.asarray(mean) * np.asarray(environment["strength"])


def _environment(node, groups, ctx):
    """An Environment Texture node as the core's environment dict, or None (then warned)."""
    if node.projection != "EQUIRECTANGULAR":
        ctx.warn(f"the {node.projection.title().replace('_', ' ')} projection of '{node.name}' is not supported")
        return None
    if node.image is None:
        return None
    to_map = _direction_mapping(node, groups, ctx)
    if to_map is None:
        return None
    pixels = read_pixels(node.image)
    if pixels is None:
        ctx.warn(f"the image of '{node.name}' has no pixels (is its file missing?)")
        return None
    colorspace = byte_colorspace(node.image)[0] if pixels.dtype == np.uint8 else "linear"
    interpolation = {"Closest": "closest", "Cubic": "cubic", "Smart": "cubic"}.get(node.interpolation, "linear")
    return {
        "image": {"name": node.image.name, "pixels": pixels, "colorspace": colorspace},
        "strength": np.ones(3),
        "rotation": [float(v) for row in to_map for v in row],
        "interpolation": interpolation,
        "pixels_mean": _image_average(node.image),
    }


_SKY_MODELS = {
    "MULTIPLE_SCATTERING": "multiple_scattering",
    "SINGLE_SCATTERING": "single_scattering",
    "NISHITA": "single_scattering",  # Blender 4.x's name for it
    "PREETHAM": "preetham",
}


def _sky(node, groups, ctx):
    """A Sky Texture node as the core's environment dict (its settings; the core bakes it), or
    None (then warned)."""
    model = _SKY_MODELS.get(node.sky_type)
    if model is None:
        kind = node.sky_type.title().replace("_", " ")
        ctx.warn(f"the {kind} sky of '{node.name}' is not supported; using the world's viewport colour")
        return None
    # Blender 5's physical skies have no Vector input (the sun's rotation turns them); 4.x's do.
    vector = node.inputs[0]
    to_map = _direction_mapping(node, groups, ctx) if vector.enabled else mathutils.Matrix.Identity(3)
    if to_map is None:
        return None
    if model == "preetham":
        sky = {"model": model, "turbidity": float(node.turbidity), "sun_direction": _sun_vector(node, ctx)}
    else:
        sky = _physical_sky(node, model)
    return {
        "sky": sky,
        "strength": np.ones(3),
        "rotation": [float(v) for row in to_map for v in row],
        "interpolation": "linear",
        "pixels_mean": None,
    }


def _sun_vector(node, ctx):
    """The Preetham sky's sun direction; straight up (warned) if it is no direction."""
    sun = [float(c) for c in node.sun_direction]
    if not all(np.isfinite(sun)) or not any(sun):
        ctx.warn(f"'{node.name}': the sun direction {tuple(sun)} is no direction; using straight up")
        return (0.0, 0.0, 1.0)
    return tuple(sun)


def _physical_sky(node, model):
    aerosol = node.aerosol_density if hasattr(node, "aerosol_density") else node.dust_density
    return {
        "model": model,
        "sun_disc": bool(node.sun_disc),
        "sun_size": float(node.sun_size),
        "sun_intensity": float(node.sun_intensity),
        "sun_elevation": float(node.sun_elevation),
        "sun_rotation": float(node.sun_rotation),
        "altitude": float(node.altitude),
        "air_density": float(node.air_density),
        "aerosol_density": float(aerosol),
        "ozone_density": float(node.ozone_density),
    }


def _direction_mapping(node, groups, ctx):
    """World direction -> the image's frame: identity, or a Mapping node's rotation; None
    (warned) for a vector Dial cannot follow."""
    socket = node.inputs["Vector"]
    source, _out, source_groups, _value = find_source(socket, groups)
    if source is None or (source.bl_idname == "ShaderNodeTexCoord" and _out.name in ("Generated", "Object")):
        return mathutils.Matrix.Identity(3)
    if source.bl_idname != "ShaderNodeMapping":
        ctx.warn(f"the {source.bl_label} node '{source.name}' on the Vector of '{node.name}' is not supported")
        return None
    inner, inner_out, _g, _v = find_source(source.inputs["Vector"], source_groups)
    if inner is not None and not (
        inner.bl_idname == "ShaderNodeTexCoord" and inner_out.name in ("Generated", "Object")
    ):
        ctx.warn(f"the {inner.bl_label} node '{inner.name}' before '{source.name}' is not supported")
        return None
    if any(find_source(source.inputs[n], source_groups)[0] is not None for n in ("Location", "Rotation", "Scale")):
        ctx.warn(f"'{source.name}': linked Location, Rotation or Scale is not supported")
        return None
    rotation = mathutils.Euler(source.inputs["Rotation"].default_value, "XYZ").to_matrix()
    scale = mathutils.Vector(source.inputs["Scale"].default_value)
    uniform = all(s > 0.0 for s in scale) and max(scale) - min(scale) < 1e-6 * max(scale)
    if not uniform or (
        source.vector_type == "POINT" and mathutils.Vector(source.inputs["Location"].default_value).length > 0.0
    ):
        ctx.warn(
            f"'{source.name}': only the rotation of a Mapping node turns an environment; scale and location are ignored"
        )
    if source.vector_type == "TEXTURE":
        return rotation.transposed()
    return rotation


def _color_input(node, name, groups, ctx):
    """A colour input of a world shader: the value itself (a Light), an environment texture, or
    the average of the texture behind it."""
    value, source = input_value(node.inputs[name], groups, ("ShaderNodeRGB",))
    if source is None:
        return Light(np.array(value[:3], dtype=np.float64))
    if source.bl_idname == "ShaderNodeTexEnvironment":
        _node, _out, source_groups, _value = find_source(node.inputs[name], groups)
        environment = _environment(source, source_groups, ctx)
        if environment is not None:
            return Light(np.zeros(3), environment)
        average = _image_average(source.image)
        if average is not None:
            ctx.warn(f"'{source.name}' is rendered as the image's average colour")
            return Light(average)
    if source.bl_idname == "ShaderNodeTexSky":
        _node, _out, source_groups, _value = find_source(node.inputs[name], groups)
        environment = _sky(source, source_groups, ctx)
        return Light(ctx.fallback()) if environment is None else Light(np.zeros(3), environment)
    ctx.warn(
        f"the {source.bl_label} node '{source.name}' driving '{name}' is not supported; using the world's "
        f"viewport colour"
    )
    return Light(ctx.fallback())


def _float_input(node, name, groups, ctx):
    socket = node.inputs[name]
    value, source = input_value(socket, groups, ("ShaderNodeValue",))
    if source is None:
        return float(value)
    ctx.warn(f"the {source.bl_label} node '{source.name}' driving '{name}' is not supported; using the unlinked value")
    return float(socket.default_value)


def _radiance(socket, groups, ctx, depth=0):
    """The Light a world shader socket emits."""
    node, _out, node_groups, _value = find_source(socket, groups)
    if node is None:
        return Light(np.zeros(3))
    kind = node.bl_idname
    if kind in ("ShaderNodeBackground", "ShaderNodeEmission"):
        strength = max(_float_input(node, "Strength", node_groups, ctx), 0.0)
        return _color_input(node, "Color", node_groups, ctx).scaled(strength)
    if depth < MAX_SHADER_DEPTH and kind == "ShaderNodeMixShader":
        fac = min(max(_float_input(node, "Fac", node_groups, ctx), 0.0), 1.0)
        first = _radiance(node.inputs[1], node_groups, ctx, depth + 1)
        second = _radiance(node.inputs[2], node_groups, ctx, depth + 1)
        return first.scaled(1.0 - fac).plus(second.scaled(fac), ctx)
    if depth < MAX_SHADER_DEPTH and kind == "ShaderNodeAddShader":
        first = _radiance(node.inputs[0], node_groups, ctx, depth + 1)
        return first.plus(_radiance(node.inputs[1], node_groups, ctx, depth + 1), ctx)
    ctx.warn(f"the {node.bl_label} node '{node.name}' is not supported; using the world's viewport colour")
    return Light(ctx.fallback())


def sync_world(depsgraph, warnings):
    """(constant radiance (r, g, b) or None for black, environment dict for dial_core or None)."""
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    world = scene.world
    if world is None:
        return None, None
    ctx = _WorldContext(world, warnings)
    tree = world.node_tree
    if tree is None or not uses_nodes(world):
        light = Light(ctx.fallback())
    else:
        output = active_output(tree)
        surface = active_surface_socket(tree)
        if output_input_is_linked(output, "Volume"):
            ctx.warn("volumes are not modelled; the world's Volume input is ignored")
        if surface is None:
            light = Light(np.zeros(3))
        else:
            try:
                light = _radiance(surface, (), ctx)
            except Exception as error:  # never let an odd node layout stop the render
                ctx.warn(f"could not be read ({type(error).__name__}: {error}); using its viewport colour")
                light = Light(ctx.fallback())
    radiance = np.nan_to_num(np.clip(light.constant, 0.0, None), nan=0.0, posinf=0.0)
    constant = tuple(float(c) for c in radiance) if np.any(radiance > 0.0) else None
    environment = light.environment
    if environment is not None:
        strength = np.nan_to_num(np.clip(environment["strength"], 0.0, None), nan=0.0, posinf=0.0)
        environment = {k: v for k, v in environment.items() if k != "pixels_mean"}
        environment["strength"] = tuple(float(c) for c in strength)
        if not np.any(strength > 0.0):
            environment = None
    return constant, environment
