"""Scenes in large units (issue 16, item 6): Suzanne on a floor under an area light, built at
1 and at 65 536 units per metre (the coordinates of a raw Stanford bunny PLY), with the lamp's
power scaled by the square of the scale so the image stays the same. Both are Lambertian
(Diffuse BSDF, 0.8) and flat-shaded, physics Dial and Cycles share (smooth shading of a
mesh this coarse is not: docs/benchmarks.md).

Dial's ray offsets and the area light's sampling scale with the scene, so the two builds give
the same image up to float rounding, and that image agrees with Cycles' at the large scale
(block z-tests, cycles_reference.assert_runs_agree).
"""

import math

import bpy
import mathutils
import numpy as np

import cycles_reference
import helpers

SIZE = 48
BOUNCES = 12
LARGE = 65536.0


def suzanne_on_a_floor(scale):
    scene = helpers.factory_empty_scene()
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.world = None
    grey = helpers.diffuse_material("Grey")
    bpy.ops.mesh.primitive_monkey_add(size=scale, location=(0.0, 0.0, 0.5 * scale))
    bpy.context.active_object.data.materials.append(grey)
    bpy.ops.mesh.primitive_plane_add(size=6.0 * scale, location=(0.0, 0.0, 0.0))
    bpy.context.active_object.data.materials.append(grey)
    light = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
    light.data.size, light.data.energy = 0.6 * scale, 200.0 * scale**2
    light.location, light.rotation_euler = (
        (0.6 * scale, -0.6 * scale, 2.0 * scale),
        (math.radians(20), math.radians(15), 0.0),
    )
    scene.collection.objects.link(light)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.data.clip_start, camera.data.clip_end = 0.01 * scale, 100.0 * scale
    camera.location = mathutils.Vector((0.0, -3.0, 1.2)) * scale
    target = mathutils.Vector((0.0, 0.0, 0.4)) * scale
    camera.rotation_euler = (target - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def test_a_scene_in_large_units_renders_as_in_metres():
    small = helpers.render_dial(suzanne_on_a_floor(1.0), SIZE, SIZE, 64, 5, "path", BOUNCES)
    large = helpers.render_dial(suzanne_on_a_floor(LARGE), SIZE, SIZE, 64, 5, "path", BOUNCES)
    # The same samples through a scene 65 536 times larger: float rounding of positions (2^-24
    # relative) moves a few rays across a silhouette, so pixels may differ; the image mean by
    # far less than its noise (about 1 % at 64 passes).
    assert np.isfinite(large).all() and large.mean() > 0.01
    assert abs(large.mean() / small.mean() - 1.0) < 2e-3, (large.mean(), small.mean())


def test_a_scene_in_large_units_agrees_with_cycles():
    scene = suzanne_on_a_floor(LARGE)
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 256, seed, "path", BOUNCES) for seed in (31, 32)]
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, BOUNCES) for seed in (31, 32)]
    cycles_reference.assert_runs_agree("Suzanne at 65 536 units per metre", dial_runs, cycles_runs, SIZE)
