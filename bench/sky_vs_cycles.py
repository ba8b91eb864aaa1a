"""Dial's Sky Texture bake against Cycles' own (issue 16, item 4): each case's world alone is
rendered by Cycles as an equirectangular panorama (a camera at the origin looking along +x,
WIDTH x WIDTH/2, SAMPLES samples, one bounce) and compared with dial_core.sky_texture's map
averaged down to the same pixels (both are area means over a pixel). Prints, per case, the
bake's time and map width, the solid-angle-weighted mean ratio Dial / Cycles per channel, and
the per-pixel |Dial / Cycles - 1| above the horizon (median, p90, p99, max) and 0-7 degrees
below it (p90):

    .venv/bin/python bench/sky_vs_cycles.py [--width 512] [--samples 16] [--sun-samples 512]

Cases with a sun disc are rendered with --sun-samples (the disc, 0.0095 rad across, covers
half a pixel: 16 samples put 1.5x its power into it in one seed).
"""

import argparse
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
import bpy  # noqa: E402
import dial_core  # noqa: E402
import numpy as np  # noqa: E402

import cycles_reference  # noqa: E402

BLENDER_TYPE = {
    "multiple_scattering": "MULTIPLE_SCATTERING",
    "single_scattering": "SINGLE_SCATTERING",
    "preetham": "PREETHAM",
}

# Every setting away from its default: a sun 45 degrees high turned 1 rad, 2 km up, dense air.
HAZY_HIGH_SUN = {
    "sun_elevation": math.radians(45.0),
    "sun_rotation": 1.0,
    "altitude": 2000.0,
    "air_density": 2.0,
    "aerosol_density": 3.0,
    "ozone_density": 0.5,
    "sun_disc": False,
}

CASES = {
    "multiple, sun 15 deg": {"model": "multiple_scattering", "sun_elevation": math.radians(15.0)},
    "multiple, sun 15 deg, no disc": {
        "model": "multiple_scattering",
        "sun_elevation": math.radians(15.0),
        "sun_disc": False,
    },
    "multiple, sun 45 deg turned 1 rad, 2 km, densities 2/3/0.5, no disc": {
        "model": "multiple_scattering",
        **HAZY_HIGH_SUN,
    },
    "multiple, sun 3 deg below the horizon, no disc": {
        "model": "multiple_scattering",
        "sun_elevation": -0.05,
        "sun_disc": False,
    },
    "multiple, sun 60 deg turned -2 rad, disc 0.05 rad": {
        "model": "multiple_scattering",
        "sun_elevation": 1.05,
        "sun_rotation": -2.0,
        "sun_size": 0.05,
    },
    "single, sun 15 deg": {"model": "single_scattering", "sun_elevation": math.radians(15.0)},
    "single, sun 15 deg, no disc": {
        "model": "single_scattering",
        "sun_elevation": math.radians(15.0),
        "sun_disc": False,
    },
    "single, sun 30 deg turned 60 deg, no disc": {
        "model": "single_scattering",
        "sun_elevation": math.radians(30.0),
        "sun_rotation": math.radians(60.0),
        "sun_disc": False,
    },
    "single, sun 45 deg turned 1 rad, 2 km, densities 2/3/0.5, no disc": {
        "model": "single_scattering",
        **HAZY_HIGH_SUN,
    },
    "preetham, turbidity 2.2, sun 15 deg": {
        "model": "preetham",
        "sun_direction": (0.0, math.cos(math.radians(15.0)), math.sin(math.radians(15.0))),
    },
    "preetham, turbidity 6, sun 50 deg turned 1 rad": {
        "model": "preetham",
        "turbidity": 6.0,
        "sun_direction": (
            math.cos(math.radians(50.0)) * math.sin(1.0),
            math.cos(math.radians(50.0)) * math.cos(1.0),
            math.sin(math.radians(50.0)),
        ),
    },
}


def cycles_panorama(sky, width, samples):
    """Cycles' render of the sky alone, float32 (H, W, 3), bottom row first (as Dial's map)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    camera = bpy.data.cameras.new("Panorama")
    camera.type, camera.panorama_type = "PANO", "EQUIRECTANGULAR"
    obj = bpy.data.objects.new("Panorama", camera)
    scene.collection.objects.link(obj)
    scene.camera = obj
    obj.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)  # looking along +x, z up
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = width, width // 2, 100
    world = bpy.data.worlds.new("Sky")
    scene.world = world
    node = world.node_tree.nodes.new("ShaderNodeTexSky")
    node.sky_type = BLENDER_TYPE[sky["model"]]
    for key, value in sky.items():
        if key != "model":
            setattr(node, key, value)
    world.node_tree.links.new(node.outputs["Color"], world.node_tree.nodes["Background"].inputs["Color"])
    return cycles_reference.render_cycles(scene, samples, 7, 1)[::-1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--sun-samples", type=int, default=512)
    args = parser.parse_args()
    height = args.width // 2
    rows = (np.arange(height) + 0.5) / height
    weight = np.cos(np.pi * (rows - 0.5))[:, None, None]  # solid angle per pixel row
    horizon = height // 2
    for name, sky in CASES.items():
        has_disc = sky["model"] != "preetham" and sky.get("sun_disc", True)
        samples = args.sun_samples if has_disc else args.samples
        reference = cycles_panorama(sky, args.width, samples)
        start = time.monotonic()
        baked = dial_core.sky_texture(sky)[..., :3]
        seconds = time.monotonic() - start
        f = baked.shape[0] // height
        dial = baked.reshape(height, f, args.width, f, 3).mean(axis=(1, 3))
        mean_ratio = (dial * weight).sum(axis=(0, 1)) / (reference * weight).sum(axis=(0, 1))
        error = np.abs(dial / np.maximum(reference, 1e-6) - 1.0)
        above = np.percentile(error[horizon + 1 :], [50, 90, 99, 100])
        below = np.percentile(error[horizon - height * 7 // 180 : horizon], 90)
        print(
            f"{name}: bake {seconds:.2f} s, map {baked.shape[1]} wide; mean ratio "
            f"{' '.join(f'{r:.4f}' for r in mean_ratio)}; above the horizon median {above[0]:.4f} "
            f"p90 {above[1]:.4f} p99 {above[2]:.4f} max {above[3]:.4f}; 0-7 deg below p90 {below:.4f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
