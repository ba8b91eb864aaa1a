"""Dial's variance per sample against Cycles', at equal samples, with no reference needed:

    .venv/bin/python bench/sample_variance.py [SCENE,...] [--integrator path] [--samples 16] [--seeds 12]
        [--size 96] [--bounces 12] [--independent] [--world-off] [--emission-off MATERIAL] [--blend FILE]

For each scene of blend_scenes/ (default floor_contact): `--seeds` renders of each renderer at
`--samples` samples (passes), the variance over seeds of each pixel's luminance, and the
relative variance Σ var / Σ mean² per pixel and on 4 × 4-pixel box means (the relMSE a render of that many samples has in expectation,
its bias aside), Dial's and Cycles', their ratio, and the image means' ratio (a check that both
converge to the same image). Both renderers take the same bounces (Cycles the benchmark's fair
settings, bench/scenes.py). `--independent`: Dial's passes independent rather than stratified.
`--world-off` sets the world's Background strength to 0; `--emission-off` sets the Strength of
every node of that material to 0 (e.g. floor_contact's "Lamp"): with them, which light a
variance comes from. `--blend FILE` measures that file instead of the scenes of blend_scenes/
(e.g. one `bench/near_area_light.py` wrote).
"""

import argparse
from pathlib import Path

import bpy
import numpy as np

import scenes


def relative_variance(images, box=1):
    """The image mean, and Σ var / Σ mean² over pixels (box 1) or over box × box means."""
    luminance = np.array(images, dtype=np.float64).mean(axis=3)
    n, h, w = luminance.shape
    luminance = luminance[:, : h // box * box, : w // box * box]
    luminance = luminance.reshape(n, h // box, box, w // box, box).mean(axis=(2, 4))
    mean = luminance.mean(axis=0)
    return mean, luminance.var(axis=0, ddof=1).sum() / (mean**2).sum()


def expected_rel_mse(images, box=1):
    """The benchmark's relMSE (bench/metrics.py: per pixel and channel, var / (mean² + 0.01))
    that a render of that many samples has in expectation, its bias aside: dark pixels weigh
    far more here than in `relative_variance`."""
    x = np.array(images, dtype=np.float64)
    n, h, w, c = x.shape
    x = x[:, : h // box * box, : w // box * box]
    x = x.reshape(n, h // box, box, w // box, box, c).mean(axis=(2, 4))
    mean = x.mean(axis=0)
    return float(np.mean(x.var(axis=0, ddof=1) / (mean**2 + 0.01)))


def prepare(args):
    if args.world_off:
        background = bpy.context.scene.world.node_tree.nodes.get("Background")
        background.inputs["Strength"].default_value = 0.0
    if args.emission_off:
        for node in bpy.data.materials[args.emission_off].node_tree.nodes:
            if "Strength" in node.inputs:
                node.inputs["Strength"].default_value = 0.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="?", default="floor_contact")
    parser.add_argument("--integrator", default="path")
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--seeds", type=int, default=12)
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--bounces", type=int, default=scenes.BOUNCES)
    parser.add_argument("--independent", action="store_true")
    parser.add_argument("--world-off", action="store_true")
    parser.add_argument("--emission-off", metavar="MATERIAL")
    parser.add_argument("--blend", metavar="FILE")
    args = parser.parse_args()
    scenes.BOUNCES = args.bounces
    paths = (
        [Path(args.blend)]
        if args.blend
        else [scenes.REPO / "blend_scenes" / f"{n}.blend" for n in args.scenes.split(",")]
    )
    for path in paths:
        name = path.stem
        scenes.open_scene(path, args.size)
        prepare(args)
        seeds = range(1, args.seeds + 1)
        dial = [
            scenes.render(args.integrator, args.samples, s, args.size, stratified=not args.independent).image
            for s in seeds
        ]
        cycles = [scenes.render("cycles", args.samples, s, args.size).image for s in seeds]
        (dial_mean, dial_var), (cycles_mean, cycles_var) = relative_variance(dial), relative_variance(cycles)
        dial_boxes, cycles_boxes = relative_variance(dial, 4)[1], relative_variance(cycles, 4)[1]
        weighted = [expected_rel_mse(images, box) for box in (1, 4) for images in (dial, cycles)]
        print(
            f"{name} at {args.size}², {args.samples} samples, {args.seeds} seeds, {args.bounces} bounces:"
            f" {args.integrator} {dial_var:.3e}, Cycles {cycles_var:.3e}, ratio {dial_var / cycles_var:.2f};"
            f" on 4×4 boxes ratio {dial_boxes / cycles_boxes:.2f}; image means {dial_mean.mean() / cycles_mean.mean():.4f};"
            f" the benchmark's relMSE expected: {weighted[0]:.3e} vs {weighted[1]:.3e} (ratio {weighted[0] / weighted[1]:.2f}),"
            f" on boxes {weighted[2]:.3e} vs {weighted[3]:.3e} (ratio {weighted[2] / weighted[3]:.2f})",
            flush=True,
        )


if __name__ == "__main__":
    main()
