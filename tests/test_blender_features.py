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


@pytest.mark.parametrize("shape", ["SQUARE", "RECTANGLE", "DISK", "ELLIPSE"])
def test_the_default_area_light_of_every_shape_renders(dial_addon, shape):
    scene = startup()
    light = bpy.data.lights["Light"]
    light.type = "AREA"
    light = bpy.data.lights["Light"]  # the type change gives the ID another Python class
    light.shape = shape
    light.energy = 1000.0
    outcome = render(scene)
    assert not outcome.error
    assert outcome.image.mean() > 0.01, "the area light lit nothing"


@pytest.mark.parametrize("shape, stretched", [("SQUARE", "RECTANGLE"), ("DISK", "ELLIPSE")])
def test_a_square_or_disk_on_an_unevenly_scaled_object_renders_as_the_rectangle_or_ellipse_it_is(
    dial_addon, shape, stretched
):
    def lit_by(light_shape, size, size_y, scale):
        scene = helpers.lit_test_scene()
        bpy.data.objects.remove(bpy.data.objects["Lamp"])
        # Facing the wall (-Z), 1 m in front of it, stretched along X by the object's scale.
        lamp = helpers.add_light(
            "Area", "AREA", (0.0, 0.0, -3.0), energy=50.0, shape=light_shape, size=size, size_y=size_y
        )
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
    volume = tree.nodes.new("ShaderNodeVolumePrincipled")
    tree.links.new(volume.outputs[0], tree.nodes["Material Output"].inputs["Volume"])


def test_a_volume_only_cube_is_a_transparent_boundary_and_says_so(dial_addon):
    scene = helpers.lit_test_scene()
    wall_only = render(scene, width=32, height=32, passes=16, seed=1, integrator="path").image
    cube_material = bpy.data.materials.new("Smoke")
    replace_surface_with_volume(cube_material)
    helpers.cube("Smoke", [cube_material], size=0.8, location=(0.0, 0.0, -2.0))
    outcome = render(scene, width=32, height=32, passes=16, seed=1, integrator="path")
    assert any(
        "Material 'Smoke': volumes are not modelled" in w and "transparent boundary" in w for w in outcome.warnings
    ), outcome.warnings
    # Straight through: the wall behind looks as without the cube (not a black box).
    centre = helpers.region(outcome.image, 0.4, 0.6, 0.4, 0.6)
    assert centre == pytest.approx(helpers.region(wall_only, 0.4, 0.6, 0.4, 0.6), rel=1e-3)


def test_a_volume_beside_a_surface_shader_and_displacement_are_named_in_warnings(dial_addon):
    scene = startup()
    material = bpy.data.materials["Material"]
    tree = material.node_tree
    output = tree.nodes["Material Output"]
    tree.links.new(tree.nodes.new("ShaderNodeVolumeAbsorption").outputs[0], output.inputs["Volume"])
    tree.links.new(tree.nodes.new("ShaderNodeDisplacement").outputs[0], output.inputs["Displacement"])
    outcome = render(scene)
    text = " | ".join(outcome.warnings)
    assert "Material 'Material': volumes are not modelled; the Volume input is ignored" in text
    assert "Material 'Material': displacement is not modelled" in text


# ---------------------------------------------------------------------------
# 8. Warnings name the node without a broken article


def test_a_texture_warning_names_the_node_and_reads_well(dial_addon):
    scene = startup()
    tree = bpy.data.materials["Material"].node_tree
    texture = tree.nodes.new("ShaderNodeTexBrick")
    tree.links.new(texture.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    outcome = render(scene)
    message = next(w for w in outcome.warnings if "Base Color" in w)
    assert f"driven by the Brick Texture node '{texture.name}'" in message
    assert " a Image" not in message and " a Attribute" not in message


# ---------------------------------------------------------------------------
# 4. Film > Transparent: alpha is the camera rays' coverage; the world still lights the scene


@pytest.mark.parametrize("integrator", ["path", "dial"])
def test_film_transparent_hides_the_world_from_the_camera_only(dial_addon, integrator):
    scene = startup()
    opaque = render(scene, passes=4, seed=2, integrator=integrator)
    scene.render.film_transparent = True
    transparent = render(scene, passes=4, seed=2, integrator=integrator)
    alpha = transparent.alpha
    assert opaque.alpha is None and alpha.shape == SIZE[::-1]
    covered, empty = alpha == 1.0, alpha == 0.0
    assert covered.sum() > 50 and empty.sum() > 50, "the cube covers part of the frame, the world the rest"
    # Where the camera sees the world: no world, nothing else; where it sees the cube: the same
    # light as in the opaque render (same seed, same samples): the world still lights it.
    assert (transparent.image[empty] == 0.0).all() and (opaque.image[empty] > 0.0).all()
    np.testing.assert_array_equal(transparent.image[covered], opaque.image[covered])


def test_a_transparent_bsdf_in_front_of_the_world_is_partly_transparent(dial_addon):
    scene = helpers.factory_empty_scene()
    scene.render.film_transparent = True
    helpers.add_camera()
    # Half the camera rays pass a 50 % grey Transparent BSDF (a cut-out), the other half stop
    # on the black rest of it: alpha 1 - 0.5 on average. Each pixel and pass is one such
    # choice, so the mean over 8 x 8 pixels and 16 passes has a standard error of
    # 0.5 / sqrt(1024) = 0.016: four of them.
    sheet = helpers.material_with("Sheet", "ShaderNodeBsdfTransparent", Color=(0.5, 0.5, 0.5))
    helpers.quad("Sheet", (0.0, 0.0, -2.0), 4.0, 4.0, [sheet])
    world = bpy.data.worlds.new("World")
    world.color = (0.2, 0.2, 0.2)
    scene.world = world
    outcome = render(scene, width=8, height=8, passes=16, seed=0, integrator="path")
    assert abs(outcome.alpha.mean() - 0.5) < 4 * 0.5 / np.sqrt(8 * 8 * 16), outcome.alpha.mean()
    assert ((outcome.alpha >= 0.0) & (outcome.alpha <= 1.0)).all()
    assert (outcome.image == 0.0).all(), "what the sheet lets through shows no world, the rest is black"


def test_film_transparent_alpha_matches_cycles(dial_addon, tmp_path):
    """Coverage is geometry, shared with Cycles: the alpha of the default cube agrees pixel by
    pixel but for the anti-aliased silhouette, whose coverage both estimate from their samples."""
    scene = startup()
    scene.render.film_transparent = True
    dial_alpha = render(scene, passes=64, seed=1, integrator="path").alpha
    assert_alpha_matches_cycles(scene, dial_alpha, tmp_path)


# ---------------------------------------------------------------------------
# 5. A render border renders (and allocates) only its pixels


@pytest.mark.parametrize("crop", [False, True])
def test_a_render_border_renders_only_its_pixels_as_the_full_frame_would(dial_addon, crop):
    scene = startup(passes=4)
    scene.render.resolution_x, scene.render.resolution_y = 101, 77
    full = render(scene, passes=4, seed=5, integrator="path").image
    scene.render.use_border = True
    scene.render.use_crop_to_border = crop
    scene.render.border_min_x, scene.render.border_max_x = 0.333, 0.777
    scene.render.border_min_y, scene.render.border_max_y = 0.15, 0.61
    window = render(scene, passes=4, seed=5, integrator="path").image
    # Blender's border for 101 x 77: x 33..78, y 11..47 from the bottom (its render result is 45 x 35).
    assert window.shape == (35, 45, 3)
    top = 77 - 46
    # The same pixels see the same scene; their samples differ (pixel index seeds them): compare
    # the border's mean with the full render's at 4 passes, and the image structure.
    expected = full[top : top + 35, 33:78]
    assert window.mean() == pytest.approx(expected.mean(), rel=0.05)
    assert np.corrcoef(window.mean(axis=2).ravel(), expected.mean(axis=2).ravel())[0, 1] > 0.9


# ---------------------------------------------------------------------------
# 3. Stereo: every view is rendered with its own eye


def test_stereo_renders_both_eyes_each_from_its_own_camera(dial_addon):
    scene = startup(passes=4)
    scene.render.use_multiview = True
    scene.render.views_format = "STEREO_3D"
    bpy.data.cameras["Camera"].stereo.interocular_distance = 0.3  # a visible parallax at 48 pixels
    outcomes = helpers.render_outcomes(scene, passes=4, seed=1, integrator="path")
    left, right = (outcomes[("ViewLayer", eye)] for eye in ("left", "right"))
    for eye in (left, right):
        assert np.isfinite(eye.image).all()
        assert not eye.error and eye.passes == 4 and eye.image.mean() > 0.02
    # The eyes see the cube from 0.3 m apart: not the same image.
    assert np.abs(left.image - right.image).mean() > 0.1 * left.image.mean()
    # The left eye is the camera itself (Blender's default pivot): it is the mono render.
    scene.render.use_multiview = False
    mono = render(scene, passes=4, seed=1, integrator="path")
    np.testing.assert_array_equal(left.image, mono.image)


# ---------------------------------------------------------------------------
# 6. An impossible resolution is refused before anything is allocated


def test_an_impossible_resolution_is_refused_with_the_size_it_needs(dial_addon):
    scene = startup()
    scene.render.resolution_x = scene.render.resolution_y = 60000
    outcome = helpers.render_outcome(scene, allow_error=True)
    assert "60000x60000 is too large" in outcome.error and "GiB" in outcome.error, outcome.error
    assert outcome.image.size == 0


def test_the_cli_refuses_an_impossible_resolution_before_rendering(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "huge.png"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "dial",
            "render",
            "--factory-startup",
            "--resolution",
            "60000x60000",
            "--output",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2, run.stdout + run.stderr
    assert "60000x60000 is too large" in run.stderr and "GiB" in run.stderr
    assert not out.exists()


# ---------------------------------------------------------------------------
# 7. Holdout (object, collection, shader) and camera ray visibility


def floor_under_the_cube():
    helpers.quad("Floor", (0.0, 0.0, -1.0), 6.0, 6.0, [helpers.diffuse_material("Floor")])


@pytest.mark.parametrize("integrator", ["path", "dial"])
@pytest.mark.parametrize("how", ["object", "collection"])
def test_a_holdout_cube_is_a_hole_with_alpha_zero_and_nothing_else_changes(dial_addon, how, integrator):
    scene = startup()
    normal = render(scene, passes=4, seed=2, integrator=integrator)
    if how == "object":
        bpy.data.objects["Cube"].is_holdout = True
    else:
        bpy.context.view_layer.layer_collection.children["Collection"].holdout = True
    holdout = render(scene, passes=4, seed=2, integrator=integrator)
    hole, rest = holdout.alpha == 0.0, holdout.alpha == 1.0
    assert hole.sum() > 50 and rest.sum() > 50 and hole.sum() + rest.sum() > 0.8 * hole.size
    assert (holdout.image[hole] == 0.0).all() and normal.image[hole].mean() > 0.01
    # Pixels whose camera rays miss the cube: the same samples, the same values.
    np.testing.assert_array_equal(holdout.image[rest], normal.image[rest])


def test_a_holdout_shader_mixed_half_and_half_gives_half_alpha(dial_addon):
    scene = startup()
    tree = bpy.data.materials["Material"].node_tree
    mix = tree.nodes.new("ShaderNodeMixShader")
    tree.links.new(tree.nodes["Principled BSDF"].outputs[0], mix.inputs[1])
    tree.links.new(tree.nodes.new("ShaderNodeHoldout").outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    outcome = render(scene, passes=4, seed=2, integrator="path")
    assert not [w for w in outcome.warnings if "Holdout" in w], outcome.warnings
    # The camera's first hit on the cube is half holdout, exactly (no sampling involved):
    # 0.5 inside the silhouette, between 0.5 and 1 on it (its pixels are partly cube).
    alpha = outcome.alpha
    assert (np.abs(alpha - 0.5) < 1e-6).sum() > 50 and (alpha == 1.0).sum() > 50
    assert alpha.min() > 0.5 - 1e-6


@pytest.mark.parametrize("integrator", ["path", "dial"])
def test_a_cube_invisible_to_the_camera_still_casts_its_shadow(dial_addon, integrator):
    scene = startup()
    scene.world = None
    floor_under_the_cube()
    bpy.data.objects["Light"].location = (0.0, 0.0, 6.0)  # right above: the shadow is under the cube
    cube = bpy.data.objects["Cube"]
    cube.visible_camera = False
    hidden = render(scene, passes=16, seed=4, integrator=integrator).image
    assert not any("Cube" in w for w in helpers.render_outcome(scene).warnings)
    cube.visible_camera = True
    cube.hide_render = True
    absent = render(scene, passes=16, seed=4, integrator=integrator).image
    # The camera sees the floor through the cube in both; only with the cube there is the
    # floor under it in its shadow, a large part of the view.
    assert hidden.mean() < 0.95 * absent.mean()
    in_shadow = hidden.mean(axis=2) < 0.5 * absent.mean(axis=2)
    assert in_shadow.sum() > 20, in_shadow.sum()
    cube.hide_render = False
    seen = render(scene, passes=16, seed=4, integrator=integrator).image
    assert np.abs(seen - hidden).max() > 0.1, "the camera saw the cube anyway"


def test_holdout_alpha_matches_cycles(dial_addon, tmp_path):
    scene = startup()
    bpy.data.objects["Cube"].is_holdout = True
    dial_alpha = render(scene, passes=64, seed=1, integrator="path").alpha
    assert_alpha_matches_cycles(scene, dial_alpha, tmp_path)


def assert_alpha_matches_cycles(scene, dial_alpha, tmp_path):
    import cycles_reference

    cycles_alpha = cycles_reference.render_cycles(scene, 64, 1, 4, rgba=True)[..., 3]
    # 64 samples of a pixel on the silhouette: binomial noise, sd <= 0.5 / 8 per renderer.
    assert np.abs(dial_alpha - cycles_alpha).max() < 6 * 0.5 / 8 * math.sqrt(2)
    assert abs(dial_alpha.mean() - cycles_alpha.mean()) < 0.01


def test_the_cli_writes_each_stereo_view_as_blender_names_it(dial_addon, tmp_path):
    import subprocess
    import sys

    scene = startup()
    scene.render.use_multiview, scene.render.views_format = True, "STEREO_3D"
    blend = tmp_path / "stereo.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    for extension in (".npy", ".png"):
        out = tmp_path / f"eyes{extension}"
        run = subprocess.run(
            [sys.executable, "-m", "dial", "render", str(blend), "--output", str(out), "--passes", "2"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert run.returncode == 0, run.stdout + run.stderr
        for eye in ("_L", "_R"):
            path = tmp_path / f"eyes{eye}{extension}"
            assert path.exists() and f"Dial: wrote {path}" in run.stdout, run.stdout
    left, right = np.load(tmp_path / "eyes_L.npy"), np.load(tmp_path / "eyes_R.npy")
    assert left.shape == right.shape == (SIZE[1], SIZE[0], 3) and not np.array_equal(left, right)


def test_esc_during_the_left_eye_leaves_the_right_one_black_and_says_cancelled(dial_addon):
    from dial.engine import final

    scene = startup(passes=100_000)  # far more than 0.5 s: Esc ends it
    scene.render.use_multiview, scene.render.views_format = True, "STEREO_3D"
    fake = helpers.FakeRenderEngine(stop_after=0.5)
    outcomes = final.render_final(fake, bpy.context.evaluated_depsgraph_get())
    left, right = (outcomes[("ViewLayer", eye)] for eye in ("left", "right"))
    assert left.cancelled and left.passes >= 1 and not left.error
    assert right.cancelled and right.passes == 0 and not right.image.any()
    assert fake.views == ["left"], "the right eye was not started"
    assert len(fake.results) == 2 and fake.ended  # each view's result was written and ended


@pytest.mark.parametrize("crop", [False, True])
def test_the_cli_writes_a_border_render_where_blender_puts_it(dial_addon, tmp_path, crop):
    import subprocess
    import sys

    scene = startup()
    scene.render.resolution_x, scene.render.resolution_y = 101, 77
    scene.render.use_border, scene.render.use_crop_to_border = True, crop
    scene.render.border_min_x, scene.render.border_max_x = 0.333, 0.777
    scene.render.border_min_y, scene.render.border_max_y = 0.15, 0.61
    blend, out = tmp_path / "border.blend", tmp_path / "border.exr"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "dial",
            "render",
            str(blend),
            "--output",
            str(out),
            "--passes",
            "2",
            "--integrator",
            "path",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    image = helpers.load_image_top_first(str(out))[0]
    lit = np.argwhere(image[..., :3].sum(axis=2) > 0)
    # The border's 45 x 35 pixels: the whole image when cropped, else at x 33, 31 rows from the top.
    x0, y0 = (0, 0) if crop else (33, 31)
    assert image.shape[:2] == ((35, 45) if crop else (77, 101))
    assert (lit.min(axis=0) == (y0, x0)).all() and (lit.max(axis=0) == (y0 + 34, x0 + 44)).all()
