"""Bad or absurd scene data: each render finishes with a finite image, raises nothing, and
says what it did about the problem (RenderOutcome.warnings are the engine's WARNING reports)."""

import math

import bpy
import numpy as np
import pytest

from dial.engine.outcome import record_outcomes
from dial.sync import SyncWarnings
from dial.sync.material import convert_material

import helpers
from helpers import export_through_render, lit_test_scene, render_outcome

SIZE = 16


def render(scene, passes=2, seed=0, allow_error=False):
    outcome = render_outcome(scene, SIZE, SIZE, passes=passes, seed=seed, allow_error=allow_error)
    assert outcome.image.shape == (SIZE, SIZE, 3)
    assert np.isfinite(outcome.image).all()
    return outcome


def wall_material(material):
    bpy.data.objects["Wall"].data.materials[0] = material


def test_the_lit_test_scene_itself_is_clean(clean_scene):
    outcome = render(lit_test_scene())
    assert outcome.warnings == [] and not outcome.error
    assert outcome.image.min() > 0.0  # the grey wall fills the view and is lit everywhere


def test_nan_vertices_skip_their_triangles_with_a_warning(clean_scene):
    scene = lit_test_scene()
    vertices = [(0, 0, -3), (1, 0, -3), (0, 1, -3), (0, 0, -3.5), (-1, 0, -3.5), (0, -1, -3.5)]
    bad = helpers.mesh_object("Broken", vertices, [(0, 1, 2), (3, 4, 5)], [helpers.diffuse_material("Red", (1, 0, 0))])
    co = np.empty(len(vertices) * 3, dtype=np.float32)
    bad.data.vertices.foreach_get("co", co)
    co[3] = np.nan  # vertex 1: x = NaN
    bad.data.vertices.foreach_set("co", co)
    bad.data.update()
    with record_outcomes() as outcomes:
        data = export_through_render(scene)
    outcome = outcomes.last
    assert not outcome.error and np.isfinite(outcome.image).all()
    assert outcome.warnings == [
        "Object 'Broken': 1 triangles with non-finite (NaN/Inf) vertex coordinates were skipped"
    ]
    assert data.geometry.triangle_count == 2 + 1  # the wall's two, and the finite triangle of 'Broken'
    assert np.isfinite(data.positions).all()


def test_nan_object_location_skips_the_object_with_a_warning(clean_scene):
    scene = lit_test_scene()
    helpers.cube("Lost", [helpers.diffuse_material("Grey")], location=(float("nan"), 0.0, -2.0))
    outcome = render(scene)
    assert not outcome.error
    assert any("Object 'Lost'" in w and "non-finite" in w for w in outcome.warnings), outcome.warnings


def test_empty_mesh_renders_the_rest(clean_scene):
    scene = lit_test_scene()
    empty = bpy.data.objects.new("Empty Mesh", bpy.data.meshes.new("Empty Mesh"))
    scene.collection.objects.link(empty)
    outcome = render(scene)
    # An empty mesh is legitimate (a placeholder): nothing to render, nothing to warn about
    # (Cycles is silent too); the rest of the scene renders as without it.
    assert not outcome.error and outcome.warnings == []
    assert outcome.image.min() > 0.0


def test_only_empty_meshes_and_no_light_warns_black(clean_scene):
    scene = helpers.factory_empty_scene()
    helpers.add_camera()
    scene.collection.objects.link(bpy.data.objects.new("Empty Mesh", bpy.data.meshes.new("Empty Mesh")))
    outcome = render(scene)
    assert not outcome.error
    assert outcome.warnings == [
        "The scene has no lights, no emissive materials and a black world: the image will be black"
    ]
    assert not outcome.image.any()


def test_unsupported_shader_node_renders_grey_with_a_warning(clean_scene):
    scene = lit_test_scene()
    wall_material(helpers.material_with("Cartoon", "ShaderNodeBsdfToon"))
    outcome = render(scene)
    assert not outcome.error
    assert outcome.warnings == [
        "Material 'Cartoon': Dial cannot render the Toon BSDF node 'Toon BSDF'; using a grey diffuse surface instead"
    ]
    # The grey (0.8) diffuse stand-in is lit by the lamp like the clean scene's grey wall.
    assert outcome.image.min() > 0.0


def test_scene_without_lights_and_black_world_warns_and_renders_black(clean_scene):
    helpers.add_camera()
    helpers.quad("Wall", (0.0, 0.0, -4.0), 4.0, 4.0, [helpers.diffuse_material("Grey")])
    outcome = render(clean_scene)
    assert not outcome.error
    assert any("no lights, no emissive materials and a black world" in w for w in outcome.warnings)
    assert not outcome.image.any()  # exactly black


def test_texture_driven_base_color_uses_the_socket_value_with_a_warning(clean_scene):
    scene = lit_test_scene()
    material = bpy.data.materials.new("Marble")
    principled = material.node_tree.nodes["Principled BSDF"]
    principled.inputs["Base Color"].default_value = (0.9, 0.1, 0.1, 1.0)
    noise = material.node_tree.nodes.new("ShaderNodeTexNoise")
    material.node_tree.links.new(noise.outputs["Color"], principled.inputs["Base Color"])
    wall_material(material)
    outcome = render(scene, passes=4)
    assert not outcome.error
    assert len(outcome.warnings) == 1
    warning = outcome.warnings[0]
    assert "Material 'Marble'" in warning and "'Base Color'" in warning and "Noise Texture" in warning
    # The socket's own red is used: the wall comes out red, not the noise's grey.
    mean = outcome.image.reshape(-1, 3).mean(axis=0)
    assert mean[0] > 3.0 * mean[1], mean


def test_absurd_light_energy_scales_the_image_linearly(clean_scene):
    scene = lit_test_scene()
    lamp = bpy.data.objects["Lamp"].data
    lamp.energy = 1.0
    reference = render(scene, seed=7).image.astype(np.float64)
    lamp.energy = 1e30
    outcome = render(scene, seed=7)
    assert not outcome.error and outcome.warnings == []
    # Same seed, same paths: light transport is linear in the light's power, so every pixel
    # is 1e30 x the 1 W render; float32 rounding of the accumulations allows ~1e-5.
    np.testing.assert_allclose(outcome.image.astype(np.float64), reference * 1e30, rtol=1e-4)


@pytest.mark.parametrize(
    "energy, message",
    [
        (float("inf"), "its power is not finite"),
        (float("nan"), "its power is not finite"),
        (-100.0, "negative power"),
    ],
)
def test_non_finite_or_negative_light_energy_is_skipped_with_a_warning(clean_scene, energy, message):
    scene = lit_test_scene()
    reference = render(scene, seed=3).image
    bad = helpers.add_light("Bad Lamp", "POINT", location=(1.0, 0.0, 0.0))
    bad.data.energy = energy  # Blender stores inf, NaN and negative energies as given
    outcome = render(scene, seed=3)
    assert not outcome.error
    assert (
        len(outcome.warnings) == 1
        and outcome.warnings[0].startswith("Light 'Bad Lamp': ")
        and message in outcome.warnings[0]
    )
    # The bad light is left out and the rest renders as before, to the bit (same seed).
    np.testing.assert_array_equal(outcome.image, reference)


def test_light_with_nan_location_is_skipped_with_a_warning(clean_scene):
    scene = lit_test_scene()
    reference = render(scene, seed=3).image
    helpers.add_light("Lost Lamp", "POINT", location=(float("nan"), 0.0, 0.0))
    outcome = render(scene, seed=3)
    assert not outcome.error
    assert outcome.warnings == ["Light 'Lost Lamp': its transform is not finite (NaN/Inf); skipped"]
    np.testing.assert_array_equal(outcome.image, reference)


def test_out_of_range_roughness_is_clamped(clean_scene):
    scene = lit_test_scene()
    material = bpy.data.materials.new("Polished")
    principled = material.node_tree.nodes["Principled BSDF"]
    principled.inputs["Roughness"].default_value = -5.0  # outside the UI range, but Blender stores it
    assert principled.inputs["Roughness"].default_value == -5.0
    converted = convert_material(material, SyncWarnings())
    principled.inputs["Roughness"].default_value = 0.0
    mirror = convert_material(material, SyncWarnings())
    # Clamped to 0 (as Cycles does): the same layers as roughness 0, a perfect specular lobe.
    assert converted == mirror and converted["components"][0]["layers"][0]["kappa"] == 1.0
    principled.inputs["Roughness"].default_value = 7.0
    # Clamped to 1: the widest glossy lobe (kappa 1e-6, the add-on's floor for rough layers).
    assert convert_material(material, SyncWarnings())["components"][0]["layers"][0]["kappa"] == 1e-6
    principled.inputs["Roughness"].default_value = -5.0
    wall_material(material)
    outcome = render(scene)
    assert not outcome.error


def test_non_finite_emission_strength_is_a_clear_error_not_an_exception(clean_scene):
    scene = lit_test_scene()
    helpers.quad("Glow", (0.0, 0.0, -3.0), 0.5, 0.5, [helpers.emission_material("Blinding", float("inf"))])
    outcome = render(scene, allow_error=True)
    # The core refuses non-finite emitters; render_final turns that into an ERROR report
    # and a black image instead of raising out of RenderEngine.render.
    assert "not finite" in outcome.error
    assert not outcome.image.any()


@pytest.mark.parametrize("scale", [1e-4, 1.0, 1e4])
def test_tiny_and_huge_objects_render_the_same(clean_scene, scale):
    # A 2 m diffuse floor (albedo 0.8) scaled by ``scale``, lit by a sun straight down
    # (3 W/m^2), seen from 2 x scale above: every pixel shows radiance 0.8 x 3 / pi.
    helpers.quad(
        "Floor",
        (0.0, 0.0, 0.0),
        1.0,
        1.0,
        [helpers.diffuse_material("Floor", (0.8, 0.8, 0.8))],
        scale=(scale, scale, scale),
    )
    camera = helpers.add_camera(location=(0.0, 0.0, 2.0 * scale))
    camera.data.clip_start = 0.1 * scale
    camera.data.clip_end = 100.0 * scale
    helpers.add_light("Sun", "SUN", energy=3.0, angle=math.radians(0.5))
    outcome = render(clean_scene, passes=2)
    assert not outcome.error and outcome.warnings == []
    expected = 0.8 * 3.0 / math.pi
    # Direct sunlight only (bounces escape to the black world), the sun's 0.5 degree disc
    # changes cos(theta) by < 1e-4: 1% covers that and float rounding, while a lost shadow
    # ray (self-intersection at tiny scales) gives 0 and precision trouble far more.
    np.testing.assert_allclose(outcome.image, expected, rtol=0.01)


def test_huge_coordinates_are_reported_not_raised(clean_scene):
    # Coordinates beyond 2^63 (9.2e18 m) make the core's BVH builder panic (see the next
    # test); the add-on must still report it and hand Blender a black image.
    scene = lit_test_scene()
    bpy.data.objects["Wall"].scale = (1e20, 1e20, 1.0)
    outcome = render(scene, allow_error=True)
    assert outcome.error.startswith("Dial: ")
    assert not outcome.image.any()


def test_huge_coordinates_give_a_clear_error_not_a_panic(clean_scene):
    # obvhs panicked beyond 2^63 m; the core now refuses coordinates beyond 1e17 m by name.
    scene = lit_test_scene()
    bpy.data.objects["Wall"].scale = (1e20, 1e20, 1.0)
    outcome = render(scene, allow_error=True)
    assert "beyond" in outcome.error and "InternalError" not in outcome.error, outcome.error
    assert np.isfinite(outcome.image).all() and not outcome.image.any()


# ---------------------------------------------------------------------------
# Issue 13's inputs: borders, camera responses, another camera


def test_an_empty_border_is_blenders_error_and_the_next_render_works(clean_scene):
    scene = lit_test_scene()
    scene.render.use_border = True
    scene.render.border_min_x = scene.render.border_max_x = 0.5  # the properties allow it
    scene.render.border_min_y, scene.render.border_max_y = 0.25, 0.75
    with pytest.raises(helpers.RenderFailed, match="Image too small"):  # Blender refuses before Dial runs
        render_outcome(scene, 16, 16, passes=1)
    scene.render.border_max_x = 0.75
    outcome = render_outcome(scene, 16, 16, passes=1)
    assert outcome.image.shape == (8, 4, 3) and np.isfinite(outcome.image).all()


@pytest.mark.parametrize(
    "camera_extra, message",
    [
        ({"border": {"full_width": 8, "full_height": 8, "x": 1}}, "camera\\['border'\\] has no 'y'"),
        ({"border": {"full_width": 8, "full_height": 8, "x": 0, "y": 0, "w": 2}}, "unknown key 'w'"),
        ({"border": {"full_width": 0, "full_height": 8, "x": 0, "y": 0}}, "at least one pixel"),
        ({"border": {"full_width": 8, "full_height": 8, "x": -1, "y": 0}}, "camera\\['border'\\]\\['x'\\]"),
    ],
)
def test_bad_borders_are_refused_by_name(camera_extra, message):
    import dial_core
    from test_binding import CAMERA, quad_scene

    with pytest.raises(dial_core.InvalidSceneError, match=message):
        dial_core.Scene(*quad_scene(), camera=dict(CAMERA, **camera_extra))


def test_a_border_larger_than_its_frame_is_refused_by_the_session():
    import dial_core
    from test_binding import CAMERA, quad_scene

    scene = dial_core.Scene(
        *quad_scene(), camera=dict(CAMERA, border={"full_width": 8, "full_height": 8, "x": 4, "y": 0})
    )
    with pytest.raises(dial_core.InvalidSceneError, match="do not fit in its 8x8 frame"):
        dial_core.Session(scene, 6, 4)
    dial_core.Session(scene, 4, 8)  # exactly the rest of the frame: accepted


@pytest.mark.parametrize("key", ["holdout", "transparency"])
@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), float("inf")])
def test_a_share_of_the_surface_outside_zero_to_one_is_refused(key, value):
    import dial_core
    from test_binding import CAMERA, quad_scene

    positions, triangles, ids, materials = quad_scene()
    materials = [dict(m, **{key: value}) for m in materials]
    with pytest.raises(dial_core.InvalidSceneError, match=f"{key}|not finite"):
        dial_core.Scene(positions, triangles, ids, materials, camera=CAMERA)


def test_another_camera_that_is_bad_is_refused_and_the_scene_still_renders():
    import dial_core
    from test_binding import CAMERA, quad_scene

    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    with pytest.raises(dial_core.InvalidSceneError, match="matrix"):
        scene.with_camera(dict(CAMERA, matrix=[float("nan")] * 16))
    with pytest.raises(dial_core.InvalidSceneError):
        scene.with_camera("not a dict")
    session = dial_core.Session(scene.with_camera(dict(CAMERA, shift_x=0.1)), 8, 8, max_passes=1)
    session.start()
    session.wait()
    assert np.isfinite(session.image()).all()
