"""The scene world -> one constant background radiance (r, g, b), or None for black.

Follows the Surface input of the active World Output: Background and Emission give
Color x Strength; Mix and Add Shader combine them. Anything Dial cannot represent as a
constant (an Environment or Sky texture, ...) becomes its average colour where that can
be worked out (an environment image's mean pixel) or the world's viewport colour, with a
warning.
"""

import numpy as np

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


def _color_input(node, name, groups, ctx):
    """A colour input of a world shader: the value itself, or the average of the texture behind it."""
    value, source = input_value(node.inputs[name], groups, ("ShaderNodeRGB",))
    if source is None:
        return np.array(value[:3], dtype=np.float64)
    if source.bl_idname == "ShaderNodeTexEnvironment":
        average = _image_average(source.image)
        if average is not None:
            ctx.warn("environment textures are not supported; using the image's average colour")
            return average
    ctx.warn(
        f"the {source.bl_label} node '{source.name}' driving '{name}' is not supported; using the world's "
        f"viewport colour"
    )
    return ctx.fallback()


def _float_input(node, name, groups, ctx):
    socket = node.inputs[name]
    value, source = input_value(socket, groups, ("ShaderNodeValue",))
    if source is None:
        return float(value)
    ctx.warn(f"the {source.bl_label} node '{source.name}' driving '{name}' is not supported; using the unlinked value")
    return float(socket.default_value)


def _radiance(socket, groups, ctx, depth=0):
    node, _out, node_groups, _value = find_source(socket, groups)
    if node is None:
        return np.zeros(3)
    kind = node.bl_idname
    if kind in ("ShaderNodeBackground", "ShaderNodeEmission"):
        return _color_input(node, "Color", node_groups, ctx) * _float_input(node, "Strength", node_groups, ctx)
    if depth < MAX_SHADER_DEPTH and kind == "ShaderNodeMixShader":
        fac = min(max(_float_input(node, "Fac", node_groups, ctx), 0.0), 1.0)
        first = _radiance(node.inputs[1], node_groups, ctx, depth + 1)
        second = _radiance(node.inputs[2], node_groups, ctx, depth + 1)
        return (1.0 - fac) * first + fac * second
    if depth < MAX_SHADER_DEPTH and kind == "ShaderNodeAddShader":
        return _radiance(node.inputs[0], node_groups, ctx, depth + 1) + _radiance(
            node.inputs[1], node_groups, ctx, depth + 1
        )
    ctx.warn(f"the {node.bl_label} node '{node.name}' is not supported; using the world's viewport colour")
    return ctx.fallback()


def sync_world(depsgraph, warnings):
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    world = scene.world
    if world is None:
        return None
    ctx = _WorldContext(world, warnings)
    tree = world.node_tree
    if tree is None or not uses_nodes(world):
        radiance = ctx.fallback()
    else:
        output = active_output(tree)
        surface = active_surface_socket(tree)
        if output_input_is_linked(output, "Volume"):
            ctx.warn("volumes are not modelled; the world's Volume input is ignored")
        if surface is None:
            radiance = np.zeros(3)
        else:
            try:
                radiance = _radiance(surface, (), ctx)
            except Exception as error:  # never let an odd node layout stop the render
                ctx.warn(f"could not be read ({type(error).__name__}: {error}); using its viewport colour")
                radiance = ctx.fallback()
    radiance = np.nan_to_num(np.clip(radiance, 0.0, None), nan=0.0, posinf=0.0)
    if not np.any(radiance > 0.0):
        return None
    return tuple(float(c) for c in radiance)
