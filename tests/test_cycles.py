"""Dial's reference integrator against Cycles, inside the same bpy, where the physics is the
same: Lambertian walls, a perfect mirror (Glossy BSDF, roughness 0, no Fresnel in either),
smooth glass with the exact dielectric Fresnel, and Blender's lights in watts.

The tolerance comes from the noise of both renders (see cycles_reference.block_z_scores):
each renderer runs twice with independent seeds, block means of 8×8 pixels are compared,
and each block-and-channel difference is divided by its standard deviation estimated from
the two runs' per-pixel differences. Two gates:
- no single block is off: max |z| below the two-sided Bonferroni bound for a family-wise
  false-alarm rate of 1e-3 over all blocks and channels (about 4.7 for 64 blocks × 3);
- no image-wide bias hiding under per-block noise: the mean z over blocks is within
  4 standard errors of 0 (channels of a block are correlated, so the count is the blocks').
Power of the gates, measured by scaling Dial's images before the comparison
(`.venv/bin/python bench/cycles_gate_power.py`): a uniform 1 % bias fails both gates in all
three scenes (max |z| 5.1–8.4, mean z 0.9–1.6); 0.5 % fails the mean-z gate in the Cornell
box and the lights room (0.69, 0.82 against 0.5); unbiased, max |z| is 2.9–3.0.
"""

import bpy
import numpy as np
import pytest

import cycles_reference

import dial

if not dial.is_registered():
    dial.register()
from dial.engine import session  # noqa: E402
from dial.engine.settings import RenderSettings  # noqa: E402

BLOCK = 8
BOUNCES = 12


def open_scene(name, size):
    bpy.ops.wm.open_mainfile(filepath=f"{dial_repo()}/blend_scenes/{name}.blend")
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    return scene


def dial_repo():
    import pathlib

    return str(pathlib.Path(__file__).resolve().parent.parent)


def render_dial(passes, seed, size):
    """float32 (H, W, 3) linear RGB, top row first: render_scene's image (no RenderEngine)."""
    settings = RenderSettings(integrator="path", passes=passes, seed=seed, max_bounces=BOUNCES)
    return session.render_scene(bpy.context.evaluated_depsgraph_get(), settings, size, size).image


@pytest.mark.parametrize(
    "name, size, dial_passes, cycles_samples, model_tolerance",
    [
        ("cornell_box", 64, 256, 256, 0.0),
        ("cornell_spheres", 64, 512, 512, 0.0),
        ("lights_room", 64, 512, 512, 0.0),
        ("floor_contact", 64, 256, 256, 0.0),
        ("closed_room", 64, 512, 512, 0.0),
        # Rough metals share Cycles' physics (GGX with its albedo scaling); rough plastics do not
        # quite: Dial weights the diffuse base by 1 - F(wo), Cycles by one minus the specular
        # layer's albedo, +2.0 % at roughness 0.8 (bench/roughness_sweep.py, docs/benchmarks.md).
        ("roughness_sweep", 64, 256, 256, 0.03),
    ],
)
def test_path_agrees_with_cycles_on_block_means(name, size, dial_passes, cycles_samples, model_tolerance):
    assert_agrees_with_cycles(name, open_scene(name, size), size, dial_passes, cycles_samples, model_tolerance)


def diffuse_startup_scene(size):
    """Blender's startup cube, its material made Lambertian (physics both renderers share)."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    if not dial.is_registered():
        dial.register()
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    tree = bpy.data.materials["Material"].node_tree
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.links.new(diffuse.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return scene


def test_the_right_eye_of_a_stereo_render_agrees_with_cycles():
    """Each eye has its own camera (Blender's per-view matrix and shift): the right eye of the
    default cube, 0.3 m from the left, against Cycles' right eye."""
    import helpers

    size = 64
    scene = diffuse_startup_scene(size)
    scene.render.use_multiview, scene.render.views_format = True, "STEREO_3D"
    bpy.data.cameras["Camera"].stereo.interocular_distance = 0.3
    dial_runs = []
    for seed in (11, 12):
        outcomes = helpers.render_outcomes(scene, passes=256, seed=seed, integrator="path", max_bounces=BOUNCES)
        dial_runs.append(outcomes[("ViewLayer", "right")].image)
    right = scene.render.views["right"].file_suffix  # Blender writes one file per view
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, BOUNCES, view_suffix=right) for seed in (11, 12)]
    cycles_reference.assert_runs_agree("startup cube, right eye", dial_runs, cycles_runs, size)
    # The eyes differ by more than the noise: the test sees which eye it compares.
    left = outcomes[("ViewLayer", "left")].image
    assert (
        np.abs(cycles_reference.block_means(left, BLOCK) - cycles_reference.block_means(dial_runs[1], BLOCK)).max()
        > 0.05
    )


@pytest.mark.parametrize("shape", ["SQUARE", "DISK"])
def test_a_stretched_square_or_disk_area_light_agrees_with_cycles(shape):
    """Blender's default area light shapes on an unevenly scaled object: a rectangle or an
    ellipse in both renderers (issue 13: Dial once refused them)."""
    scene = diffuse_startup_scene(64)
    scene.world = None  # the area light alone: its shape matters most
    light = bpy.data.lights["Light"]
    light.type = "AREA"
    light = bpy.data.lights["Light"]
    light.shape, light.size, light.energy = shape, 1.0, 2000.0
    lamp = bpy.data.objects["Light"]
    lamp.scale = (3.0, 0.4, 1.0)
    lamp.rotation_mode = "QUATERNION"
    lamp.rotation_quaternion = (-lamp.location).to_track_quat("-Z", "Y")
    assert_agrees_with_cycles(f"startup cube, stretched {shape.lower()} light", scene, 64, 256, 256)


def assert_agrees_with_cycles(name, scene, size, dial_passes, cycles_samples, model_tolerance=0.0):
    dial_runs = [render_dial(dial_passes, seed, size) for seed in (11, 12)]
    cycles_runs = [cycles_reference.render_cycles(scene, cycles_samples, seed, BOUNCES) for seed in (11, 12)]
    cycles_reference.assert_runs_agree(name, dial_runs, cycles_runs, size, model_tolerance)
