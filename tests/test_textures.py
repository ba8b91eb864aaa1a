"""Image textures and the node graphs between them and a BSDF (addon/sync/texture.py,
image.py, the UV and attribute export of mesh.py): what the export sends, and renders
against Cycles where the physics is the same (Lambertian, so only the texture lookups can
differ; block z-tests as in tests/test_cycles.py)."""

import math
import os
import sys

import bpy
import numpy as np
import pytest

import cycles_reference
import helpers

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blend_scenes"))
import corpus_scenes  # noqa: E402
from dial.sync import SyncWarnings, sync_depsgraph
from dial.sync.image import ImageTable
from dial.sync.material import MaterialTable
from dial.sync.texture import SurfaceInputs

SIZE = 64
SEEDS = (11, 12, 13, 14)


def byte_image(name, rgba_rows, colorspace="sRGB"):
    """An 8-bit image from rows of RGBA values (bottom row first), in memory."""
    height, width = len(rgba_rows), len(rgba_rows[0])
    image = bpy.data.images.new(name, width, height, alpha=True)
    image.colorspace_settings.name = colorspace
    image.pixels.foreach_set(np.asarray(rgba_rows, dtype=np.float32).ravel())
    image.pack()  # kept in the file, as a user's packed texture (Cycles reads it from there too)
    return image


def uniform_world(scene, rgba):
    """A world of one Background colour (Strength 1)."""
    world = bpy.data.worlds.new("World")
    world.node_tree.nodes["Background"].inputs["Color"].default_value = rgba
    scene.world = world
    return world


def checker(name="Checker", colorspace="sRGB"):
    rows = [
        [(0.9, 0.1, 0.1, 1.0), (0.1, 0.9, 0.1, 1.0), (0.1, 0.1, 0.9, 1.0), (0.9, 0.9, 0.1, 1.0)],
        [(0.2, 0.2, 0.2, 1.0), (0.8, 0.8, 0.8, 1.0), (0.5, 0.1, 0.7, 1.0), (0.1, 0.6, 0.6, 1.0)],
        [(0.6, 0.3, 0.0, 1.0), (0.0, 0.3, 0.6, 1.0), (1.0, 1.0, 1.0, 1.0), (0.05, 0.05, 0.05, 1.0)],
        [(0.3, 0.9, 0.5, 1.0), (0.9, 0.5, 0.3, 1.0), (0.5, 0.3, 0.9, 1.0), (0.7, 0.7, 0.2, 1.0)],
    ]
    return byte_image(name, rows, colorspace)


def textured_material(name, image, inputs="Base Color", bsdf="ShaderNodeBsdfPrincipled"):
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    for node in list(tree.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            tree.nodes.remove(node)
    shader = tree.nodes.new(bsdf)
    tree.links.new(shader.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    texture = tree.nodes.new("ShaderNodeTexImage")
    texture.image = image
    texture.interpolation = "Closest"
    for name_ in [inputs] if isinstance(inputs, str) else inputs:
        tree.links.new(texture.outputs["Color"], shader.inputs[name_])
    return material, shader, texture


def uv_quad(name, center, material, uv_name="UVMap"):
    """helpers.quad (2 m, facing +z) with a UV map spanning the texture once: (0, 0) at its
    -x -y corner, (1, 1) at +x +y."""
    obj = helpers.quad(name, center, 1.0, 1.0, materials=[material])
    layer = obj.data.uv_layers.new(name=uv_name)
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    for loop in obj.data.loops:
        layer.uv[loop.index].vector = corners[loop.vertex_index]
    return obj


def texture_warnings(data):
    return [w for w in data.warnings if "no lights" not in w]


def export(scene):
    helpers.add_camera((0.0, 0.0, 5.0)) if scene.camera is None else None
    return sync_depsgraph(bpy.context.evaluated_depsgraph_get())


# ---------------------------------------------------------------------------
# What the export sends


def test_an_image_on_base_color_binds_every_layer_that_takes_the_colour(clean_scene):
    image = checker()
    material, principled, _ = textured_material("Painted", image)
    principled.inputs["Metallic"].default_value = 0.5
    uv_quad("Floor", (0, 0, 0), material)
    data = export(clean_scene)
    (converted,) = [m for m in data.materials if m["name"] == "Painted"]
    ops, bindings = converted["textures"]["ops"], converted["textures"]["bindings"]
    assert [op["op"] for op in ops] == ["uv", "image"]
    assert ops[1]["interpolation"] == "closest" and ops[1]["extension"] == "repeat"
    colored = {(b["component"], b["layer"]) for b in bindings if b["input"] == "layer_color"}
    # metal: its reflect layer; dielectric: the diffuse base (the specular layer is tinted white)
    metal, dielectric = converted["components"]
    assert colored == {(0, len(metal["layers"]) - 1), (1, len(dielectric["layers"]) - 1)}
    assert all(b["value"] == 1 for b in bindings)
    (sent,) = data.images
    assert sent["colorspace"] == "srgb" and sent["pixels"].dtype == np.uint8 and sent["pixels"].shape == (4, 4, 4)
    # bottom row first, as Blender holds it: texel (0, 0) is the first row's first colour
    assert tuple(sent["pixels"][0, 0]) == (230, 26, 26, 255)
    assert data.uv_maps[0].shape == (2, 3, 2) and data.uv_maps[0].dtype == np.float32
    assert not texture_warnings(data)


def test_an_image_used_by_two_materials_crosses_once(clean_scene):
    image = checker()
    first, _, _ = textured_material("A", image)
    second, _, _ = textured_material("B", image, bsdf="ShaderNodeBsdfDiffuse", inputs="Color")
    uv_quad("Left", (-1.5, 0, 0), first)
    uv_quad("Right", (1.5, 0, 0), second)
    data = export(clean_scene)
    assert len(data.images) == 1
    assert len(data.uv_maps) == 1 and data.uv_maps[0].shape == (4, 3, 2)


def test_colour_spaces_and_float_images_are_sent_as_blender_holds_them(clean_scene):
    warnings = SyncWarnings()
    table = ImageTable(warnings)
    data = checker("Data", colorspace="Non-Color")
    hdr = bpy.data.images.new("HDR", 2, 1, alpha=True, float_buffer=True)
    hdr.pixels.foreach_set(np.array([4.0, 2.0, 1.0, 1.0, 0.5, 0.25, 0.125, 0.5], dtype=np.float32))
    assert table.index_of(data) == 0 and table.index_of(hdr) == 1 and table.index_of(data) == 0
    assert table.images[0]["colorspace"] == "linear" and table.images[0]["pixels"].dtype == np.uint8
    pixels = table.images[1]["pixels"]
    assert table.images[1]["colorspace"] == "linear" and pixels.dtype == np.float32
    assert pixels[0, 0] == pytest.approx((4.0, 2.0, 1.0, 1.0))
    # Blender's float buffers hold premultiplied alpha; the core's images are straight
    assert pixels[0, 1] == pytest.approx((1.0, 0.5, 0.25, 0.5))
    assert table.has_alpha == [False, True]
    assert not list(warnings)


def test_an_image_without_pixels_is_magenta_with_a_warning(clean_scene):
    missing = bpy.data.images.new("wood.png", 4, 4)
    missing.source, missing.filepath = "FILE", "/nonexistent/wood.png"
    material, _, _ = textured_material("Lost", missing)
    uv_quad("Floor", (0, 0, 0), material)
    data = export(clean_scene)
    (converted,) = [m for m in data.materials if m["name"] == "Lost"]
    assert "textures" not in converted
    assert converted["components"][0]["layers"][-1]["color"] == pytest.approx((1.0, 0.0, 1.0))
    assert any("Image 'wood.png'" in w and "magenta" in w for w in data.warnings), list(data.warnings)


def test_metallic_and_roughness_from_a_packed_map_drive_weights_and_kappa(clean_scene):
    """glTF's metal-roughness map: Separate Color's green to Roughness, blue to Metallic."""
    image = checker("MetalRough", colorspace="Non-Color")
    material, principled, texture = textured_material("Metal", image, inputs=())
    tree = material.node_tree
    separate = tree.nodes.new("ShaderNodeSeparateColor")
    tree.links.new(texture.outputs["Color"], separate.inputs["Color"])
    tree.links.new(separate.outputs["Green"], principled.inputs["Roughness"])
    tree.links.new(separate.outputs["Blue"], principled.inputs["Metallic"])
    uv_quad("Floor", (0, 0, 0), material)
    data = export(clean_scene)
    (converted,) = [m for m in data.materials if m["name"] == "Metal"]
    ops, bindings = converted["textures"]["ops"], converted["textures"]["bindings"]
    weights = {b["component"]: b["value"] for b in bindings if b["input"] == "component_weight"}
    assert set(weights) == {0, 1}
    # dielectric weight = 1 - metallic, metallic held to [0, 1]
    one_minus = ops[weights[1]]
    assert one_minus["op"] == "math" and one_minus["operation"] == "subtract" and one_minus["b"] == weights[0]
    assert ops[weights[0]]["clamp"] is True
    rough = [(b["component"], b["layer"]) for b in bindings if b["input"] == "layer_roughness"]
    assert rough == [(0, 0), (1, 0)]  # the metal layer, the specular layer (the diffuse base has none)
    blue = ops[ops[weights[0]]["a"]]
    assert blue == {"op": "channel", "input": 1, "channel": 2}


def test_a_texture_of_constants_compiles_and_a_procedural_one_warns(clean_scene):
    material = bpy.data.materials.new("Maths")
    tree = material.node_tree
    principled = tree.nodes["Principled BSDF"]
    value = tree.nodes.new("ShaderNodeValue")
    value.outputs[0].default_value = 0.25
    math_node = tree.nodes.new("ShaderNodeMath")
    math_node.operation = "MULTIPLY"
    math_node.inputs[1].default_value = 2.0
    tree.links.new(value.outputs[0], math_node.inputs[0])
    tree.links.new(math_node.outputs[0], principled.inputs["Roughness"])
    noise = tree.nodes.new("ShaderNodeTexNoise")
    tree.links.new(noise.outputs["Fac"], principled.inputs["Metallic"])
    warnings = SyncWarnings()
    table = MaterialTable(warnings, SurfaceInputs(ImageTable(warnings)))
    converted = table.materials[table.index_of(material)]
    ops = converted["textures"]["ops"]
    assert ops[-1] == {"op": "math", "operation": "multiply", "a": 0, "b": 1, "c": 2, "clamp": False}
    assert [op["value"][0] for op in ops[:3]] == [0.25, 2.0, 0.5]  # the third input, unused by Multiply
    (warning,) = list(warnings)
    assert "'Metallic'" in warning and "Noise Texture" in warning


def test_a_missing_named_uv_map_reads_zero_with_a_warning(clean_scene):
    image = checker()
    material, _, texture = textured_material("Named", image)
    uv = material.node_tree.nodes.new("ShaderNodeUVMap")
    uv.uv_map = "Decals"
    material.node_tree.links.new(uv.outputs["UV"], texture.inputs["Vector"])
    uv_quad("Floor", (0, 0, 0), material)
    data = export(clean_scene)
    assert np.all(data.uv_maps[0] == 0.0)
    assert any("Object 'Floor' has no UV map 'Decals'" in w for w in data.warnings), list(data.warnings)


# ---------------------------------------------------------------------------
# Renders against Cycles


def by_identifier(sockets, identifier):
    return next(socket for socket in sockets if socket.identifier == identifier)


def graph_scene():
    """Two Lambertian quads under a uniform world: one shows a checker through Mapping
    (Texture type, rotated and scaled), Separate/Combine, Math, a Color Ramp and a Mix with a
    colour attribute; the other is the same quad mirrored (scale -1), so its UV corners are
    reversed with its winding."""
    scene = helpers.factory_empty_scene()
    uniform_world(scene, (1.0, 1.0, 1.0, 1.0))
    image = checker()
    material, diffuse, texture = textured_material("Graph", image, inputs=(), bsdf="ShaderNodeBsdfDiffuse")
    tree = material.node_tree
    nodes, links = tree.nodes, tree.links
    coords = nodes.new("ShaderNodeTexCoord")
    mapping = nodes.new("ShaderNodeMapping")
    mapping.vector_type = "TEXTURE"
    mapping.inputs["Location"].default_value = (0.1, -0.2, 0.0)
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(20.0))
    mapping.inputs["Scale"].default_value = (0.7, 0.5, 1.0)
    links.new(coords.outputs["UV"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], texture.inputs["Vector"])
    separate = nodes.new("ShaderNodeSeparateColor")
    links.new(texture.outputs["Color"], separate.inputs["Color"])
    boost = nodes.new("ShaderNodeMath")
    boost.operation, boost.use_clamp = "MULTIPLY", True
    boost.inputs[1].default_value = 1.6
    links.new(separate.outputs["Red"], boost.inputs[0])
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.05, 0.2, 0.6, 1.0)
    ramp.color_ramp.elements[1].color = (0.9, 0.8, 0.3, 1.0)
    ramp.color_ramp.elements[1].position = 0.8
    links.new(boost.outputs[0], ramp.inputs["Fac"])
    combine = nodes.new("ShaderNodeCombineColor")
    links.new(separate.outputs["Green"], combine.inputs["Red"])
    links.new(separate.outputs["Blue"], combine.inputs["Green"])
    links.new(ramp.outputs["Color"], combine.inputs["Blue"])  # colour into a scalar: its luminance
    attribute = nodes.new("ShaderNodeVertexColor")
    mix = nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
    by_identifier(mix.inputs, "Factor_Float").default_value = 0.6
    links.new(combine.outputs["Color"], by_identifier(mix.inputs, "A_Color"))
    links.new(attribute.outputs["Color"], by_identifier(mix.inputs, "B_Color"))
    overlay = nodes.new("ShaderNodeMix")
    overlay.data_type, overlay.blend_type = "RGBA", "OVERLAY"
    links.new(by_identifier(mix.outputs, "Result_Color"), by_identifier(overlay.inputs, "A_Color"))
    links.new(ramp.outputs["Color"], by_identifier(overlay.inputs, "B_Color"))
    links.new(separate.outputs["Red"], by_identifier(overlay.inputs, "Factor_Float"))
    links.new(by_identifier(overlay.outputs, "Result_Color"), diffuse.inputs["Color"])
    for name, scale in (("Plain", 1.0), ("Mirrored", -1.0)):
        obj = uv_quad(name, (-1.05, 0.0, 0.0), material)  # the mirrored one ends up at +1.05
        obj.scale.x = scale
        colors = obj.data.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
        for i, c in enumerate([(1.0, 0.3, 0.3, 1.0), (0.3, 1.0, 0.3, 1.0), (0.3, 0.3, 1.0, 1.0), (1.0, 1.0, 1.0, 1.0)]):
            colors.data[i].color = c
    helpers.add_camera((0.0, 0.0, 5.2), lens=40.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_a_node_graph_on_two_quads_agrees_with_cycles():
    scene = graph_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not data.warnings, list(data.warnings)
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 128, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 128, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree("texture graph, path", dial_runs, cycles_runs, SIZE)
    # The gate sees the graph: the plain checker (the image straight into Color) is far off.
    tree = bpy.data.materials["Graph"].node_tree
    tree.links.new(tree.nodes["Image Texture"].outputs["Color"], tree.nodes["Diffuse BSDF"].inputs["Color"])
    plain = helpers.render_dial(scene, SIZE, SIZE, 32, 1, "path", 4)
    assert cycles_reference.block_means(np.abs(plain - np.mean(cycles_runs, axis=0)), 8).max() > 0.1


def emission_scene():
    """A checker as Emission Color (Strength 6) on a quad tilted towards a diffuse floor: seen
    by the camera and lighting the floor, in the dark."""
    scene = helpers.factory_empty_scene()
    material, principled, _ = textured_material("Screen", checker(), inputs="Emission Color")
    principled.inputs["Emission Strength"].default_value = 6.0
    principled.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    principled.inputs["Specular IOR Level"].default_value = 0.0
    screen = uv_quad("Screen", (0.0, 0.0, 0.0), material)
    screen.location, screen.rotation_euler = (0.0, 0.8, 1.0), (math.radians(-100.0), 0.0, 0.0)
    floor = helpers.quad("Floor", (0.0, 0.0, 0.0), 3.0, 3.0, materials=[helpers.diffuse_material("Floor")])
    floor.location.z = -0.2
    camera = helpers.add_camera((0.0, -4.5, 2.2), lens=35.0)
    camera.rotation_euler = (math.radians(68.0), 0.0, 0.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_an_emission_texture_is_sent_as_a_binding_and_not_warned_about(clean_scene):
    scene = emission_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    (screen,) = [m for m in data.materials if m["name"] == "Screen"]
    bindings = screen["textures"]["bindings"]
    (emission,) = [b for b in bindings if b["input"] == "emission"]
    scale = screen["textures"]["ops"][emission["value"]]
    assert scale["op"] == "vector_math" and scale["operation"] == "scale"
    assert scene is bpy.context.scene


def fence_scene():
    """A fence: a quad standing on a diffuse floor whose image's alpha (a 4 x 4 checker of 0
    and 1) drives a Mix Shader between a Transparent BSDF and a Diffuse BSDF of the image's
    colour, as a user wires a cut-out by hand; a low sun casts its shadow on the floor, a grey
    world fills in."""
    scene = helpers.factory_empty_scene()
    uniform_world(scene, (0.4, 0.45, 0.5, 1.0))
    rows = [[(0.8, 0.5 + 0.1 * y, 0.2, float((x + y) % 2)) for x in range(4)] for y in range(4)]
    material, diffuse, texture = textured_material(
        "Fence", byte_image("Fence", rows), inputs="Color", bsdf="ShaderNodeBsdfDiffuse"
    )
    tree = material.node_tree
    mix = tree.nodes.new("ShaderNodeMixShader")
    tree.links.new(texture.outputs["Alpha"], mix.inputs["Fac"])
    tree.links.new(tree.nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[1])
    tree.links.new(diffuse.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    fence = uv_quad("Fence", (0.0, 0.0, 0.0), material)
    fence.location, fence.rotation_euler = (0.0, 0.0, 1.0), (math.radians(90.0), 0.0, 0.0)
    helpers.quad("Floor", (0.0, 0.0, 0.0), 4.0, 4.0, materials=[helpers.diffuse_material("Floor")])
    helpers.add_light(
        "Sun", "SUN", energy=3.0, rotation=(math.radians(-50.0), 0.0, math.radians(20.0)), angle=math.radians(1.0)
    )
    camera = helpers.add_camera((0.0, -6.0, 3.0), lens=32.0)
    camera.rotation_euler = (math.radians(70.0), 0.0, 0.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_a_fence_of_image_alpha_is_sent_as_a_textured_transparency(clean_scene):
    fence_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    (fence,) = [m for m in data.materials if m["name"] == "Fence"]
    inputs = [b["input"] for b in fence["textures"]["bindings"]]
    assert "transparency" in inputs and "component_weight" in inputs, inputs
    assert all(layer["kind"] == "reflect" for c in fence["components"] for layer in c["layers"]), "no see-through layer"


@pytest.mark.parametrize("integrator", ["path", "dial"])
def test_a_fence_of_image_alpha_and_its_shadow_agree_with_cycles(integrator):
    scene = fence_scene()
    helpers.ensure_registered()
    # Dial first: render_dial sets the scene's resolution, which Cycles then renders at.
    if integrator == "path":
        dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 128, seed, integrator, 4) for seed in SEEDS]
    else:
        # dial's error is block-correlated (VPLs): the spread of 16 seeds, as in test_corpus.
        dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, integrator, 4) for seed in range(16)]
    cycles_runs = [cycles_reference.render_cycles(scene, 128, seed, 4) for seed in SEEDS]
    if integrator == "path":
        cycles_reference.assert_runs_agree("fence, path", dial_runs, cycles_runs, SIZE)
    else:
        cycles_reference.assert_seed_spread_agrees("fence, dial", dial_runs, cycles_runs)


@pytest.mark.parametrize("integrator", ["path"])
def test_an_emission_texture_agrees_with_cycles(integrator):
    scene = emission_scene()
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 256, seed, integrator, 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree(f"emission texture, {integrator}", dial_runs, cycles_runs, SIZE)


# ---------------------------------------------------------------------------
# The world's Environment Texture


def hdri_scene(name="sunrise.exr", rotation_z=30.0):
    """A diffuse sphere on a diffuse floor under one of the HDRIs bpy ships, turned by a
    Mapping node (Generated coordinates, Point, rotation about z): its light, its shadow and
    the background the camera sees all come from the image."""
    scene = helpers.factory_empty_scene()
    corpus_scenes.hdri_world(scene, name, rotation_z, strength=0.8)
    grey = helpers.diffuse_material("Grey", (0.7, 0.7, 0.7))
    helpers.quad("Floor", (0.0, 0.0, 0.0), 3.0, 3.0, materials=[grey])
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6, location=(0.0, 0.0, 0.6), segments=48, ring_count=24)
    bpy.context.object.data.materials.append(grey)
    bpy.ops.object.shade_smooth()
    camera = helpers.add_camera((0.0, -4.0, 1.6), lens=30.0)
    camera.rotation_euler = (math.radians(80.0), 0.0, 0.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_an_hdri_world_is_sent_as_an_environment_and_not_averaged():
    hdri_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    assert data.world is None
    environment = data.environment
    assert environment["image"]["pixels"].shape == (512, 1024, 4) and environment["image"]["pixels"].dtype == np.float32
    assert environment["strength"] == pytest.approx((0.8, 0.8, 0.8))
    rotation = np.array(environment["rotation"]).reshape(3, 3)
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    assert rotation == pytest.approx(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), abs=1e-6)


@pytest.mark.parametrize("hdri", ["sunrise.exr", "forest.exr"])
def test_an_hdri_world_agrees_with_cycles(hdri):
    """Light, shadows and background from the image, against Cycles: the shadow's direction
    and the image's orientation are in every block's mean."""
    scene = hdri_scene(hdri)
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 256, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree(f"HDRI {hdri}, path", dial_runs, cycles_runs, SIZE)
    ratio = np.mean(dial_runs) / np.mean(cycles_runs)
    assert abs(ratio - 1.0) < 0.01, ratio


def test_an_hdri_world_agrees_with_cycles_with_the_defaults():
    """dial's VPLs leave the environment by its distribution too (the floor lights the sphere
    from below by them); its standard error from 16 seeds' spread (cycles_reference)."""
    scene = hdri_scene("sunrise.exr")
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "dial", 4) for seed in range(16)]
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, 4) for seed in SEEDS]
    cycles_reference.assert_seed_spread_agrees("HDRI sunrise.exr, dial", dial_runs, cycles_runs)


def test_a_sky_world_is_sent_as_its_settings_for_the_core_to_bake():
    scene = hdri_scene()
    world = corpus_scenes.sky_world(scene, "SINGLE_SCATTERING", 20.0, 75.0, strength=0.3)
    sky = world.node_tree.nodes["Sky Texture"]
    sky.altitude, sky.air_density, sky.aerosol_density, sky.ozone_density = 1500.0, 1.5, 2.0, 0.5
    sky.sun_size, sky.sun_intensity = math.radians(2.0), 3.0
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    assert data.world is None and "image" not in data.environment
    assert data.environment["sky"] == pytest.approx(
        {
            "model": "single_scattering",
            "sun_disc": True,
            "sun_size": math.radians(2.0),
            "sun_intensity": 3.0,
            "sun_elevation": math.radians(20.0),
            "sun_rotation": math.radians(75.0),
            "altitude": 1500.0,
            "air_density": 1.5,
            "aerosol_density": 2.0,
            "ozone_density": 0.5,
        }
    )
    assert data.environment["strength"] == pytest.approx((0.3, 0.3, 0.3))
    assert np.array(data.environment["rotation"]) == pytest.approx(np.eye(3).ravel())


def test_a_sky_mixed_with_an_hdri_keeps_the_sky_and_averages_the_image():
    scene = hdri_scene("forest.exr", rotation_z=0.0)
    tree = scene.world.node_tree
    image_background = tree.nodes["Background"]
    sky_background = tree.nodes.new("ShaderNodeBackground")
    sky = tree.nodes.new("ShaderNodeTexSky")
    tree.links.new(sky.outputs["Color"], sky_background.inputs["Color"])
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.25
    tree.links.new(image_background.outputs[0], mix.inputs[1])
    tree.links.new(sky_background.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["World Output"].inputs["Surface"])
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert data.environment["sky"]["model"] == "multiple_scattering"
    assert data.environment["strength"] == pytest.approx((0.25, 0.25, 0.25))
    assert data.world is not None and min(data.world) > 0.0  # the forest's mean, times 0.75 x 0.8
    assert any("the other as its average colour" in w for w in data.warnings), list(data.warnings)


def test_a_preetham_sky_is_sent_as_its_turbidity_and_sun_direction():
    scene = hdri_scene()
    world = corpus_scenes.sky_world(scene, "PREETHAM", 20.0, 75.0)
    world.node_tree.nodes["Sky Texture"].turbidity = 4.0
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    sky = data.environment["sky"]
    assert sky["model"] == "preetham" and set(sky) == {"model", "turbidity", "sun_direction"}
    assert sky["turbidity"] == pytest.approx(4.0)
    e, r = math.radians(20.0), math.radians(75.0)
    expected = (math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e))
    assert sky["sun_direction"] == pytest.approx(expected, abs=1e-6)


def test_a_preetham_sun_of_zero_length_is_warned_and_points_straight_up():
    scene = hdri_scene()
    world = corpus_scenes.sky_world(scene, "PREETHAM", 20.0, 75.0)
    world.node_tree.nodes["Sky Texture"].sun_direction = (0.0, 0.0, 0.0)
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert data.environment["sky"]["sun_direction"] == (0.0, 0.0, 1.0)
    assert any("is no direction; using straight up" in w for w in data.warnings), list(data.warnings)


def test_a_hosek_wilkie_sky_is_named_in_a_warning_and_falls_back_to_the_world_colour():
    scene = hdri_scene()
    corpus_scenes.sky_world(scene, "HOSEK_WILKIE", 20.0, 0.0)
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert data.environment is None
    assert any("Hosek Wilkie sky of 'Sky Texture' is not supported" in w for w in data.warnings), list(data.warnings)


# ---------------------------------------------------------------------------
# Normal maps


def striped_normal_map_material(name="Bumpy"):
    """A Diffuse BSDF whose Normal Map reads stripes tilted 30 degrees towards +u and -u in turn
    (an 8-bit Non-Color image of 4 texels, Closest)."""
    tilt = math.radians(30.0)
    left = (0.5 + 0.5 * math.sin(tilt), 0.5, 0.5 + 0.5 * math.cos(tilt), 1.0)
    right = (0.5 - 0.5 * math.sin(tilt), 0.5, 0.5 + 0.5 * math.cos(tilt), 1.0)
    stripes = byte_image("Stripes", [[left, right] * 2], colorspace="Non-Color")
    material, diffuse, texture = textured_material(name, stripes, inputs=(), bsdf="ShaderNodeBsdfDiffuse")
    normal_map = material.node_tree.nodes.new("ShaderNodeNormalMap")
    material.node_tree.links.new(texture.outputs["Color"], normal_map.inputs["Color"])
    material.node_tree.links.new(normal_map.outputs["Normal"], diffuse.inputs["Normal"])
    return material


def normal_map_scene():
    """Three Lambertian quads with one tangent-space normal map of stripes tilted 30 degrees
    towards +u and -u in turn (8-bit Non-Color, Closest), lit by a low sun from +x: one quad as
    built, one turned 90 degrees about z (its tangents turn with it), one mirrored in x."""
    scene = helpers.factory_empty_scene()
    material = striped_normal_map_material()
    uv_quad("Plain", (-2.2, 0.0, 0.0), material)
    turned = uv_quad("Turned", (0.0, 0.0, 0.0), material)
    turned.rotation_euler.z = math.radians(90.0)
    mirrored = uv_quad("Mirrored", (-2.2, 0.0, 0.0), material)
    mirrored.scale.x = -1.0  # ends up at +2.2
    sun = helpers.add_light("Sun", "SUN", energy=3.0, rotation=(0.0, math.radians(60.0), 0.0))
    sun.data.angle = math.radians(1.0)
    helpers.add_camera((0.0, 0.0, 7.5), lens=30.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def coordinates_scene(output):
    """A cube seen from a corner under a uniform white world, whose Lambertian colour is the
    checker looked up through the Texture Coordinate node's ``output`` (Generated, or Object
    through a Mapping that moves -1..1 to 0..1), on a mesh with a modifier (Bevel), scaled
    and turned: Generated follows the evaluated mesh's texture space, Object its own space."""
    scene = helpers.factory_empty_scene()
    uniform_world(scene, (1.0, 1.0, 1.0, 1.0))
    material, diffuse, texture = textured_material("Coords", checker(), inputs="Color", bsdf="ShaderNodeBsdfDiffuse")
    tree = material.node_tree
    coords = tree.nodes.new("ShaderNodeTexCoord")
    if output == "Object":
        mapping = tree.nodes.new("ShaderNodeMapping")
        mapping.inputs["Location"].default_value = (0.5, 0.5, 0.5)
        mapping.inputs["Scale"].default_value = (0.5, 0.5, 0.5)
        tree.links.new(coords.outputs["Object"], mapping.inputs["Vector"])
        tree.links.new(mapping.outputs["Vector"], texture.inputs["Vector"])
    else:
        tree.links.new(coords.outputs["Generated"], texture.inputs["Vector"])
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cube = bpy.context.active_object
    cube.data.materials.append(material)
    cube.modifiers.new("Bevel", "BEVEL").width = 0.2
    cube.scale, cube.rotation_euler = (1.0, 0.7, 1.3), (0.0, 0.0, math.radians(20.0))
    camera = helpers.add_camera((4.0, -4.0, 3.5), lens=35.0)
    camera.rotation_euler = (math.radians(60.0), 0.0, math.radians(45.0))
    scene.view_settings.view_transform = "Standard"
    return scene


@pytest.mark.parametrize("output", ["Generated", "Object"])
def test_generated_and_object_coordinates_agree_with_cycles(output):
    scene = coordinates_scene(output)
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not texture_warnings(data), list(data.warnings)
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    # Model tolerance 0.5 %: under a uniform world a convex cube's light has almost no noise left
    # (a cosine-weighted BSDF sample finds the world with weight 1), and blocks across the
    # checker's edges then resolve Dial 0.2-0.3 % below Cycles (max |z| 4.06 and 5.15 at 0 %,
    # Dial 0.7252 against 0.7265 and 0.6986 against 0.7007); a wrong coordinate space is > 5 %.
    cycles_reference.assert_runs_agree(
        f"{output} coordinates, path", dial_runs, cycles_runs, SIZE, model_tolerance=0.005
    )
    # The gate sees the coordinates: read through the UV map instead, the cube is far off.
    tree = bpy.data.materials["Coords"].node_tree
    for link in list(tree.nodes["Image Texture"].inputs["Vector"].links):
        tree.links.remove(link)
    by_uv = helpers.render_dial(scene, SIZE, SIZE, 32, 1, "path", 4)
    assert cycles_reference.block_means(np.abs(by_uv - np.mean(cycles_runs, axis=0)), 8).max() > 0.05


def object_normal_map_scene():
    """A Lambertian plane turned 35 degrees about x and scaled unevenly, whose Object-space
    Normal Map reads a uniform Non-Color image: the object-space normal (0.35, 0.2, 0.915),
    taken to world space by the plane's normal matrix; a sun and a dim world light it."""
    scene = helpers.factory_empty_scene()
    uniform_world(scene, (0.2, 0.2, 0.2, 1.0))
    n = np.array([0.35, 0.2, 0.915])
    color = tuple(float(c) for c in (n / np.linalg.norm(n)) * 0.5 + 0.5)
    image = byte_image("ObjectNormal", [[(*color, 1.0)] * 2] * 2, colorspace="Non-Color")
    material, diffuse, texture = textured_material("Mapped", image, inputs=(), bsdf="ShaderNodeBsdfDiffuse")
    tree = material.node_tree
    normal_map = tree.nodes.new("ShaderNodeNormalMap")
    normal_map.space = "OBJECT"
    tree.links.new(texture.outputs["Color"], normal_map.inputs["Color"])
    tree.links.new(normal_map.outputs["Normal"], diffuse.inputs["Normal"])
    plane = uv_quad("Plane", (0.0, 0.0, 0.0), material)
    plane.rotation_euler, plane.scale = (math.radians(35.0), 0.0, 0.0), (1.0, 0.6, 1.0)
    helpers.add_light(
        "Sun", "SUN", energy=3.0, rotation=(math.radians(20.0), math.radians(-30.0), 0.0), angle=math.radians(1.0)
    )
    helpers.add_camera((0.0, 0.0, 3.0), lens=35.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_an_object_space_normal_map_agrees_with_cycles():
    scene = cycles_reference.with_independent_passes(object_normal_map_scene())
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not texture_warnings(data), list(data.warnings)
    # Model tolerance 2 % (Cycles' shadowing term on tilted normals): Dial is 1.5-1.7 % above
    # Cycles on this plane's blocks (0.6599 against 0.6491, 0.6585 against 0.6490), which the
    # gate resolves since the world's light is sampled by the BSDF alone (far less noise).
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree(
        "object-space normal map, path", dial_runs, cycles_runs, SIZE, model_tolerance=0.02
    )
    # The gate sees the map: read as World space instead, the plane is far off.
    bpy.data.materials["Mapped"].node_tree.nodes["Normal Map"].space = "WORLD"
    world_space = helpers.render_dial(scene, SIZE, SIZE, 32, 1, "path", 4)
    assert cycles_reference.block_means(np.abs(world_space - np.mean(cycles_runs, axis=0)), 8).max() > 0.05


def bump_scene():
    """A Lambertian floor whose Bump node reads its Height from an 8 x 8 float image (smooth
    waves, Linear, Non-Color; Distance 0.15), lit by a low sun across it and a dim world."""
    scene = helpers.factory_empty_scene()
    uniform_world(scene, (0.1, 0.1, 0.1, 1.0))
    rows = [
        [(h, h, h, 1.0) for h in (0.5 + 0.5 * math.sin(1.3 * x) * math.cos(0.9 * y) for x in range(8))]
        for y in range(8)
    ]
    image = bpy.data.images.new("Height", 8, 8, alpha=True, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    image.pixels.foreach_set(np.asarray(rows, dtype=np.float32).ravel())
    image.pack()
    material, diffuse, texture = textured_material("Bumpy", image, inputs=(), bsdf="ShaderNodeBsdfDiffuse")
    texture.interpolation = "Linear"
    tree = material.node_tree
    bump = tree.nodes.new("ShaderNodeBump")
    bump.inputs["Distance"].default_value = 0.15
    tree.links.new(texture.outputs["Color"], bump.inputs["Height"])
    tree.links.new(bump.outputs["Normal"], diffuse.inputs["Normal"])
    uv_quad("Floor", (0.0, 0.0, 0.0), material)
    helpers.add_light(
        "Sun", "SUN", energy=3.0, rotation=(math.radians(60.0), 0.0, math.radians(30.0)), angle=math.radians(1.0)
    )
    helpers.add_camera((0.0, 0.0, 2.4), lens=40.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def test_a_bump_node_is_compiled_and_agrees_with_cycles():
    scene = bump_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not texture_warnings(data), list(data.warnings)
    (bumpy,) = [m for m in data.materials if m["name"] == "Bumpy"]
    ops = bumpy["textures"]["ops"]
    (normal,) = [b for b in bumpy["textures"]["bindings"] if b["input"] == "normal"]
    assert ops[normal["value"]]["op"] == "bump"
    # Model tolerance 1 %: Cycles differentiates the height over each camera ray's pixel
    # footprint and darkens light on tilted shading normals (bump_shadowing_term), Dial takes
    # the height's gradient along the surface (half a texel) for every ray.
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 128, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 128, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree("bump, path", dial_runs, cycles_runs, SIZE, model_tolerance=0.01)
    # The gate sees the bump: the flat floor is far off.
    tree = bpy.data.materials["Bumpy"].node_tree
    for link in list(tree.nodes["Diffuse BSDF"].inputs["Normal"].links):
        tree.links.remove(link)
    flat = helpers.render_dial(scene, SIZE, SIZE, 64, 1, "path", 4)
    assert cycles_reference.block_means(np.abs(flat - np.mean(cycles_runs, axis=0)), 8).max() > 0.05


def test_a_normal_map_sends_world_space_tangents_of_its_uv_map():
    normal_map_scene()
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    (material,) = [m for m in data.materials if m["name"] == "Bumpy"]
    (normal,) = [b for b in material["textures"]["bindings"] if b["input"] == "normal"]
    op = material["textures"]["ops"][normal["value"]]
    assert op["op"] == "normal_map" and op["space"] == "tangent" and op["tangent"] == 0
    (tangents,) = data.geometry.tangents
    assert tangents.shape == (6, 3, 4) and tangents.dtype == np.float32
    # uv's u runs along +x on the plain quad, along +y on the turned one, along -x mirrored.
    np.testing.assert_allclose(tangents[0, :, :3], [[1.0, 0.0, 0.0]] * 3, atol=1e-5)
    np.testing.assert_allclose(tangents[2, :, :3], [[0.0, 1.0, 0.0]] * 3, atol=1e-5)
    np.testing.assert_allclose(tangents[4, :, :3], [[-1.0, 0.0, 0.0]] * 3, atol=1e-5)
    assert np.all(tangents[:4, :, 3] == 1.0) and np.all(tangents[4:, :, 3] == -1.0)


def test_a_normal_map_agrees_with_cycles():
    scene = normal_map_scene()
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    # Cycles multiplies diffuse light on a normal-mapped surface by the GGX shadowing G1 of a
    # microsurface with alpha^2 = tan^2(tilt) / 8 at the light's angle to the unmapped normal
    # (Conty Estevez et al. 2019, Cycles' bump_shadowing_term); Dial does not model it. Here,
    # tilt 30 and the sun 60 degrees from the normal: G1 = 2 / (1 + sqrt(1 + 3/24)) = 0.971, so
    # Dial is up to 3 % brighter where the map tilts the normal (measured 0.970-0.963).
    g1 = 2.0 / (1.0 + math.sqrt(1.0 + math.tan(math.radians(60.0)) ** 2 * math.tan(math.radians(30.0)) ** 2 / 8.0))
    model_tolerance = 1.0 / g1 - 1.0 + 0.01  # and 1 % for the 8-bit texels' tilt (29.7-30.3 degrees)
    cycles_reference.assert_runs_agree("normal map, path", dial_runs, cycles_runs, SIZE, model_tolerance)
    # The image mean is brighter by that term, no more: the half of the quads the map leaves
    # dark, and the turned quad's tilt away from the sun, are where the term acts too.
    ratio = np.mean(dial_runs) / np.mean(cycles_runs)
    assert 1.0 < ratio < 1.0 / g1 + 0.005, (ratio, 1.0 / g1)
    # The gate sees the map: without it the quads are evenly lit and far from Cycles' stripes.
    tree = bpy.data.materials["Bumpy"].node_tree
    for link in list(tree.nodes["Diffuse BSDF"].inputs["Normal"].links):
        tree.links.remove(link)
    flat = helpers.render_dial(scene, SIZE, SIZE, 16, 1, "path", 4)
    assert cycles_reference.block_means(np.abs(flat - np.mean(cycles_runs, axis=0)), 4).max() > 0.05


def test_a_udim_image_reads_each_tile_from_its_file_and_agrees_with_cycles(tmp_path):
    """Tiles 1001 and 1002 of a UDIM image (files on disk, as a user's), on a quad whose UV
    spans u 0..2: the left half shows one tile, the right half the other, as in Cycles."""
    scene = helpers.factory_empty_scene()
    world = bpy.data.worlds.new("World")
    scene.world = world
    for number, rows in ((1001, [[(0.8, 0.2, 0.1, 1.0), (0.2, 0.8, 0.1, 1.0)]]), (1002, [[(0.1, 0.2, 0.9, 1.0)] * 2])):
        tile = byte_image(f"tile{number}", rows)
        tile.filepath_raw, tile.file_format = str(tmp_path / f"paint.{number}.png"), "PNG"
        tile.save()
    udim = bpy.data.images.load(str(tmp_path / "paint.1001.png"))
    udim.source = "TILED"
    assert [t.number for t in udim.tiles] == [1001, 1002]
    material, _, texture = textured_material("Tiled", udim, bsdf="ShaderNodeBsdfDiffuse", inputs="Color")
    quad = uv_quad("Floor", (0.0, 0.0, 0.0), material)
    for loop in quad.data.loops:
        quad.data.uv_layers["UVMap"].uv[loop.index].vector.x *= 2.0
    helpers.add_camera((0.0, 0.0, 4.0), lens=40.0)
    scene.view_settings.view_transform = "Standard"
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    assert not list(data.warnings), list(data.warnings)
    (converted,) = [m for m in data.materials if m["name"] == "Tiled"]
    (op,) = [op for op in converted["textures"]["ops"] if op["op"] == "tiled_image"]
    assert [t[0] for t in op["tiles"]] == [1001, 1002] and len(data.images) == 2
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "path", 4) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree("UDIM, path", dial_runs, cycles_runs, SIZE)
    image = np.mean(dial_runs, axis=0)
    assert image[32, 40, 2] > 2.0 * image[32, 40, 0]  # the right half is tile 1002's blue
