"""Cycles' blue-noise pattern against its per-pixel Sobol-Burley pattern, per pixel and on box means:

    .venv/bin/python bench/cycles_pattern.py [SCENE] [--samples 16,64,256] [--seeds 4] [--size 128]
                                             [--reference-samples 2048]

Cycles renders a background render with "Automatic", its pure blue-noise pattern (one sequence
over the image, each pixel a run of it); "Sobol-Burley" gives each pixel a sequence of its own,
as Dial's stratified passes do. Both are set through Cycles' debug enum, which needs the
developer preferences on. For each sample count: the median over seeds of relMSE (the
benchmark's, bench/metrics.py) per pixel and on 4 × 4-pixel box means, against two Sobol-Burley
renders of REFERENCE_SAMPLES averaged, and the median time of a render (export and BVH
included). SCENE: a .blend of blend_scenes/ (default roughness_spheres).
"""

import argparse
import time

import bpy
import numpy as np

import metrics
import scenes

PATTERNS = ("SOBOL_BURLEY", "BLUE_NOISE")


def render(samples, seed, size, pattern):
    bpy.context.scene.cycles.sampling_pattern = pattern
    out = scenes.render_cycles(samples, seed, size)
    if bpy.context.scene.cycles.sampling_pattern != pattern:
        raise RuntimeError(f"Cycles did not take sampling pattern {pattern}")
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default="roughness_spheres")
    parser.add_argument("--samples", default="16,64,256")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--reference-samples", type=int, default=2048)
    args = parser.parse_args()
    scenes.open_scene(scenes.REPO / "blend_scenes" / f"{args.scene}.blend", args.size)
    prefs = bpy.context.preferences
    prefs.experimental.use_cycles_debug = True
    prefs.view.show_developer_ui = True
    started = time.perf_counter()
    halves = [render(args.reference_samples, 100 + k, args.size, "SOBOL_BURLEY").image for k in range(2)]
    reference = np.mean([h.astype(np.float64) for h in halves], axis=0)
    print(
        f"{args.scene} at {args.size}²: reference 2 × {args.reference_samples} samples in {time.perf_counter() - started:.0f} s"
    )
    for samples in [int(s) for s in args.samples.split(",")]:
        for pattern in PATTERNS:
            pixel, boxes, seconds = [], [], []
            for seed in range(1, args.seeds + 1):
                out = render(samples, seed, args.size, pattern)
                pixel.append(metrics.rel_mse(out.image, reference))
                boxes.append(metrics.rel_mse_boxes(out.image, reference))
                seconds.append(out.seconds)
            print(
                f"  {samples:5d} samples {pattern:13s} relMSE {np.median(pixel):.2e}, on boxes {np.median(boxes):.2e},"
                f" {np.median(seconds):.2f} s",
                flush=True,
            )


if __name__ == "__main__":
    main()
