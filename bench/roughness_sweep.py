"""Dial's `path` against Cycles on rough reflections: a sphere of Principled BSDF (metal: white
0.9, metallic; plastic: blue base colour, specular 0.5; glass: white, Transmission Weight 1) at
each roughness, filling the view, under a uniform world and beside an area light; prints the
image means' ratio per roughness.

    .venv/bin/python bench/roughness_sweep.py [--roughness 0.1,0.2,0.3,0.5,0.8] [--size 64] [--passes 256] [--kinds metal,plastic,glass]

Dial maps a Blender roughness to a GGX lobe of the same width, alpha = roughness^2 (add-on:
sync/material.py kappa_from_roughness), with Cycles' albedo-scaling energy compensation; a ratio
away from 1 by more than the seeds' spread (printed beside it) is the model, not noise.
"""

import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import bpy  # noqa: E402

import cycles_reference  # noqa: E402
import helpers  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402


def build(kind, roughness, size):
    helpers.factory_empty_scene()
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=1.0)
    sphere = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    material = bpy.data.materials.new("Sphere")
    material.use_nodes = True
    tree = material.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    if kind == "metal":
        bsdf.inputs["Metallic"].default_value = 1.0
        bsdf.inputs["Base Color"].default_value = (0.9, 0.9, 0.9, 1.0)
    elif kind == "glass":
        bsdf.inputs["Transmission Weight"].default_value = 1.0
        bsdf.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    else:
        bsdf.inputs["Base Color"].default_value = (0.2, 0.3, 0.6, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    sphere.data.materials.append(material)
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.5
    scene.world = world
    light = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
    light.data.energy, light.data.size = 300.0, 1.0
    light.location = (2.0, -2.0, 2.5)
    light.rotation_euler = (math.radians(45), 0, math.radians(45))
    scene.collection.objects.link(light)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location, camera.rotation_euler = (0.0, -3.2, 0.0), (math.radians(90), 0, 0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--roughness", default="0.1,0.2,0.3,0.5,0.8")
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--passes", type=int, default=256)
    parser.add_argument("--kinds", default="metal,plastic,glass")
    args = parser.parse_args()
    core = import_core()
    print(f"{args.size}², {args.passes} passes / samples, two seeds each; image mean path / Cycles")
    for kind in args.kinds.split(","):
        for roughness in (float(r) for r in args.roughness.split(",")):
            scene = build(kind, roughness, args.size)
            core_scene = build_core_scene(helpers.export_through_render(scene))
            scene.render.resolution_x = scene.render.resolution_y = args.size
            dial_means = []
            for seed in (1, 2):
                session = core.Session(
                    core_scene, args.size, args.size, integrator="path", max_passes=args.passes, seed=seed
                )
                session.start()
                session.wait()
                dial_means.append(session.image()[..., :3].mean())
            cycles_means = [cycles_reference.render_cycles(scene, args.passes, seed, 12).mean() for seed in (1, 2)]
            ratio = np.mean(dial_means) / np.mean(cycles_means)
            spread = abs(dial_means[0] - dial_means[1]) / np.mean(dial_means)
            print(f"{kind:8s} roughness {roughness:.2f}: {ratio:.3f} (seeds differ by {spread:.1%})", flush=True)


if __name__ == "__main__":
    main()
