"""Shader node graphs that drive a BSDF input -> a material's texture program for dial_core.

The nodes between textures and a BSDF input are compiled into one list of operations per
material (docs/binding-api.md, "Textures"; the core evaluates it per shading point). A BSDF
input read through ``material_input`` is a constant when nothing varying drives it, else a
``Tex``: the index of the operation whose result it takes, with the input's own value as the
constant the material keeps for its summaries. Graphs of constants alone (Value, RGB and
Math nodes) compile too; the core evaluates those once when it builds the scene.

| Node                         | compiled to                                                        |
|------------------------------|--------------------------------------------------------------------|
| Image Texture (Flat)         | image lookup at the Vector input (unlinked: the active render UV) |
|                              |   (a UDIM image: each tile from its file, by the uv's tile)        |
|                              |   with the node's interpolation (Smart: Cubic, as Cycles' SVM) and |
|                              |   extension; Color has alpha associated (rgb x a) unless Alpha is  |
|                              |   linked or the image is Channel Packed, as Cycles does            |
| UV Map, Texture Coordinate   | the UV map by name; Texture Coordinate's UV, Generated (the mesh's |
|                              |   texture space, 0..1 over its bounds) and Object (object space;   |
|                              |   not another object's), which the export computes per corner      |
| Color Attribute, Attribute   | a corner, point or face attribute by name (Geometry type only)     |
| Mapping                      | its affine map (Location, Rotation, Scale constant)                |
| Math, Vector Math, Clamp,    | the same operations (Vector Math: add to maximum and scale;        |
|   Map Range (Linear), Gamma  |   Map Range: Float)                                                |
| Mix (Float, Vector uniform,  | lerp; Color: Cycles' blend of that type (not Hue, Saturation,      |
|   Color), MixRGB             |   Value, Color)                                                    |
| Color Ramp                   | its stops (Constant, Linear, Ease; B-Spline and Cardinal read as   |
|                              |   Linear, with a warning)                                          |
| Separate/Combine Color (RGB),| channels                                                           |
|   Separate/Combine XYZ       |                                                                    |
| Invert, RGB to BW            | invert, Rec. 709 luminance                                         |
| Normal Map (Tangent, World,  | the shading normal (on a BSDF's Normal input): Tangent space from  |
|   Object)                    |   the UV map's MikkTSpace tangents, which the export then reads;   |
|                              |   Object space through each instance's normal matrix               |
| Bump                         | the shading normal tilted by the Height's gradient along the       |
|                              |   surface (Strength, Distance, Invert, a Normal Map under it)      |
| Value, RGB                   | constants                                                          |

Links between sockets of different types convert as Blender does: a colour into a scalar
gives its luminance, a vector its average, a scalar into a colour or vector repeats it. An
input that any other node drives (a procedural texture, Camera or Window coordinates, ...) keeps its
own value, with a warning naming the node.
"""

import mathutils

from .image import MISSING_TEXTURE_COLOR
from .nodes import LUMA, find_source, input_is_linked, own_value

SCALAR_TYPES = ("VALUE", "INT", "BOOLEAN")

MATH_OPERATIONS = {
    "ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "POWER", "LOGARITHM", "SQRT", "INVERSE_SQRT",
    "ABSOLUTE", "EXPONENT", "MINIMUM", "MAXIMUM", "LESS_THAN", "GREATER_THAN", "SIGN", "COMPARE", "ROUND",
    "FLOOR", "CEIL", "TRUNC", "FRACT", "MODULO", "FLOORED_MODULO", "WRAP", "SNAP", "PINGPONG", "SINE",
    "COSINE", "TANGENT", "ARCSINE", "ARCCOSINE", "ARCTANGENT", "ARCTAN2", "RADIANS", "DEGREES",
}  # fmt: skip
VECTOR_OPERATIONS = {"ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "SCALE", "MINIMUM", "MAXIMUM"}
BLENDS = {
    "MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD", "OVERLAY", "SUBTRACT", "DIVIDE",
    "DIFFERENCE", "EXCLUSION", "LINEAR_LIGHT", "SOFT_LIGHT",
}  # fmt: skip
INTERPOLATIONS = {"Closest": "closest", "Linear": "linear", "Cubic": "cubic", "Smart": "cubic"}
EXTENSIONS = {"REPEAT": "repeat", "EXTEND": "extend", "CLIP": "clip", "MIRROR": "mirror"}
RAMP_INTERPOLATIONS = {"CONSTANT": "constant", "LINEAR": "linear", "EASE": "ease"}


class Unsupported(Exception):
    """A node (or a setting of one) that the program cannot express."""

    def __init__(self, node, what=None):
        super().__init__(what or node.bl_label)
        self.node = node
        self.what = what


class SurfaceInputs:
    """What texture programs read, scene-wide: images, UV maps and attributes by name.

    ``uv_slot(name)`` and ``attribute_slot(name)`` give the index a program's ``uv`` and
    ``attribute`` operations use; the geometry export then writes, for every triangle, the
    named map or attribute of its mesh (name "": the mesh's active render UV map or colour
    attribute) at that index.
    """

    def __init__(self, images):
        self.images = images  # image.ImageTable
        self.uv_names = []
        self.attribute_names = []
        self.tangent_names = []  # UV maps whose tangents normal maps read

    def uv_slot(self, name):
        return _slot(self.uv_names, name)

    def tangent_slot(self, name):
        return _slot(self.tangent_names, name)

    def attribute_slot(self, name):
        return _slot(self.attribute_names, name)


# Attribute names the geometry export computes instead of reading (no Blender attribute name
# starts with a NUL): the Texture Coordinate node's Generated and Object outputs, per corner.
GENERATED = "\x00generated"
OBJECT = "\x00object"
# The world-space images of the object's x, y and z axes under its normal matrix, per corner
# (an Object-space Normal Map's frame; written for each instance).
OBJECT_AXES = ("\x00object axis x", "\x00object axis y", "\x00object axis z")


def _slot(names, name):
    if name not in names:
        names.append(name)
    return names.index(name)


class Tex:
    """A material value that a program computes: operation ``reg`` of ``program``.

    ``fallback`` is the constant the material keeps where one is needed (the input's own
    value). Products and ``1 - t`` with constants or other Tex values add operations, so Mix
    Shader factors and Metallic can scale component weights.
    """

    __slots__ = ("program", "reg", "fallback")

    def __init__(self, program, reg, fallback):
        self.program = program
        self.reg = reg
        self.fallback = fallback

    def __mul__(self, other):
        if not isinstance(other, Tex) and other == 1.0:
            return self
        fallback = self.fallback * constant_of(other)
        return Tex(self.program, self.program.math("MULTIPLY", self.reg, self.program.reg_of(other)), fallback)

    __rmul__ = __mul__

    def clamped(self):
        """The value held to [0, 1], as Blender clamps a Mix Shader's factor."""
        reg = self.program.math("ADD", self.reg, self.program.constant(0.0), clamp=True)
        return Tex(self.program, reg, min(max(self.fallback, 0.0), 1.0))

    def __rsub__(self, other):
        reg = self.program.math("SUBTRACT", self.program.reg_of(other), self.reg)
        return Tex(self.program, reg, constant_of(other) - self.fallback)


def scale_color(color, factor):
    """An RGB constant or Tex times a scalar constant or Tex (emission through Mix Shaders)."""
    if not isinstance(color, Tex) and not isinstance(factor, Tex):
        return tuple(c * factor for c in color)
    if not isinstance(factor, Tex) and factor == 1.0:
        return color
    program = (color if isinstance(color, Tex) else factor).program
    reg = program.emit("vector_math", operation="scale", a=program.reg_of(color), b=program.reg_of(factor))
    return Tex(program, reg, tuple(c * constant_of(factor) for c in constant_of(color)))


def add_colors(a, b):
    """The sum of two RGB constants or Tex values (emission through Add Shaders)."""
    if not isinstance(a, Tex) and not isinstance(b, Tex):
        return tuple(x + y for x, y in zip(a, b))
    program = (a if isinstance(a, Tex) else b).program
    reg = program.emit("vector_math", operation="add", a=program.reg_of(a), b=program.reg_of(b))
    return Tex(program, reg, tuple(x + y for x, y in zip(constant_of(a), constant_of(b))))


def add_scalars(a, b):
    """The sum of two scalar constants or Tex values (transparency through Mix and Add Shaders)."""
    if not isinstance(a, Tex) and not isinstance(b, Tex):
        return a + b
    if not isinstance(a, Tex) and a == 0.0:
        return b
    if not isinstance(b, Tex) and b == 0.0:
        return a
    program = (a if isinstance(a, Tex) else b).program
    return Tex(program, program.math("ADD", program.reg_of(a), program.reg_of(b)), constant_of(a) + constant_of(b))


def constant_of(value):
    """A value's constant: itself, or the fallback of a Tex (or of a value made from one)."""
    return getattr(value, "fallback", value)


class Program:
    """One material's list of operations (op dicts for dial_core), shared by all its inputs."""

    def __init__(self):
        self.ops = []
        self._index = {}  # an op's frozen form -> its index: equal operations are emitted once

    def emit(self, op, **fields):
        entry = {"op": op, **fields}
        key = repr(sorted(entry.items()))
        if key not in self._index:
            self._index[key] = len(self.ops)
            self.ops.append(entry)
        return self._index[key]

    def constant(self, value):
        return self.emit("constant", value=tuple(float(v) for v in _rgba(value)))

    def reg_of(self, value):
        """The index holding ``value``: a Tex's, or a constant op's."""
        if isinstance(value, Tex):
            return value.reg
        return self.constant(value)

    def math(self, operation, a, b, c=None, clamp=False):
        return self.emit("math", operation=operation.lower(), a=a, b=b, c=a if c is None else c, clamp=clamp)

    def rollback(self, length):
        """Drops the operations from ``length`` on (a graph that turned out unsupported)."""
        del self.ops[length:]
        self._index = {key: i for key, i in self._index.items() if i < length}

    def as_dict(self, bindings):
        return {"ops": list(self.ops), "bindings": bindings}


def _rgba(value):
    """A constant as four floats: a scalar repeated (alpha 1), a vector or colour padded."""
    if isinstance(value, (int, float)):
        return (float(value),) * 3 + (1.0,)
    values = tuple(float(v) for v in value)
    if len(values) == 1:
        return values * 3 + (1.0,)
    return (values + (0.0, 0.0, 0.0, 1.0)[len(values) :])[:4]


class Reg(int):
    """A value the program computes, inside the compiler (constants are 4-tuples)."""


class GraphCompiler:
    """Compiles node outputs into ``program``; ``inputs`` is the scene's SurfaceInputs."""

    def __init__(self, program, inputs, ctx):
        self.program = program
        self.inputs = inputs
        self.ctx = ctx
        self._memo = {}

    # -- reading sockets

    def socket(self, socket, groups):
        """The value at an input socket, converted to its type: a 4-tuple or a Reg."""
        source, out_socket, source_groups, holder = find_source(socket, groups)
        if source is None:
            value = own_value(holder) if holder is not None else own_value(socket)
            return _rgba(0.0 if value is None else _plain(value))
        value = self.output(source, out_socket, source_groups)
        return self.convert(value, out_socket.type, socket.type)

    def input(self, node, key, groups):
        """The node's input by identifier (or index), compiled."""
        socket = node.inputs[key] if isinstance(key, int) else _by_identifier(node.inputs, key)
        return self.socket(socket, groups)

    def output(self, node, out_socket, groups):
        key = (node.as_pointer(), out_socket.identifier, tuple(g.as_pointer() for g in groups))
        if key not in self._memo:
            if node.bl_idname in ("ShaderNodeValue", "ShaderNodeRGB"):
                self._memo[key] = _rgba(_plain(out_socket.default_value))
            else:
                compile_node = NODE_COMPILERS.get(node.bl_idname)
                if compile_node is None:
                    raise Unsupported(node)
                self._memo[key] = compile_node(self, node, out_socket.identifier, groups)
        return self._memo[key]

    def reset_memo(self):
        self._memo = {}

    # -- building values

    def reg(self, value):
        return value if isinstance(value, Reg) else Reg(self.program.constant(value))

    def emit(self, op, **fields):
        return Reg(self.program.emit(op, **fields))

    def math(self, operation, a, b=None, c=None, clamp=False):
        a = self.reg(a)
        b = a if b is None else self.reg(b)
        c = a if c is None else self.reg(c)
        return Reg(self.program.math(operation, a, b, c, clamp))

    def channel(self, value, index):
        if isinstance(value, Reg):
            return self.emit("channel", input=value, channel=index)
        return _rgba(value[index])

    def convert(self, value, from_type, to_type):
        """A value of socket type ``from_type`` as an input of ``to_type`` reads it (Blender's
        implicit conversions)."""
        to_scalar, from_scalar = to_type in SCALAR_TYPES, from_type in SCALAR_TYPES
        if to_scalar and not from_scalar:
            if from_type == "RGBA":
                return self.luminance(value)
            return self.average(value)
        if from_scalar and not to_scalar and isinstance(value, Reg):
            return self.emit("combine", x=value, y=value, z=value)
        return value

    def luminance(self, value):
        if isinstance(value, Reg):
            return self.emit("luminance", input=value)
        return _rgba(sum(w * c for w, c in zip(LUMA, value[:3])))

    def average(self, value):
        if isinstance(value, Reg):
            total = self.math(
                "ADD", self.math("ADD", self.channel(value, 0), self.channel(value, 1)), self.channel(value, 2)
            )
            return self.math("MULTIPLY", total, 1.0 / 3.0)
        return _rgba(sum(value[:3]) / 3.0)

    def uv(self, name):
        return self.emit("uv", map=self.inputs.uv_slot(name))


def _plain(value):
    try:
        return tuple(float(v) for v in value)
    except TypeError:
        return float(value)


def _by_identifier(sockets, identifier):
    for socket in sockets:
        if socket.identifier == identifier:
            return socket
    return sockets[identifier]  # by name


# ---------------------------------------------------------------------------
# What material.py calls


def material_input(node, name, groups, ctx, kind):
    """A BSDF input as ``kind`` ("color": RGB, "float"): a constant, or a Tex when a graph Dial
    compiles drives it; None when the node has no such input. Unsupported graphs keep the
    input's own value, with a warning."""
    socket = node.inputs.get(name)
    if socket is None:
        return None
    own = own_value(socket)
    fallback = _as_kind(_rgba(0.0 if own is None else _plain(own)), kind)
    source, _out, _groups, _holder = find_source(socket, groups)
    if source is None:
        value = own_value(_holder) if _holder is not None else own
        return fallback if value is None else _as_kind(_rgba(_plain(value)), kind)
    compiler = ctx.compiler
    length = len(compiler.program.ops)
    try:
        value = compiler.socket(socket, groups)
    except Unsupported as error:
        compiler.program.rollback(length)
        compiler.reset_memo()
        culprit = f"the {error.node.bl_label} node '{error.node.name}'"
        if error.what:
            culprit = f"'{error.node.name}' ({error.node.bl_label}), with {error.what}"
        ctx.warn(
            f"input '{name}' of '{node.name}' is driven by {culprit}, which Dial cannot evaluate; "
            f"using the input's own value"
        )
        return fallback
    if isinstance(value, Reg):
        return Tex(compiler.program, int(value), fallback)
    return _as_kind(value, kind)


def _as_kind(rgba, kind):
    return tuple(rgba[:3]) if kind in ("color", "vector") else float(rgba[0])


# ---------------------------------------------------------------------------
# Node compilers: (compiler, node, output identifier, groups) -> 4-tuple or Reg


def compile_image(c, node, output, groups):
    image = node.image
    if node.projection != "FLAT":
        raise Unsupported(node, f"the {node.projection.title()} projection")
    if image is None:
        c.ctx.warn(f"the Image Texture node '{node.name}' has no image; rendered magenta, as Cycles does")
        return _missing(output)
    images = c.inputs.images
    tiles = images.tiles_of(image) if image.source == "TILED" else None
    if image.source == "TILED" and tiles is None:
        c.ctx.warn(f"the UDIM tiles of '{image.name}' cannot be read from files; its first tile is used everywhere")
    tiled = tiles is not None
    if tiles is None:
        index = images.index_of(image)
        if index is None:
            return _missing(output)
        tiles = [(1001, index)]
    linked = _by_identifier(node.inputs, "Vector")
    vector = c.reg(c.socket(linked, groups) if find_source(linked, groups)[0] is not None else c.uv(""))
    sampling = {
        "interpolation": INTERPOLATIONS.get(node.interpolation, "linear"),
        "extension": EXTENSIONS.get(node.extension, "repeat"),
    }
    if tiled:
        texel = c.emit("tiled_image", vector=vector, tiles=[list(t) for t in tiles], **sampling)
    else:
        texel = c.emit("image", vector=vector, image=tiles[0][1], **sampling)
    if output == "Alpha":
        return c.channel(texel, 3)
    if _associates_alpha(node, image, any(images.has_alpha[i] for _, i in tiles)):
        return c.emit("vector_math", operation="scale", a=texel, b=c.channel(texel, 3))
    return texel


def _missing(output):
    return _rgba(MISSING_TEXTURE_COLOR[3] if output == "Alpha" else MISSING_TEXTURE_COLOR)


def _associates_alpha(node, image, has_alpha):
    """Cycles' Color output is rgb x alpha unless the Alpha output is used or the alpha is not
    a coverage (Channel Packed, None, Non-Color data)."""
    if not has_alpha or node.outputs["Alpha"].is_linked:
        return False
    if image.alpha_mode in ("CHANNEL_PACKED", "NONE"):
        return False
    return not getattr(image.colorspace_settings, "is_data", False)


def compile_uv_map(c, node, output, groups):
    return c.uv(node.uv_map)


def compile_texture_coordinate(c, node, output, groups):
    """UV: the active render UV map. Generated (the mesh's texture space, 0 to 1 over its
    bounds) and Object (object-space position): attributes the geometry export computes."""
    if output == "UV":
        return c.uv("")
    if output == "Generated" or (output == "Object" and node.object is None):
        return c.emit("attribute", attribute=c.inputs.attribute_slot(GENERATED if output == "Generated" else OBJECT))
    if output == "Object":
        raise Unsupported(node, "its Object output in another object's space")
    raise Unsupported(node, f"its {output} output")


def compile_color_attribute(c, node, output, groups):
    value = c.emit("attribute", attribute=c.inputs.attribute_slot(node.layer_name))
    return c.channel(value, 3) if output == "Alpha" else value


def compile_attribute(c, node, output, groups):
    if node.attribute_type != "GEOMETRY":
        raise Unsupported(node, f"type {node.attribute_type.title()}")
    if not node.attribute_name:
        return _rgba(0.0)
    value = c.emit("attribute", attribute=c.inputs.attribute_slot(node.attribute_name))
    if output == "Alpha":
        return c.channel(value, 3)
    if output == "Fac":
        return c.average(value)
    return value


def compile_mapping(c, node, output, groups):
    names = ("Location", "Rotation", "Scale")
    if any(find_source(_by_identifier(node.inputs, n), groups)[0] is not None for n in names):
        raise Unsupported(node, "linked Location, Rotation or Scale")
    location, rotation, scale = (mathutils.Vector(_by_identifier(node.inputs, n).default_value) for n in names)
    matrix, translate, normalize = mapping_matrix(node.vector_type, location, rotation, scale)
    vector = c.reg(c.input(node, "Vector", groups))
    return c.emit("mapping", vector=vector, matrix=matrix, translate=translate, normalize=normalize)


def mapping_matrix(vector_type, location, rotation, scale):
    """(16 floats row-major, translate, normalize) of Blender's Mapping node (Cycles' svm_mapping)."""
    rot = mathutils.Euler(rotation, "XYZ").to_matrix()
    safe_inverse = mathutils.Vector([1.0 / s if s != 0.0 else 0.0 for s in scale])
    if vector_type == "TEXTURE":
        linear = mathutils.Matrix.Diagonal(safe_inverse) @ rot.transposed()
        offset = -(linear @ location)
    elif vector_type == "NORMAL":
        linear, offset = rot @ mathutils.Matrix.Diagonal(safe_inverse), mathutils.Vector((0.0, 0.0, 0.0))
    else:  # POINT, VECTOR
        linear = rot @ mathutils.Matrix.Diagonal(scale)
        offset = location if vector_type == "POINT" else mathutils.Vector((0.0, 0.0, 0.0))
    full = linear.to_4x4()
    full.translation = offset
    flat = [float(full[row][col]) for row in range(4) for col in range(4)]
    return flat, vector_type in ("POINT", "TEXTURE"), vector_type == "NORMAL"


def compile_math(c, node, output, groups):
    if node.operation not in MATH_OPERATIONS:
        raise Unsupported(node, f"the {node.operation.title().replace('_', ' ')} operation")
    a, b, third = (c.input(node, i, groups) for i in range(3))
    return c.math(node.operation, a, b, third, clamp=node.use_clamp)


def compile_vector_math(c, node, output, groups):
    if node.operation not in VECTOR_OPERATIONS or output != "Vector":
        raise Unsupported(node, f"the {node.operation.title()} operation")
    a = c.input(node, 0, groups)
    b = c.input(node, "Scale" if node.operation == "SCALE" else 1, groups)
    return c.emit("vector_math", operation=node.operation.lower(), a=c.reg(a), b=c.reg(b))


def compile_clamp(c, node, output, groups):
    value, low, high = (c.input(node, name, groups) for name in ("Value", "Min", "Max"))
    if node.clamp_type == "RANGE":
        low, high = c.math("MINIMUM", low, high), c.math("MAXIMUM", low, high)
    return c.math("MINIMUM", c.math("MAXIMUM", value, low), high)


def compile_map_range(c, node, output, groups):
    if node.data_type != "FLOAT" or node.interpolation_type != "LINEAR":
        raise Unsupported(node, f"type {node.data_type.title()} and {node.interpolation_type.title()} interpolation")
    value, from_min, from_max, to_min, to_max = (
        c.input(node, name, groups) for name in ("Value", "From Min", "From Max", "To Min", "To Max")
    )
    factor = c.math("DIVIDE", c.math("SUBTRACT", value, from_min), c.math("SUBTRACT", from_max, from_min))
    result = c.math("MULTIPLY_ADD", factor, c.math("SUBTRACT", to_max, to_min), to_min)
    if node.clamp:
        low, high = c.math("MINIMUM", to_min, to_max), c.math("MAXIMUM", to_min, to_max)
        result = c.math("MINIMUM", c.math("MAXIMUM", result, low), high)
    return result


def compile_gamma(c, node, output, groups):
    color, gamma = c.input(node, "Color", groups), c.input(node, "Gamma", groups)
    x, y, z = (c.math("POWER", c.channel(color, i), gamma) for i in range(3))
    return c.emit("combine", x=x, y=y, z=z)


def compile_mix(c, node, output, groups):
    if node.data_type == "FLOAT":
        a, b = c.input(node, "A_Float", groups), c.input(node, "B_Float", groups)
        return _lerp(c, c.input(node, "Factor_Float", groups), a, b, node.clamp_factor)
    if node.data_type == "VECTOR":
        if node.factor_mode != "UNIFORM":
            raise Unsupported(node, "a non-uniform factor")
        a, b = c.input(node, "A_Vector", groups), c.input(node, "B_Vector", groups)
        return _lerp(c, c.input(node, "Factor_Float", groups), a, b, node.clamp_factor)
    if node.data_type != "RGBA":
        raise Unsupported(node, f"type {node.data_type.title()}")
    a, b = c.input(node, "A_Color", groups), c.input(node, "B_Color", groups)
    return _blend(c, node, c.input(node, "Factor_Float", groups), a, b, node.clamp_factor, node.clamp_result)


def compile_mix_rgb(c, node, output, groups):
    a, b = c.input(node, "Color1", groups), c.input(node, "Color2", groups)
    return _blend(c, node, c.input(node, "Fac", groups), a, b, True, node.use_clamp)


def _lerp(c, factor, a, b, clamp_factor):
    return c.emit("lerp", factor=c.reg(factor), a=c.reg(a), b=c.reg(b), clamp_factor=bool(clamp_factor))


def _blend(c, node, factor, a, b, clamp_factor, clamp_result):
    if node.blend_type not in BLENDS:
        raise Unsupported(node, f"the {node.blend_type.title()} blend")
    return c.emit(
        "mix",
        blend=node.blend_type.lower(),
        factor=c.reg(factor),
        a=c.reg(a),
        b=c.reg(b),
        clamp_factor=bool(clamp_factor),
        clamp_result=bool(clamp_result),
    )


def compile_color_ramp(c, node, output, groups):
    ramp = node.color_ramp
    interpolation = RAMP_INTERPOLATIONS.get(ramp.interpolation)
    if interpolation is None:
        c.ctx.warn(f"Color Ramp '{node.name}': {ramp.interpolation.title()} interpolation is read as Linear")
        interpolation = "linear"
    if ramp.color_mode != "RGB" and interpolation != "constant":
        c.ctx.warn(f"Color Ramp '{node.name}': colours are interpolated in RGB, not {ramp.color_mode}")
    stops = sorted((float(e.position), tuple(float(v) for v in e.color)) for e in ramp.elements)
    value = c.emit(
        "ramp",
        factor=c.reg(c.input(node, "Fac", groups)),
        positions=tuple(p for p, _ in stops),
        colors=tuple(color for _, color in stops),
        interpolation=interpolation,
    )
    return c.channel(value, 3) if output == "Alpha" else value


def compile_separate(c, node, output, groups):
    if getattr(node, "mode", "RGB") != "RGB":
        raise Unsupported(node, f"mode {node.mode}")
    names = {"Red": 0, "Green": 1, "Blue": 2, "X": 0, "Y": 1, "Z": 2}
    source = c.input(node, 0, groups)
    return c.channel(source, names[output])


def compile_combine(c, node, output, groups):
    if getattr(node, "mode", "RGB") != "RGB":
        raise Unsupported(node, f"mode {node.mode}")
    x, y, z = (c.input(node, i, groups) for i in range(3))
    if not any(isinstance(v, Reg) for v in (x, y, z)):
        return (x[0], y[0], z[0], 1.0)
    return c.emit("combine", x=c.reg(x), y=c.reg(y), z=c.reg(z))


def compile_invert(c, node, output, groups):
    factor, color = c.input(node, "Fac", groups), c.input(node, "Color", groups)
    return c.emit("invert", factor=c.reg(factor), color=c.reg(color))


def compile_normal_map(c, node, output, groups):
    if node.space not in ("TANGENT", "WORLD", "OBJECT"):
        raise Unsupported(node, f"the {node.space.title().replace('_', ' ')} space")
    color, strength = c.reg(c.input(node, "Color", groups)), c.reg(c.input(node, "Strength", groups))
    if node.space == "WORLD":
        return c.emit("normal_map", color=color, strength=strength, space="world")
    if node.space == "OBJECT":
        axes = tuple(c.inputs.attribute_slot(name) for name in OBJECT_AXES)
        return c.emit("normal_map", color=color, strength=strength, space="object", axes=axes)
    tangent = c.inputs.tangent_slot(node.uv_map)
    return c.emit("normal_map", color=color, strength=strength, space="tangent", tangent=tangent)


def compile_bump(c, node, output, groups):
    """The Bump node: the core differentiates the height's graph along the surface (Normal
    input: a normal map under the bump, or the interpolated normal when unlinked)."""
    fields = {
        "height": c.reg(c.input(node, "Height", groups)),
        "strength": c.reg(c.input(node, "Strength", groups)),
        "distance": c.reg(c.input(node, "Distance", groups)),
        "invert": bool(node.invert),
    }
    if input_is_linked(node, "Normal", groups):
        fields["normal"] = c.reg(c.input(node, "Normal", groups))
    return c.emit("bump", **fields)


def compile_rgb_to_bw(c, node, output, groups):
    return c.luminance(c.input(node, "Color", groups))


NODE_COMPILERS = {
    "ShaderNodeTexImage": compile_image,
    "ShaderNodeUVMap": compile_uv_map,
    "ShaderNodeTexCoord": compile_texture_coordinate,
    "ShaderNodeVertexColor": compile_color_attribute,
    "ShaderNodeAttribute": compile_attribute,
    "ShaderNodeMapping": compile_mapping,
    "ShaderNodeMath": compile_math,
    "ShaderNodeVectorMath": compile_vector_math,
    "ShaderNodeClamp": compile_clamp,
    "ShaderNodeMapRange": compile_map_range,
    "ShaderNodeGamma": compile_gamma,
    "ShaderNodeMix": compile_mix,
    "ShaderNodeMixRGB": compile_mix_rgb,
    "ShaderNodeValToRGB": compile_color_ramp,
    "ShaderNodeSeparateColor": compile_separate,
    "ShaderNodeSeparateXYZ": compile_separate,
    "ShaderNodeCombineColor": compile_combine,
    "ShaderNodeCombineXYZ": compile_combine,
    "ShaderNodeInvert": compile_invert,
    "ShaderNodeRGBToBW": compile_rgb_to_bw,
    "ShaderNodeNormalMap": compile_normal_map,
    "ShaderNodeBump": compile_bump,
}
