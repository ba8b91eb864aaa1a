"""The guard of issue 13: every Blender feature a user may put in a scene renders with finite
pixels and is either modelled or named in a warning. Never silently ignored.

One scene per case, built through bpy from Blender's factory startup file (cube, point
light, camera), rendered through the add-on at 8 x 6 pixels. The cases:
- every light type x area shape x object scale (uniform, non-uniform);
- every object type a user can add (mesh, curve, surface, text, metaball, hair curves,
  point cloud, volume);
- every shader node type this Blender has (``bpy.types.ShaderNode`` subclasses, so new ones
  are covered), plugged into the cube's material: shaders into Surface, the others into Base
  Color;
- every such node type again in the world, into the Background's Color;
- Film and render settings: transparent, border with and without crop, resolution
  percentage, stereo, motion blur; object and collection settings: holdout, ray visibility,
  shadow catcher, light and shadow linking.

"Modelled" is checked as far as a tiny render can: a light lights the scene, an object
exports triangles, a converted shader node is one the material export has a converter for,
a setting changes the output as it should. Cross-checks against Cycles of what is modelled
live in test_cycles.py and test_blender_features.py.

With DIAL_FEATURE_TABLE=PATH set, each case appends its row (case, outcome) to PATH as
Markdown; docs/robustness.md holds the table from such a run.
"""

import os

import bpy
import numpy as np
import pytest

import helpers
from dial.sync.material import SHADER_CONVERTERS
from dial.sync.texture import NODE_COMPILERS

WIDTH, HEIGHT = 8, 6


def startup():
    scene = helpers.factory_startup_scene()
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    scene.render.resolution_percentage = 100
    scene.dial.passes = 1
    scene.dial.integrator = "dial"
    return scene


def render(scene):
    return render_views(scene).last


def render_views(scene):
    """Every view's outcome (RenderOutcomes), each checked for finite pixels."""
    outcomes = helpers.render_outcomes(scene)
    for outcome in outcomes.values():
        assert np.isfinite(outcome.image).all(), "non-finite pixels"
        if outcome.alpha is not None:
            assert np.isfinite(outcome.alpha).all()
    return outcomes


def record(case, result):
    path = os.environ.get("DIAL_FEATURE_TABLE")
    if path:
        with open(path, "a") as table:
            table.write(f"| {case} | {result} |\n")


def warned(outcome, *words):
    """The first warning that contains all ``words``, or None."""
    return next((w for w in outcome.warnings if all(word in w for word in words)), None)


# ---------------------------------------------------------------------------
# Lights


LIGHT_CASES = [(kind, None) for kind in ("POINT", "SPOT", "SUN")] + [
    ("AREA", shape) for shape in ("SQUARE", "RECTANGLE", "DISK", "ELLIPSE")
]


@pytest.mark.parametrize("scale", [(1.0, 1.0, 1.0), (2.0, 0.5, 1.0)], ids=["uniform", "non-uniform"])
@pytest.mark.parametrize("kind, shape", LIGHT_CASES, ids=[f"{k}-{s}" if s else k for k, s in LIGHT_CASES])
def test_every_light_type_shape_and_scale_lights_the_scene(dial_addon, kind, shape, scale):
    scene = startup()
    scene.world = None  # only the light under test
    light = bpy.data.lights["Light"]
    light.type = kind
    light = bpy.data.lights["Light"]
    if shape is not None:
        light.shape = shape
    light.energy = 5.0 if kind == "SUN" else 1000.0
    lamp = bpy.data.objects["Light"]
    lamp.scale = scale
    lamp.rotation_mode = "QUATERNION"  # -Z towards the cube, for spot, sun and area lights
    lamp.rotation_quaternion = (-lamp.location).to_track_quat("-Z", "Y")
    outcome = render(scene)
    lit = outcome.image.mean() > 0.0
    note = warned(outcome, "Light 'Light'")
    record(
        f"light {kind.lower()} {shape.lower() if shape else ''} scale {scale[:2]}",
        "lights the scene" + (f"; warns: {note}" if note else ""),
    )
    assert lit, "the light lit nothing"
    if kind == "SPOT" and scale[0] != scale[1]:
        assert note and "non-uniformly scaled spot cone" in note


# ---------------------------------------------------------------------------
# Object types


def add_object_of_type(kind):
    """An object of ``kind`` in front of the camera; returns it."""
    if kind == "MESH":
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0.0, 0.0, 1.5))
    elif kind == "CURVE":
        bpy.ops.curve.primitive_bezier_circle_add(location=(0.0, 0.0, 1.5))
        bpy.context.object.data.bevel_depth = 0.1
    elif kind == "SURFACE":
        bpy.ops.surface.primitive_nurbs_surface_sphere_add(location=(0.0, 0.0, 1.5))
    elif kind == "FONT":
        bpy.ops.object.text_add(location=(0.0, 0.0, 1.5))
        bpy.context.object.data.extrude = 0.1
    elif kind == "META":
        bpy.ops.object.metaball_add(location=(0.0, 0.0, 1.5))
    elif kind == "CURVES":
        bpy.ops.object.curves_empty_hair_add(location=(0.0, 0.0, 1.5))
    elif kind == "POINTCLOUD":
        return helpers.link(bpy.data.objects.new("Points", bpy.data.pointclouds.new("Points")))
    elif kind == "VOLUME":
        return helpers.link(bpy.data.objects.new("Fog", bpy.data.volumes.new("Fog")))
    return bpy.context.object


RENDERED_TYPES = ("MESH", "CURVE", "SURFACE", "FONT", "META")
SKIPPED_TYPES = ("CURVES", "POINTCLOUD", "VOLUME")


@pytest.mark.parametrize("kind", RENDERED_TYPES + SKIPPED_TYPES)
def test_every_object_type_renders_or_is_named(dial_addon, kind):
    scene = startup()
    obj = add_object_of_type(kind)
    assert obj.type == kind
    triangles = helpers.export_through_render(scene).geometry.triangle_count
    outcome = render(scene)
    note = warned(outcome, f"'{obj.name}'")
    if kind in RENDERED_TYPES:
        record(f"object {kind.lower()}", f"rendered ({triangles} triangles with the cube)")
        assert triangles > 12, "only the cube's triangles were exported"
    else:
        record(f"object {kind.lower()}", f"warns: {note}")
        assert note and "not rendered by Dial" in note, outcome.warnings


# ---------------------------------------------------------------------------
# Shader nodes, in materials and in the world


def shader_node_types():
    """bl_idname of every shader node type this Blender registers (custom groups aside)."""
    names = []
    for name in dir(bpy.types):
        cls = getattr(bpy.types, name)
        if isinstance(cls, type) and issubclass(cls, bpy.types.ShaderNode) and name.startswith("ShaderNode"):
            names.append(name)
    return sorted(set(names) - {"ShaderNode", "ShaderNodeCustomGroup", "ShaderNodeTree"})


NODE_TYPES = shader_node_types()
# Nodes that pass a value on and are followed rather than converted.
FOLLOWED = {"ShaderNodeRGB", "ShaderNodeValue", "ShaderNodeGroup"}


def plug(tree, node, target_socket):
    """Links the node's first enabled output that fits ``target_socket`` (shader into shader,
    value into value); False if it has none."""
    wants_shader = target_socket.type == "SHADER"
    for output in node.outputs:
        if output.enabled and (output.type == "SHADER") == wants_shader:
            tree.links.new(output, target_socket)
            return True
    return False


def plug_new_node(tree, idname, where, targets):
    """A new node ``idname`` in ``tree``, linked into the first of ``targets`` it fits; skips the
    case (recorded as not applicable) when Blender does not allow the node there or it fits none."""
    try:
        node = tree.nodes.new(idname)
    except RuntimeError:
        record(f"{where} node {idname}", f"not available in {where}s")
        pytest.skip(f"{idname} cannot be added to a {where}")
    if not any(plug(tree, node, target) for target in targets):
        record(f"{where} node {idname}", "no output to plug (not rendered)")
        pytest.skip(f"{idname} has no output that fits")
    return node


def test_the_matrix_covers_this_blenders_shader_nodes():
    assert len(NODE_TYPES) > 90, NODE_TYPES  # 98 in Blender 5.0.1
    assert {"ShaderNodeBsdfPrincipled", "ShaderNodeTexImage", "ShaderNodeVolumePrincipled"} <= set(NODE_TYPES)


@pytest.mark.parametrize("idname", NODE_TYPES)
def test_every_shader_node_in_a_material_renders_and_is_converted_or_named(dial_addon, idname):
    scene = startup()
    tree = bpy.data.materials["Material"].node_tree
    output, principled = tree.nodes["Material Output"], tree.nodes["Principled BSDF"]
    targets = (output.inputs["Surface"], principled.inputs["Base Color"], output.inputs["Volume"])
    node = plug_new_node(tree, idname, "material", targets)
    outcome = render(scene)
    note = warned(outcome, f"'{node.name}'") or warned(outcome, "Material 'Material'")
    # Shader nodes are converted; the nodes between textures and a BSDF input compiled.
    modelled = idname in SHADER_CONVERTERS or idname in FOLLOWED or idname in NODE_COMPILERS
    record(
        f"material node {idname}", "converted" + (f"; warns: {note}" if note else "") if modelled else f"warns: {note}"
    )
    assert modelled or note, f"{idname} was neither converted nor named in a warning: {outcome.warnings}"


@pytest.mark.parametrize("idname", NODE_TYPES)
def test_every_shader_node_in_the_world_renders_and_is_modelled_or_named(dial_addon, idname):
    scene = startup()
    tree = scene.world.node_tree
    output = next(n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputWorld")
    plug_new_node(tree, idname, "world", (tree.nodes["Background"].inputs["Color"], output.inputs["Surface"]))
    outcome = render(scene)
    note = warned(outcome, "World")
    modelled = idname in {
        "ShaderNodeBackground",
        "ShaderNodeEmission",
        "ShaderNodeMixShader",
        "ShaderNodeAddShader",
        "ShaderNodeRGB",
        "ShaderNodeValue",
        "ShaderNodeTexSky",  # its default, Multiple Scattering
    }
    record(f"world node {idname}", "modelled" if modelled and not note else f"warns: {note}")
    assert modelled or note, f"{idname} in the world was neither modelled nor named: {outcome.warnings}"


# ---------------------------------------------------------------------------
# Film and render settings


def test_film_transparent_gives_alpha(dial_addon):
    scene = startup()
    scene.render.film_transparent = True
    outcome = render(scene)
    record("film transparent", "modelled: alpha from camera coverage")
    assert outcome.alpha is not None and 0.0 < outcome.alpha.mean() < 1.0


@pytest.mark.parametrize("crop", [False, True])
def test_a_border_renders_its_pixels(dial_addon, crop):
    scene = startup()
    scene.render.use_border, scene.render.use_crop_to_border = True, crop
    scene.render.border_min_x, scene.render.border_max_x = 0.25, 0.75
    scene.render.border_min_y, scene.render.border_max_y = 0.0, 0.5
    outcome = render(scene)
    record(
        f"render border, crop {crop}", f"modelled: {outcome.image.shape[1]}x{outcome.image.shape[0]} pixels rendered"
    )
    assert outcome.image.shape == (3, 4, 3)


def test_resolution_percentage_scales_the_render(dial_addon):
    scene = startup()
    scene.render.resolution_percentage = 50
    outcome = render(scene)
    record("resolution 50 %", f"modelled: {outcome.image.shape[1]}x{outcome.image.shape[0]}")
    assert outcome.image.shape == (3, 4, 3)


def test_stereo_renders_both_views(dial_addon):
    scene = startup()
    scene.render.use_multiview, scene.render.views_format = True, "STEREO_3D"
    views = sorted(view for layer, view in render_views(scene))
    record("stereo 3D", f"modelled: views {', '.join(views)}")
    assert views == ["left", "right"]


def test_panels_of_settings_dial_does_not_read_are_hidden(dial_addon):
    from dial import ui

    shown = {panel.__name__ for panel in ui.compatible_builtin_panels()}
    assert not {"OBJECT_PT_shading", "MATERIAL_PT_freestyle_line"} & shown  # linking, Freestyle
    assert {"DATA_PT_camera_stereoscopy", "OBJECT_PT_visibility", "DATA_PT_camera_dof"} <= shown
    assert "RENDER_PT_dial_film" in dir(bpy.types)  # Film > Transparent
    assert bpy.types.DIAL_OBJECT_PT_ray_visibility.bl_parent_id == "OBJECT_PT_visibility"  # camera visibility


@pytest.mark.parametrize("setting, words", [("use_motion_blur", "Motion blur"), ("use_freestyle", "Freestyle")])
def test_unmodelled_render_settings_are_named(dial_addon, setting, words):
    scene = startup()
    setattr(scene.render, setting, True)
    outcome = render(scene)
    note = warned(outcome, words)
    record(f"render {setting}", f"warns: {note}")
    assert note


def test_object_holdout_and_camera_visibility_are_modelled(dial_addon):
    scene = startup()
    normal = render(scene)
    cube = bpy.data.objects["Cube"]
    cube.is_holdout = True
    holdout = render(scene)
    cube.is_holdout, cube.visible_camera = False, False
    hidden = render(scene)
    record("object holdout", f"modelled: alpha {holdout.alpha.min():.0f} on the cube")
    record("object visible_camera = False", "modelled: camera rays pass it")
    assert holdout.alpha is not None and holdout.alpha.min() == 0.0 and not warned(holdout, "holdout")
    assert hidden.image.std() < normal.image.std() and not warned(hidden, "Object 'Cube'")


@pytest.mark.parametrize(
    "setting, value, words",
    [
        ("visible_shadow", False, "ray visibility"),
        ("visible_diffuse", False, "ray visibility"),
        ("is_shadow_catcher", True, "shadow catcher"),
    ],
)
def test_object_render_settings_are_named(dial_addon, setting, value, words):
    scene = startup()
    setattr(bpy.data.objects["Cube"], setting, value)
    outcome = render(scene)
    note = warned(outcome, "Object 'Cube'", words)
    record(f"object {setting} = {value}", f"warns: {note}")
    assert note


def test_light_and_shadow_linking_are_named(dial_addon):
    scene = startup()
    lamp = bpy.data.objects["Light"]
    lamp.light_linking.receiver_collection = bpy.data.collections.new("Receivers")
    lamp.light_linking.blocker_collection = bpy.data.collections.new("Blockers")
    outcome = render(scene)
    notes = [warned(outcome, "Object 'Light'", "light linking"), warned(outcome, "Object 'Light'", "shadow linking")]
    record("light and shadow linking", f"warns: {notes[0]}; {notes[1]}")
    assert all(notes), outcome.warnings


def test_a_holdout_collection_is_modelled(dial_addon):
    scene = startup()
    bpy.context.view_layer.layer_collection.children["Collection"].holdout = True
    outcome = render(scene)
    record("collection holdout", f"modelled: alpha {outcome.alpha.min():.0f} on its objects")
    assert outcome.alpha.min() == 0.0 and not warned(outcome, "holdout")
