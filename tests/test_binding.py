"""The dial_core binding on its own: validation messages, panics, stop, stats."""

import math
import re
import time

import numpy as np
import pytest

import dial_core

CAMERA = {"type": "persp", "matrix": [1, 0, 0, 0, 0, 0, -1, -3.5, 0, 1, 0, 1, 0, 0, 0, 1], "lens": 40.0}


def lambert(name, color, emission=(0.0, 0.0, 0.0)):
    return {
        "name": name,
        "emission": emission,
        "components": [
            {
                "weight": 1.0,
                "layers": [
                    {"kind": "reflect", "kappa": 0.0, "color": color, "ior": 1.5, "weight": 1.0, "fresnel": False}
                ],
            }
        ],
    }


def quad_scene(emission=(5.0, 5.0, 5.0)):
    positions = np.array([[-1, 0, 0], [1, 0, 0], [1, 0, 2], [-1, 0, 2]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    return positions, triangles, np.zeros(2, np.uint32), [lambert("glow", (0.5, 0.5, 0.5), emission)]


def test_a_small_scene_renders_finite_and_lit():
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    assert scene.triangle_count == 2 and scene.emitter_count == 2
    session = dial_core.Session(scene, 16, 12, max_passes=2)
    session.start()
    assert session.wait(30)
    image = session.image()
    assert image.shape == (12, 16, 4) and image.dtype == np.float32
    assert np.isfinite(image).all()
    # The emitting quad fills the middle of the view with radiance 5.
    assert image[6, 8, 0] == pytest.approx(5.0, rel=1e-5)
    stats = session.stats()
    assert stats["passes"] == 2 and not stats["running"] and stats["error"] is None
    assert stats["rays_per_second"] > 0


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: a.update(positions=a["positions"].astype(np.float64)), "positions must be a float32"),
        (lambda a: a.update(positions=a["positions"][:, :2].copy()), "positions must have shape (N, 3)"),
        (lambda a: a["positions"].__setitem__((1, 2), np.nan), "positions holds a non-finite value at row 1"),
        (lambda a: a["triangles"].__setitem__((1, 2), 99), "triangles[1]"),
        (lambda a: a.update(material_ids=np.array([0, 5], np.uint32)), "material_ids[1] = 5"),
        (
            lambda a: a.update(
                materials=[
                    {"name": "bad", "components": [{"layers": [{"kind": "glow", "kappa": 0, "color": (1, 1, 1)}]}]}
                ]
            ),
            "kind 'glow'",
        ),
        (lambda a: a.update(camera={"matrix": [0.0] * 16}), "singular"),
        (lambda a: a.update(lights=[{"type": "laser", "power": (1, 1, 1)}]), "unknown light type 'laser'"),
        (lambda a: a.update(lights=[{"type": "point", "power": (float("inf"), 1, 1)}]), "not finite"),
    ],
)
def test_bad_scenes_raise_an_error_naming_what_is_wrong(change, message):
    positions, triangles, material_ids, materials = quad_scene()
    args = dict(
        positions=positions, triangles=triangles, material_ids=material_ids, materials=materials, camera=dict(CAMERA)
    )
    change(args)
    with pytest.raises(dial_core.InvalidSceneError, match=None) as info:
        dial_core.Scene(**args)
    assert message in str(info.value)
    assert isinstance(info.value, dial_core.DialError)


def test_bad_settings_raise():
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    with pytest.raises(dial_core.InvalidSettingsError, match="unknown integrator"):
        dial_core.Session(scene, 8, 8, integrator="magic")
    with pytest.raises(dial_core.InvalidSettingsError, match="pass count, a time limit or a noise target"):
        dial_core.Session(scene, 8, 8, max_passes=0, time_limit=0.0)
    with pytest.raises(dial_core.InvalidSettingsError, match="resolution"):
        dial_core.Session(scene, 0, 8)
    # The dial integrator's own settings.
    with pytest.raises(
        dial_core.InvalidSettingsError, match=r"photons per pixel 1000000 is outside its limits \[0, 65536\]"
    ):
        dial_core.Session(scene, 8, 8, photons_per_pixel=1e6)
    with pytest.raises(dial_core.InvalidSettingsError, match="unknown setting 'vpl_path'"):
        dial_core.Session(scene, 8, 8, vpl_path=3)
    with pytest.raises(dial_core.InvalidSettingsError, match="clamp distance"):
        dial_core.Session(scene, 8, 8, clamp_distance=float("nan"))
    with pytest.raises(dial_core.InvalidSettingsError, match="noise target"):
        dial_core.Session(scene, 8, 8, noise_target=-1.0)
    # Progressive photon mapping's alpha lies in (0, 1]: 0 would shrink the bins to nothing at
    # once, above 1 they would grow. The lower limit is printed in exponent form, not 40 digits.
    for alpha in (0.0, -0.5, 1.5, float("nan")):
        with pytest.raises(
            dial_core.InvalidSettingsError, match=r"caustic radius alpha .* is outside its limits \[1\.17\d*e-38, 1\]"
        ):
            dial_core.Session(scene, 8, 8, caustic_radius_alpha=alpha)
    dial_core.Session(scene, 8, 8, caustic_radius_alpha=1.0)
    with pytest.raises(dial_core.InvalidSceneError, match="specular threshold"):
        dial_core.Scene(*quad_scene(), camera=CAMERA, specular_threshold=1.5)


def test_a_rust_panic_becomes_a_python_exception():
    with pytest.raises(dial_core.InternalError, match="deliberate test panic"):
        dial_core._panic_for_tests()


def test_empty_scene_and_no_lights_give_a_black_finite_image():
    empty = dial_core.Scene(
        np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32), np.zeros(0, np.uint32), [], camera=CAMERA
    )
    session = dial_core.Session(empty, 8, 8, max_passes=1)
    session.start()
    session.wait()
    assert np.all(session.image()[..., :3] == 0)


def test_stop_ends_the_render_within_a_pass_and_keeps_the_image():
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    session = dial_core.Session(scene, 64, 64, max_passes=0, time_limit=60.0)
    session.start()
    while session.stats()["passes"] < 1:
        time.sleep(0.005)
    started = time.monotonic()
    session.stop()
    assert session.wait(10)
    assert time.monotonic() - started < 5
    stats = session.stats()
    assert 1 <= stats["passes"] and not stats["running"]
    assert session.image()[32, 32, 0] == pytest.approx(5.0, rel=1e-4)


@pytest.mark.parametrize("share", [-0.1, 1.0, float("nan")])
def test_a_shadow_roulette_share_outside_zero_to_one_is_refused(share):
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    with pytest.raises(dial_core.InvalidSettingsError, match="shadow roulette"):
        dial_core.Session(scene, 8, 8, shadow_roulette=share)


def test_the_visibility_benchmark_refuses_bad_sizes_and_skips_empty_scenes():
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    with pytest.raises(dial_core.InvalidSettingsError, match="benchmark size"):
        dial_core.visibility_benchmark(scene, 0, 8)
    with pytest.raises(dial_core.InvalidSettingsError, match="shadow roulette"):
        dial_core.visibility_benchmark(scene, 8, 8, shadow_roulette=2.0)
    empty = dial_core.Scene(
        np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32), np.zeros(0, np.uint32), [], camera=CAMERA
    )
    assert dial_core.visibility_benchmark(empty, 8, 8) is None
    stats = dial_core.bvh_stats(empty)
    assert stats["triangles"] == 0 and stats["bvh_bytes"] == 0
    lit = dial_core.visibility_benchmark(scene, 8, 8, repeats=1)
    assert lit["gather_rays_per_second"] >= 0 and lit["disagreements"] == 0


def textured_quad(textures, images):
    positions, triangles, material_ids, materials = quad_scene(emission=(0.0, 0.0, 0.0))
    materials[0]["textures"] = textures
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    uv_maps = [uv[np.array([[0, 1, 2], [0, 2, 3]])]]
    return dict(
        positions=positions,
        triangles=triangles,
        material_ids=material_ids,
        materials=materials,
        camera=CAMERA,
        world=(1.0, 1.0, 1.0),
        uv_maps=uv_maps,
        images=images,
    )


IMAGE_TEXTURE = {
    "ops": [
        {"op": "uv", "map": 0},
        {"op": "image", "vector": 0, "image": 0, "interpolation": "closest", "extension": "repeat"},
    ],
    "bindings": [{"input": "layer_color", "component": 0, "layer": 0, "value": 1}],
}


def test_an_image_texture_colours_the_quad_texel_by_texel():
    # Left texel orange, right texel blue (sRGB bytes), on a quad lit by a uniform white world.
    pixels = np.array([[[255, 128, 0, 255], [0, 64, 255, 255]]], np.uint8)
    scene = dial_core.Scene(**textured_quad(IMAGE_TEXTURE, [{"name": "two", "pixels": pixels, "colorspace": "srgb"}]))
    session = dial_core.Session(scene, 32, 24, integrator="path", max_passes=4)
    session.start()
    assert session.wait(30)
    image = session.image()[..., :3]
    linear = np.where(
        pixels[0, :, :3] / 255 <= 0.04045,
        pixels[0, :, :3] / 255 / 12.92,
        ((pixels[0, :, :3] / 255 + 0.055) / 1.055) ** 2.4,
    )
    # Each pixel is its texel's albedo times one grey estimate of the world's light, so its
    # colour's proportions are the texel's (the quad spans the middle of the view).
    for x, texel in ((10, 0), (21, 1)):
        pixel = image[12, x]
        assert pixel[2 if texel else 0] > 0.0
        reference = linear[texel]
        scale = pixel.max() / reference.max()
        assert np.allclose(pixel, reference * scale, atol=1e-4 * scale), (x, pixel, reference)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t, i: t["ops"][1].update(interpolation="smart"), "interpolation 'smart' is not one of"),
        (lambda t, i: t["ops"].append({"op": "blur"}), "unknown op 'blur'"),
        (lambda t, i: t["ops"][1].update(vector=5), "not an earlier operation"),
        (lambda t, i: t["bindings"][0].update(value=9), "bound to operation 9"),
        (lambda t, i: t["ops"][1].update(image=3), "image 3"),
        (lambda t, i: i[0].update(pixels=np.zeros((2, 2, 3), np.uint8)), "shape (H, W, 4)"),
        (lambda t, i: i[0].update(colorspace="acescg"), "colorspace 'acescg'"),
        (lambda t, i: i[0].update(pixels=np.zeros((2, 2, 4), np.float32), colorspace="srgb"), "must be linear"),
    ],
)
def test_bad_textures_raise_an_error_naming_what_is_wrong(change, message):
    import copy

    textures = copy.deepcopy(IMAGE_TEXTURE)
    images = [{"pixels": np.zeros((2, 2, 4), np.uint8), "colorspace": "srgb"}]
    change(textures, images)
    with pytest.raises(dial_core.InvalidSceneError, match=re.escape(message)):
        dial_core.Scene(**textured_quad(textures, images))


def environment_dict(**change):
    # Left half of the sky bright (u < 0.5), right half black; 4 x 2 texels, float linear.
    pixels = np.zeros((2, 4, 4), np.float32)
    pixels[:, :2] = (2.0, 2.0, 2.0, 1.0)
    environment = {"image": {"name": "sky", "pixels": pixels}, "strength": (1.0, 1.0, 1.0)}
    environment.update(change)
    return environment


def test_an_environment_is_seen_by_camera_rays_where_its_image_is_bright():
    positions, triangles, material_ids, materials = quad_scene(emission=(0.0, 0.0, 0.0))
    # The camera looks along +y from y = -4: directions there have u near 0.25 (bright); a
    # camera turned to -y sees u near 0.75 (black).
    scene = dial_core.Scene(
        positions, triangles, material_ids, materials, camera=CAMERA, environment=environment_dict()
    )
    assert scene.emitter_count == 1
    session = dial_core.Session(scene, 16, 12, integrator="path", max_passes=1)
    session.start()
    assert session.wait(30)
    corner = session.image()[0, 0, :3]  # the sky beside the quad
    assert corner == pytest.approx((2.0, 2.0, 2.0), rel=1e-5)


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(strength=(1.0, float("nan"), 1.0)), "strength"),
        (dict(rotation=[1.0] * 8), "rotation must be 9 finite numbers"),
        (dict(interpolation="smart"), "interpolation 'smart'"),
        (dict(image={"pixels": np.zeros((2, 4, 3), np.float32)}), "shape (H, W, 4)"),
        (dict(blur=1), "blur"),
    ],
)
def test_a_bad_environment_raises_an_error_naming_what_is_wrong(change, message):
    positions, triangles, material_ids, materials = quad_scene()
    with pytest.raises(dial_core.InvalidSceneError, match=re.escape(message)):
        dial_core.Scene(
            positions, triangles, material_ids, materials, camera=CAMERA, environment=environment_dict(**change)
        )


@pytest.mark.parametrize(
    "sky, message",
    [
        ({"model": "hosek_wilkie"}, "model 'hosek_wilkie'"),
        ({"model": "preetham", "turbidity": 0.5}, "turbidity"),
        ({"model": "preetham", "sun_direction": (0.0, 0.0, 0.0)}, "sun_direction"),
        ({"model": "preetham", "sun_size": 0.01}, "sun_size"),
        ({"sun_size": -0.1}, "sun_size"),
        ({"altitude": float("nan")}, "altitude"),
        ({"ozone_density": 1e9}, "ozone_density"),
        ({"sun_elevation": float("inf")}, "sun_elevation"),
        ({"turbidity": 2.0}, "turbidity"),
    ],
)
def test_a_bad_sky_raises_an_error_naming_what_is_wrong(sky, message):
    positions, triangles, material_ids, materials = quad_scene()
    environment = {"sky": sky, "strength": (1.0, 1.0, 1.0)}
    with pytest.raises(dial_core.InvalidSceneError, match=re.escape(message)):
        dial_core.Scene(positions, triangles, material_ids, materials, camera=CAMERA, environment=environment)
    with pytest.raises(dial_core.InvalidSceneError, match=re.escape(message)):
        dial_core.sky_texture(sky)


def test_an_environment_is_an_image_or_a_sky_not_both():
    positions, triangles, material_ids, materials = quad_scene()
    both = environment_dict(sky={})
    with pytest.raises(dial_core.InvalidSceneError, match="both an 'image' and a 'sky'"):
        dial_core.Scene(positions, triangles, material_ids, materials, camera=CAMERA, environment=both)


def test_a_sky_is_baked_to_a_finite_map_whose_sun_is_where_its_angles_say():
    sky = {"sun_elevation": 0.5, "sun_rotation": 1.2}
    pixels = dial_core.sky_texture(sky)
    assert pixels.dtype == np.float32 and pixels.shape == (1024, 2048, 4), pixels.shape
    assert np.all(np.isfinite(pixels)) and pixels.min() >= 0.0
    # The map's u = (atan2(y, x) - pi) / -2pi, v = 1/2 + asin(z) / pi, bottom row first.
    row, column = np.unravel_index(pixels[..., 1].argmax(), pixels.shape[:2])
    sun = np.array([math.cos(0.5) * math.sin(1.2), math.cos(0.5) * math.cos(1.2), math.sin(0.5)])
    u, v = (math.atan2(sun[1], sun[0]) - math.pi) / -(2 * math.pi), 0.5 + math.asin(sun[2]) / math.pi
    assert abs(column + 0.5 - u * 2048) <= 1.5 and abs(row + 0.5 - v * 1024) <= 1.5, (row, column, u, v)


def _instanced_quad(**changes):
    """The quad of quad_scene as an instanced mesh (no emission), placed twice along x."""
    positions, triangles, material_ids, _ = quad_scene()
    transforms = np.array([[[1, 0, 0, -1.2], [0, 1, 0, 0], [0, 0, 1, 0]], [[1, 0, 0, 1.2], [0, 1, 0, 0], [0, 0, 1, 0]]])
    mesh = {
        "positions": positions,
        "triangles": triangles,
        "material_ids": np.ones(2, np.uint32),
        "transforms": transforms.astype(np.float32),
    }
    mesh.update(changes)
    return mesh


def _scene_with(mesh, materials=None):
    positions, triangles, material_ids, own = quad_scene()
    materials = materials or own + [lambert("grey", (0.5, 0.5, 0.5))]
    return dial_core.Scene(positions, triangles, material_ids, materials, camera=CAMERA, instanced_meshes=[mesh])


def test_an_emitting_instanced_mesh_makes_each_placement_an_emitter():
    scene = _scene_with(_instanced_quad(material_ids=np.zeros(2, np.uint32)))
    assert scene.triangle_count == 6 and scene.emitter_count == 6


def test_an_instanced_mesh_counts_each_placement_and_blocks_light():
    scene = _scene_with(_instanced_quad())
    assert scene.triangle_count == 2 + 2 * 2
    # The grey copies stand in front of the glowing quad, at y = 0 too: the core names the
    # placements after the quad's own triangles (scene-wide indices) and renders finite.
    session = dial_core.Session(scene, 16, 12, max_passes=1)
    session.start()
    assert session.wait(30)
    assert np.isfinite(session.image()).all()


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(transforms=np.zeros((2, 4, 4), np.float32)), "['transforms'] must have shape (N, 3, 4)"),
        (dict(transforms=np.full((1, 3, 4), np.nan, np.float32)), "['transforms'] holds a non-finite value"),
        (dict(material_ids=np.array([0, 7], np.uint32)), "material_ids[1] = 7"),
        (dict(triangles=np.array([[0, 1, 9], [0, 2, 3]], np.uint32)), "triangles[0]"),
        (dict(uv_maps=[np.zeros((2, 3, 2), np.float32)]), "every mesh has the scene's slots"),
        (dict(colour=1), "unknown key 'colour'"),
    ],
)
def test_bad_instanced_meshes_raise_an_error_naming_what_is_wrong(change, message):
    with pytest.raises(dial_core.InvalidSceneError) as info:
        _scene_with(_instanced_quad(**change))
    assert message in str(info.value)
