"""Cycles' two estimators of a rough glass sphere beside an emissive square, and Dial's `path`:
Cycles with light sampling (its default), Cycles by BSDF sampling only (Emission Sampling and
World Sampling None, tests/sphere_scenes.py), and Dial. Prints the image means per roughness.

    .venv/bin/python bench/rough_glass_estimators.py [--roughness 0.3,0.5,0.8,1.0] [--size 48] [--samples 512]

Cycles' light sampling evaluates rough refraction for direction pairs no microfacet joins
(bsdf_microfacet_eval checks no refraction configuration), so its two estimators disagree for
rough glass; Dial's agrees with the BSDF-only one (docs/benchmarks.md).
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import cycles_reference  # noqa: E402
import helpers  # noqa: E402
import sphere_scenes  # noqa: E402

SEEDS = (1, 2)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--roughness", default="0.3,0.5,0.8,1.0")
    parser.add_argument("--size", type=int, default=48)
    parser.add_argument("--samples", type=int, default=512)
    args = parser.parse_args()
    print(f"{args.size}², {args.samples} samples / passes, seeds {SEEDS}; image means")
    print("| roughness | Cycles, light sampling + MIS | Cycles, BSDF sampling only | Dial `path` |")
    print("|---|---|---|---|")
    for roughness in (float(r) for r in args.roughness.split(",")):
        scene = sphere_scenes.build("glass", roughness, args.size, lamp="mesh")
        dial = np.mean(
            [helpers.render_dial(scene, args.size, args.size, args.samples, s, "path", 12).mean() for s in SEEDS]
        )
        light_sampling = np.mean([cycles_reference.render_cycles(scene, args.samples, s, 12).mean() for s in SEEDS])
        sphere_scenes.cycles_bsdf_sampling_only(scene)
        bsdf_only = np.mean([cycles_reference.render_cycles(scene, args.samples, s, 12).mean() for s in SEEDS])
        print(f"| {roughness:g} | {light_sampling:.4f} | {bsdf_only:.4f} | {dial:.4f} |", flush=True)


if __name__ == "__main__":
    main()
