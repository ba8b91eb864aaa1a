"""Blender's own defaults and common settings render, through the add-on (issue 13).

Each test starts from a scene a new user would have (Blender's factory startup file, or a
small lit scene) and renders it through ``bpy.ops.render.render`` with the engine DIAL.
"""

import math

import bpy
import numpy as np
import pytest

import helpers

SIZE = (48, 36)


def startup(passes=2):
    scene = helpers.factory_startup_scene()
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.dial.passes = passes
    return scene


def render(scene, **kwargs):
    outcome = helpers.render_outcome(scene, **kwargs)
    assert np.isfinite(outcome.image).all()
    return outcome


# ---------------------------------------------------------------------------
# 1. Area lights of every shape, scaled as Blender allows


@pytest.mark.parametrize("shape", ['SQUARE', 'RECTANGLE', 'DISK', 'ELLIPSE'])
def test_the_default_area_light_of_every_shape_renders(dial_addon, shape):
    scene = startup()
    light = bpy.data.lights["Light"]
    light.type = 'AREA'
    light = bpy.data.lights["Light"]  # the type change gives the ID another Python class
    light.shape = shape
    light.energy = 1000.0
    outcome = render(scene)
    assert not outcome.error
    assert outcome.image.mean() > 0.01, "the area light lit nothing"


@pytest.mark.parametrize("shape, stretched", [('SQUARE', 'RECTANGLE'), ('DISK', 'ELLIPSE')])
def test_a_square_or_disk_on_an_unevenly_scaled_object_renders_as_the_rectangle_or_ellipse_it_is(
        dial_addon, shape, stretched):
    def lit_by(light_shape, size, size_y, scale):
        scene = helpers.lit_test_scene()
        bpy.data.objects.remove(bpy.data.objects["Lamp"])
        # Facing the wall (-Z), 1 m in front of it, stretched along X by the object's scale.
        lamp = helpers.add_light("Area", 'AREA', (0.0, 0.0, -3.0), energy=50.0, shape=light_shape,
                                 size=size, size_y=size_y)
        lamp.scale = scale
        return render(scene, width=32, height=32, passes=64, seed=3, integrator="path").image

    scaled = lit_by(shape, 0.5, 0.5, (6.0, 1.0, 1.0))
    stretched_image = lit_by(stretched, 3.0, 0.5, (1.0, 1.0, 1.0))
    unscaled = lit_by(shape, 0.5, 0.5, (1.0, 1.0, 1.0))
    # The same light, so the same samples: equal within float rounding of the transform.
    assert np.allclose(scaled, stretched_image, rtol=1e-4, atol=1e-6)
    # And not the unscaled shape (the wall's light spreads along X): the test can fail.
    row = scaled[16].mean(axis=1)
    row_unscaled = unscaled[16].mean(axis=1)
    assert row[2] / row[16] > 1.5 * row_unscaled[2] / row_unscaled[16]


# ---------------------------------------------------------------------------
# 2. A volume-only material lets light through, with a warning


def replace_surface_with_volume(material):
    tree = material.node_tree
    for node in list(tree.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            tree.nodes.remove(node)
    volume = tree.nodes.new('ShaderNodeVolumePrincipled')
    tree.links.new(volume.outputs[0], tree.nodes["Material Output"].inputs["Volume"])


def test_a_volume_only_cube_is_a_transparent_boundary_and_says_so(dial_addon):
    scene = helpers.lit_test_scene()
    wall_only = render(scene, width=32, height=32, passes=16, seed=1, integrator="path").image
    cube_material = bpy.data.materials.new("Smoke")
    replace_surface_with_volume(cube_material)
    helpers.cube("Smoke", [cube_material], size=0.8, location=(0.0, 0.0, -2.0))
    outcome = render(scene, width=32, height=32, passes=16, seed=1, integrator="path")
    assert any("Material 'Smoke': volumes are not modelled" in w and "transparent boundary" in w
               for w in outcome.warnings), outcome.warnings
    # Straight through: the wall behind looks as without the cube (not a black box).
    centre = helpers.region(outcome.image, 0.4, 0.6, 0.4, 0.6)
    assert centre == pytest.approx(helpers.region(wall_only, 0.4, 0.6, 0.4, 0.6), rel=1e-3)


def test_a_volume_beside_a_surface_shader_and_displacement_are_named_in_warnings(dial_addon):
    scene = startup()
    material = bpy.data.materials["Material"]
    tree = material.node_tree
    output = tree.nodes["Material Output"]
    tree.links.new(tree.nodes.new('ShaderNodeVolumeAbsorption').outputs[0], output.inputs["Volume"])
    tree.links.new(tree.nodes.new('ShaderNodeDisplacement').outputs[0], output.inputs["Displacement"])
    outcome = render(scene)
    text = " | ".join(outcome.warnings)
    assert "Material 'Material': volumes are not modelled; the Volume input is ignored" in text
    assert "Material 'Material': displacement is not modelled" in text


# ---------------------------------------------------------------------------
# 8. Warnings name the node without a broken article


def test_a_texture_warning_names_the_node_and_reads_well(dial_addon):
    scene = startup()
    tree = bpy.data.materials["Material"].node_tree
    texture = tree.nodes.new('ShaderNodeTexImage')
    tree.links.new(texture.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    outcome = render(scene)
    message = next(w for w in outcome.warnings if "Base Color" in w)
    assert f"driven by the Image Texture node '{texture.name}'" in message
    assert " a Image" not in message and " a Attribute" not in message
