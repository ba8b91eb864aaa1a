"""Renders through the add-on's real path (bpy.ops.render.render, engine DIAL) in this bpy process.

Region checks use fractions of the frame (y from the top). The regions were picked from
256x192 renders of the sample scenes (see blend_scenes/make_scenes.py for the geometry);
the thresholds leave a wide margin over the values seen at 64x48 across several seeds.
"""

import time
import types

import bpy
import numpy as np
import pytest

from dial.engine import final, session
from dial.engine.outcome import rgba_to_rgb
from dial.engine.settings import RenderSettings
from dial.sync import sync_depsgraph

import helpers
from helpers import SCENE_NAMES, luminance, region, render_dial, render_outcome

W, H = 64, 48  # 4:3, the frame the regions below were chosen in
PASSES = 32


def _cornell_walls(image):
    red = region(image, 0.2, 0.7, 0.02, 0.2)
    green = region(image, 0.2, 0.7, 0.8, 0.97)
    # Red wall (0.63, 0.065, 0.05): its red channel is ~10x its green one (0.33 vs 0.03 at
    # 64x48); the green wall (0.14, 0.45, 0.091) ~3x. Colour bleeding cannot bring either
    # ratio near 1, so 2x is a safe margin that still fails if channels were swapped.
    assert red[0] > 2.0 * red[1] and red[0] > 2.0 * red[2], f"left wall is not red: {red}"
    assert green[1] > 2.0 * green[0] and green[1] > 2.0 * green[2], f"right wall is not green: {green}"


def _ceiling_light(image):
    light = region(image, 0.0, 0.05, 0.42, 0.58)
    # The emitter (strength 15, white) is seen directly: the region is inside the light quad
    # and reads ~14.5 (a little of its edge is cut by the pixel grid). Above 10 means the
    # emitter shows with about its radiance; below it something dims direct emission.
    assert luminance(light) > 10.0, f"ceiling light region {light}"
    return light


def check_cornell_box(image):
    _ceiling_light(image)
    _cornell_walls(image)
    back = region(image, 0.25, 0.375, 0.375, 0.625)  # back wall below the light: ~0.55
    dark = region(image, 0.8, 0.95, 0.25, 0.45)  # front face of the short block, lit only indirectly: ~0.02
    # ~25x apart at 32 passes; 5x tolerates noise and still fails if direct light were lost
    # (the back wall would then be about as dark as the indirectly lit face).
    assert luminance(back) > 5.0 * luminance(dark), f"back wall {back} vs shadowed block face {dark}"
    assert luminance(back) > 0.2, f"back wall too dark: {back}"


def check_cornell_spheres(image):
    _ceiling_light(image)
    _cornell_walls(image)
    back = region(image, 0.25, 0.375, 0.375, 0.625)  # ~0.5
    # The mirror sphere's centre reflects the open front of the box (black world): exactly 0
    # when the mirror is a perfect specular reflector; 0.02 allows a stray firefly.
    mirror_centre = region(image, 0.69, 0.76, 0.33, 0.37)
    assert luminance(mirror_centre) < 0.02, f"mirror sphere centre should reflect the black outside: {mirror_centre}"
    assert luminance(back) > 0.2, f"back wall too dark: {back}"


def check_prism(image):
    # The dispersed spectrum on the screen: somewhere red and blue differ strongly, which a
    # non-dispersive render (R = B wherever the white light lands) never shows.
    assert np.isfinite(image).all()
    assert np.abs(image[..., 0] - image[..., 2]).max() > 0.05, "no colour separation"


def check_caustic(image):
    lit = region(image, 0.375, 0.625, 0.0, 0.1)  # ground left of the sphere, lit directly: ~0.5
    shadow = region(image, 0.5, 0.6, 0.25, 0.45)  # the sphere's shadow beside the caustic: ~0.016
    caustic = region(image, 0.58, 0.66, 0.5, 0.68)  # focus of the glass sphere inside its shadow: 0.6..1.9
    sky = region(image, 0.0, 0.08, 0.0, 1.0)  # beyond the ground plane, black world
    # The shadow must be at least 5x darker than the lit ground (it is ~30x).
    assert luminance(lit) > 5.0 * luminance(shadow), f"lit ground {lit} vs shadow {shadow}"
    # The caustic is noisy (light found only through the glass), but its region mean has
    # been 40..100x the shadow's; 5x still fails if refraction did not focus light there.
    assert luminance(caustic) > 5.0 * luminance(shadow), f"caustic {caustic} vs shadow {shadow}"
    assert luminance(sky) < 1e-3, f"black world should be black: {sky}"


def check_roughness_spheres(image):
    sky = region(image, 0.0, 0.1, 0.0, 1.0)
    floor = region(image, 0.85, 1.0, 0.1, 0.9)  # floor in front of the spheres, under the area light
    spheres = region(image, 0.5, 0.6, 0.25, 0.75)  # the front row of copper spheres
    # Camera rays that miss everything see the world (grey 0.02) exactly; 2% covers float rounding.
    np.testing.assert_allclose(sky, 0.02, rtol=0.02, err_msg="world radiance seen directly")
    # The area light makes the floor ~0.46: more than 10x the world alone could give.
    assert luminance(floor) > 10.0 * 0.02, f"floor {floor}"
    # Copper (0.95, 0.64, 0.54): the spheres' red channel is ~1.5x their green one.
    assert spheres[0] > 1.2 * spheres[1], f"spheres not copper coloured: {spheres}"


def check_depth_of_field(image):
    # World (0.03, 0.035, 0.05) seen directly, at the frame's sides: the bokeh discs of the
    # emitters lie between x = 0.2 and 0.8 of the frame.
    sky = 0.5 * (region(image, 0.0, 0.22, 0.0, 0.08) + region(image, 0.0, 0.22, 0.92, 1.0))
    bokeh = region(image, 0.0, 0.14, 0.1, 0.9)  # band of the defocused emitters (10 m away): ~0.75
    floor = region(image, 0.45, 0.55, 0.0, 0.12)  # sunlit floor at the left edge: ~0.43
    # Direct view of the world: its colour up to float rounding (the floor's horizon and the
    # discs are well away); 2% tolerance. Blue above red shows the channel order.
    np.testing.assert_allclose(sky, (0.03, 0.035, 0.05), rtol=0.02, err_msg="world seen directly")
    assert luminance(bokeh) > 5.0 * luminance(sky), f"bokeh emitters {bokeh} vs sky {sky}"
    assert luminance(floor) > 5.0 * luminance(sky), f"sunlit floor {floor} vs sky {sky}"


def check_lights_room(image):
    sky = region(image, 0.0, 0.1, 0.3, 0.7)  # open top of the room, black world
    spot_pool = region(image, 0.66, 0.72, 0.58, 0.86)  # floor around the ball under the spot: ~0.71
    point_wall = region(image, 0.3, 0.55, 0.0, 0.06)  # left wall next to the point light: ~0.6
    front = region(image, 0.88, 1.0, 0.2, 0.8)  # floor near the camera, sun and bounce light only: ~0.35
    assert luminance(sky) < 1e-3, f"open top should show the black world: {sky}"
    # Pools of light vs the floor that only the sun and bounces reach: ~2x and ~1.7x; 1.3x
    # keeps a margin for noise yet fails if the spot or point light contributed nothing.
    assert luminance(spot_pool) > 1.3 * luminance(front), f"spot pool {spot_pool} vs floor {front}"
    assert luminance(point_wall) > 1.3 * luminance(front), f"wall by the point light {point_wall} vs floor {front}"


def check_lamp_in_glass(image):
    lamp = region(image, 0.38, 0.48, 0.5, 0.58)
    # The emitter (strength 60) behind four glass surfaces keeps 0.96^4 of it at normal
    # incidence (~51); the region's edge pixels and oblique views read ~42 at 32 passes. Under
    # 30 means eye paths lost the lamp through the glass.
    assert luminance(lamp) > 30.0, f"lamp seen through the shell: {lamp}"
    _cornell_walls(image)
    back = region(image, 0.15, 0.3, 0.3, 0.45)
    # Every light path leaves the shell through two refractions (caustic photons for the
    # direct light, VPLs stored behind the glass for the rest): ~0.6 here, 0 if either broke.
    assert luminance(back) > 0.3, f"back wall, lit only through the glass: {back}"


def check_floor_contact(image):
    sky = region(image, 0.0, 0.2, 0.0, 1.0)  # the world (grey 0.05) above the horizon
    floor = region(image, 0.85, 1.0, 0.1, 0.9)  # floor in front of the objects: ~0.29
    np.testing.assert_allclose(sky, 0.05, rtol=0.02, err_msg="world seen directly")
    # The lamp lights the floor ~6x brighter than the world alone (0.05 x albedo 0.7 could give
    # 0.035); 3x fails if the lamp's light were lost.
    assert luminance(floor) > 3.0 * 0.05, f"floor {floor}"


def check_closed_room(image):
    # The lamp (strength 30) seen directly on the ceiling: its brightest pixel is its radiance.
    assert image[: int(0.15 * image.shape[0])].max() > 20.0, "ceiling lamp not seen"
    # Every wall is lit only by light that bounced; red and green still dominate their walls
    # (~10x and ~2.6x at 64x48, 32 passes); _cornell_walls asks 2x.
    _cornell_walls(image)
    ceiling = region(image, 0.0, 0.06, 0.2, 0.35)  # beside the lamp, lit only by bounces: ~0.07
    assert luminance(ceiling) > 0.02, f"ceiling {ceiling}"


def check_roughness_sweep(image):
    # Centre columns of the five spheres in each row (the render at 256x128 puts them there).
    columns = (0.13, 0.32, 0.5, 0.68, 0.87)
    metals = [region(image, 0.25, 0.39, x - 0.035, x + 0.035) for x in columns]
    plastics = [region(image, 0.61, 0.75, x - 0.035, x + 0.035) for x in columns]
    for roughness, metal, plastic in zip((0.1, 0.2, 0.3, 0.5, 0.8), metals, plastics):
        # The grey metal reflects a grey world, floor and light: its channels within 5 %; a
        # metal darkened by lost energy (the Blinn-Phong lobe gave 0.47 of Cycles at 0.8) would
        # fall below the world's 0.3 it mostly reflects.
        assert metal.max() - metal.min() < 0.05 * metal.mean(), f"metal {roughness}: {metal}"
        assert luminance(metal) > 0.25, f"metal {roughness}: {metal}"
        # The blue plastic (0.2, 0.3, 0.6) stays blue under its white highlights.
        assert plastic[2] > 1.3 * plastic[0], f"plastic {roughness}: {plastic}"


SCENE_CHECKS = {
    "cornell_box": check_cornell_box,
    "cornell_spheres": check_cornell_spheres,
    "caustic": check_caustic,
    "roughness_spheres": check_roughness_spheres,
    "depth_of_field": check_depth_of_field,
    "lights_room": check_lights_room,
    "lamp_in_glass": check_lamp_in_glass,
    "prism": check_prism,
    "floor_contact": check_floor_contact,
    "closed_room": check_closed_room,
    "roughness_sweep": check_roughness_sweep,
}


def test_every_sample_scene_has_a_check():
    assert set(SCENE_CHECKS) == set(SCENE_NAMES)
    import glob
    import os

    found = {os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(helpers.BLEND_DIR, "*.blend"))}
    assert found == set(SCENE_NAMES), f"blend_scenes/ holds {sorted(found)}"


# The scenes render with their own integrator (auto, the default); a check that needed light
# transport dial lacks would name the integrator it runs on here.
SCENE_INTEGRATORS = {}


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_sample_scene_renders_and_is_lit_where_light_falls(open_blend, name):
    scene = open_blend(name)
    assert scene.render.engine == "DIAL"
    assert scene.dial.integrator == "auto"  # the sample scenes keep the default
    outcome = render_outcome(scene, W, H, passes=PASSES, seed=1, integrator=SCENE_INTEGRATORS.get(name))
    image = outcome.image
    assert image.shape == (H, W, 3) and image.dtype == np.float32
    assert np.isfinite(image).all()
    assert outcome.passes == PASSES and not outcome.cancelled and not outcome.error
    assert outcome.warnings == [], f"the sample scenes use only supported features: {outcome.warnings}"
    assert image.min() >= 0.0
    SCENE_CHECKS[name](image)


@pytest.mark.parametrize(
    "width, height, percentage", [(24, 40, 100), (40, 24, 100), (80, 60, 50), (4, 9, 100)]
)  # Blender clamps sizes to >= 4
def test_render_size_follows_resolution_and_percentage(open_blend, width, height, percentage):
    scene = open_blend("cornell_box")
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = percentage
    scene.dial.passes = 2
    outcome = render_outcome(scene)
    expected = (height * percentage // 100, width * percentage // 100, 3)
    assert outcome.image.shape == expected
    assert np.isfinite(outcome.image).all()
    # Whatever the aspect, the image is upright: its top third (the ceiling round the light,
    # which a wide frame crops out) is brighter than its bottom third (the floor's front, lit
    # from above at a slant). Means, not the brightest pixel: at 40x24 the light is out of
    # frame, and at 2 passes a pixel's noise on a wall can outshine the others (1.2 against
    # 1.1 on the top rows).
    third = max(1, expected[0] // 3)
    top, bottom = outcome.image[:third].mean(), outcome.image[-third:].mean()
    assert top > bottom, f"top third {top:.3f}, bottom third {bottom:.3f}"


def test_render_dial_helper_is_deterministic_per_seed(open_blend):
    scene = open_blend("cornell_box")
    a = render_dial(scene, 32, 24, 2, seed=3)
    b = render_dial(scene, 32, 24, 2, seed=3)
    c = render_dial(scene, 32, 24, 2, seed=4)
    assert a.shape == (24, 32, 3) and a.dtype == np.float32 and a.flags.c_contiguous
    np.testing.assert_array_equal(a, b)  # same seed, same scene: the same image, bit for bit
    assert not np.array_equal(a, c), "another seed should give other noise"


# ---------------------------------------------------------------------------
# Blender's default startup scene


def test_factory_startup_cube_renders_lit_in_process(startup_scene):
    names = {obj.name for obj in startup_scene.objects}
    assert {"Cube", "Light", "Camera"} <= names
    outcome = render_outcome(startup_scene, 48, 36, passes=8)
    image = outcome.image
    assert image.shape == (36, 48, 3) and np.isfinite(image).all()
    centre = region(image, 0.4, 0.6, 0.4, 0.6)  # the cube fills the middle of the default camera's view
    corners = np.concatenate([image[:3, :3].reshape(-1, 3), image[:3, -3:].reshape(-1, 3)])
    # The 1000 W point light makes the grey cube ~0.2 there; 0.02 is far above black (the
    # world is a dark grey 0.05, the corners show it) and far below the lit cube.
    assert luminance(centre) > 0.02, f"cube centre {centre}"
    assert luminance(centre) > 2.0 * float(corners.mean()), f"cube {centre} vs background {corners.mean(axis=0)}"


# ---------------------------------------------------------------------------
# Stopping a render


def test_run_session_stops_on_request_and_returns_the_partial_image(open_blend):
    open_blend("cornell_box")
    data = sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    core_scene = session.build_core_scene(data)
    settings = RenderSettings(passes=0, time_limit=60.0, seed=0)  # no pass limit, 60 s
    seen = []
    start = time.monotonic()
    rgba, stats, cancelled = session.run_session(
        core_scene,
        48,
        36,
        settings,
        on_progress=lambda s: seen.append(int(s["passes"])),
        should_stop=lambda: bool(seen) and seen[-1] >= 1,
    )
    elapsed = time.monotonic() - start
    # A pass at 48x36 takes milliseconds; "a few seconds" is generous for a loaded machine
    # and far below the 60 s the session would otherwise run.
    assert elapsed < 10.0, f"stopping took {elapsed:.1f} s"
    assert cancelled
    assert stats["passes"] >= 1 and not stats["running"]
    assert rgba.shape == (36, 48, 4)
    image = rgba_to_rgb(rgba)
    assert np.isfinite(image).all() and image.max() > 0.0


def test_render_final_esc_with_a_fake_engine_keeps_the_partial_image(open_blend, monkeypatch):
    # An interactive F12 render: not background mode (so Esc can stop it and the result is
    # refreshed while rendering), neither a pass count nor a time limit.
    monkeypatch.setattr(final, "bpy", types.SimpleNamespace(app=types.SimpleNamespace(background=False)))
    scene = open_blend("cornell_box")
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
    scene.dial.passes = 0
    scene.dial.time_limit = 0.0
    fake = helpers.FakeRenderEngine(stop_after=1.2)
    start = time.monotonic()
    outcome = final.render_final(fake, bpy.context.evaluated_depsgraph_get()).last
    elapsed = time.monotonic() - start
    assert outcome is not None and not outcome.error, outcome and outcome.error
    # Esc at 1.2 s: render_final returns within the pass in flight (ms) plus polling.
    assert elapsed < 6.0, f"took {elapsed:.1f} s"
    assert outcome.cancelled and outcome.passes >= 1
    assert fake.ended and not any("ERROR" in kind for kind, _ in fake.reports)
    # The result is refreshed every IMAGE_UPDATE_SECONDS (0.25 s) while rendering: 1.2 s of
    # rendering gives ~4 updates; at least 2 allows for a slow start of the session.
    assert fake.updates >= 2, f"the render result was updated {fake.updates} times"
    combined = fake.results[0].combined
    assert len(combined.writes) == fake.updates + 1  # the progressive images, then the final one
    last_write = combined.writes[-1]
    assert last_write.shape == (48, 64, 4)
    assert np.isfinite(last_write).all() and last_write[..., :3].max() > 0.0
    np.testing.assert_array_equal(last_write[..., 3], 1.0)
    # Blender's row 0 is the bottom: the written rect is the outcome image upside down.
    np.testing.assert_array_equal(last_write[::-1, :, :3], outcome.image)
    # ... so the ceiling light (top of the picture) is in the rect's last rows.
    assert last_write[-3:, :, :3].max() > 10.0 and last_write[:3, :, :3].max() < 5.0
    assert any("Pass" in line for line in fake.stats)  # the header shows the pass count
    # No pass limit: the header must not promise one ("Pass N", not "Pass N/0").
    assert not any("/0 " in line for line in fake.stats)


def test_background_render_without_halt_condition_falls_back_to_a_pass_count(clean_scene):
    scene = helpers.lit_test_scene()
    scene.dial.passes = 0
    scene.dial.time_limit = 0.0
    outcome = render_outcome(scene, 8, 8)
    from dial.properties import BACKGROUND_FALLBACK_PASSES

    assert outcome.passes == BACKGROUND_FALLBACK_PASSES
    assert any("cannot be stopped" in w for w in outcome.warnings), outcome.warnings


def test_time_limit_stops_a_render_without_pass_limit(clean_scene):
    scene = helpers.lit_test_scene()
    scene.dial.passes = 0
    scene.dial.time_limit = 0.5
    start = time.monotonic()
    outcome = render_outcome(scene, 16, 16)
    elapsed = time.monotonic() - start
    # 0.5 s limit plus scene building and one pass in flight; 5 s is a loose upper bound.
    assert 0.4 < elapsed < 5.0, elapsed
    assert outcome.passes >= 1 and np.isfinite(outcome.image).all() and outcome.image.max() > 0.0


# ---------------------------------------------------------------------------
# Row order in Blender's render result


def _top_left_emitter_scene():
    """Camera at the origin looking down -Z; an emissive quad only in the top-left quadrant of the view."""
    scene = helpers.factory_empty_scene()
    helpers.add_camera()
    # Default sensor 36 mm, lens 50 mm: at 5 m the square view spans x, y in [-1.8, 1.8].
    glow = helpers.emission_material("Glow", 4.0, (1.0, 0.5, 0.25))
    helpers.quad("Glow Quad", (-0.9, 0.9, -5.0), 0.7, 0.7, [glow])
    return scene


def test_render_result_rows_are_flipped_into_blender_order(clean_scene, tmp_path):
    scene = _top_left_emitter_scene()
    scene.render.resolution_x = scene.render.resolution_y = 32
    scene.render.resolution_percentage = 100
    scene.dial.passes = 1
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGB"
    path = str(tmp_path / "flip.exr")
    scene.render.filepath = path
    scene.render.use_file_extension = False
    outcome = render_outcome(scene, write_still=True)

    # The engine's own image is top row first: the emitter is at the top left.
    image = outcome.image
    assert image[:16, :16].min(axis=(0, 1))[0] >= 0.0
    np.testing.assert_allclose(image[8, 8], (4.0, 2.0, 1.0), rtol=1e-5)  # emitter seen directly: Color x Strength
    assert image[16:, :].max() == 0.0 and image[:, 16:].max() == 0.0  # nothing else emits, black world

    # Blender's render result, saved as a float EXR and read back (images store row 0 at
    # the bottom; load_image_top_first flips): it must show the same picture.
    saved, info = helpers.load_image_top_first(path)
    assert info["is_float"] and info["size"] == (32, 32)
    # A 32-bit float EXR holds the render result exactly (float tolerance only).
    np.testing.assert_allclose(saved[..., :3], image, rtol=1e-6, atol=1e-6)
    assert saved[4:12, 4:12, 0].min() > 3.9 and saved[20:, :, :3].max() == 0.0
