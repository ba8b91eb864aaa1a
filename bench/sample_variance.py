"""Dial's variance per sample against Cycles', at equal samples, with no reference needed:

    .venv/bin/python bench/sample_variance.py [SCENE,...] [--integrator path] [--samples 16] [--seeds 12]
        [--size 96] [--bounces 12] [--independent] [--world-off] [--emission-off MATERIAL]

For each scene of blend_scenes/ (default floor_contact): `--seeds` renders of each renderer at
`--samples` samples (passes), the variance over seeds of each pixel's luminance, and the
relative variance Σ var / Σ mean² per pixel and on 4 × 4-pixel box means (the relMSE a render of that many samples has in expectation,
its bias aside), Dial's and Cycles', their ratio, and the image means' ratio (a check that both
converge to the same image). Both renderers take the same bounces (Cycles the benchmark's fair
settings, bench/scenes.py). `--independent`: Dial's passes independent rather than stratified.
`--world-off` sets the world's Background strength to 0; `--emission-off` sets the Strength of
every node of that material to 0 (e.g. floor_contact's "Lamp"): with them, which light a
variance comes from.
"""

import argparse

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
    args = parser.parse_args()
    scenes.BOUNCES = args.bounces
    for name in args.scenes.split(","):
        scenes.open_scene(scenes.REPO / "blend_scenes" / f"{name}.blend", args.size)
        prepare(args)
        seeds = range(1, args.seeds + 1)
        dial = [
            scenes.render(args.integrator, args.samples, s, args.size, stratified=not args.independent).image
            for s in seeds
        ]
        cycles = [scenes.render("cycles", args.samples, s, args.size).image for s in seeds]
        (dial_mean, dial_var), (cycles_mean, cycles_var) = relative_variance(dial), relative_variance(cycles)
        dial_boxes, cycles_boxes = relative_variance(dial, 4)[1], relative_variance(cycles, 4)[1]
        print(
            f"{name} at {args.size}², {args.samples} samples, {args.seeds} seeds, {args.bounces} bounces:"
            f" {args.integrator} {dial_var:.3e}, Cycles {cycles_var:.3e}, ratio {dial_var / cycles_var:.2f};"
            f" on 4×4 boxes ratio {dial_boxes / cycles_boxes:.2f}; image means {dial_mean.mean() / cycles_mean.mean():.4f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
