"""Dial's `path` against Cycles on rough reflections: a sphere of Principled BSDF (metal: white
0.9, metallic; plastic: blue base colour, specular 0.5; glass: white, Transmission Weight 1) at
each roughness, filling the view, under a uniform world and beside a lamp (tests/sphere_scenes.py);
prints the image means' ratio per roughness, with its standard error from the seeds' spread.

    .venv/bin/python bench/roughness_sweep.py [--roughness 0.1,0.2,0.3,0.5,0.8] [--size 64] [--passes 256]
        [--kinds metal,plastic,glass] [--seeds 2] [--lamp area|mesh] [--cycles-bsdf-only]

Dial maps a Blender roughness to a GGX lobe of the same width, alpha = roughness^2 (add-on:
sync/material.py kappa_from_roughness), with Cycles' albedo-scaling energy compensation; a ratio
away from 1 by more than its standard error is the model, not noise. ``--lamp mesh
--cycles-bsdf-only`` lights the sphere with an emissive square that Cycles reaches by BSDF
sampling alone: for rough glass, Cycles' light sampling evaluates refractions no microfacet makes
and is brighter than its own BSDF sampling (docs/benchmarks.md), so that is the comparison.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

import cycles_reference  # noqa: E402
import helpers  # noqa: E402
from sphere_scenes import build, cycles_bsdf_sampling_only  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--roughness", default="0.1,0.2,0.3,0.5,0.8")
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--passes", type=int, default=256)
    parser.add_argument("--kinds", default="metal,plastic,glass")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--lamp", choices=("area", "mesh"), default="area")
    parser.add_argument("--cycles-bsdf-only", action="store_true")
    args = parser.parse_args()
    core = import_core()
    print(f"{args.size}², {args.passes} passes / samples, {args.seeds} seeds each; image mean path / Cycles")
    for kind in args.kinds.split(","):
        for roughness in (float(r) for r in args.roughness.split(",")):
            scene = build(kind, roughness, args.size, args.lamp)
            core_scene = build_core_scene(helpers.export_through_render(scene))
            scene.render.resolution_x = scene.render.resolution_y = args.size
            seeds = range(1, args.seeds + 1)
            dial_means = []
            for seed in seeds:
                session = core.Session(
                    core_scene, args.size, args.size, integrator="path", max_passes=args.passes, seed=seed
                )
                session.start()
                session.wait()
                dial_means.append(session.image()[..., :3].mean())
            if args.cycles_bsdf_only:
                cycles_bsdf_sampling_only(scene)
            cycles_means = [cycles_reference.render_cycles(scene, args.passes, seed, 12).mean() for seed in seeds]
            ratio = np.mean(dial_means) / np.mean(cycles_means)
            error = ratio * np.sqrt(relative_variance_of_mean(dial_means) + relative_variance_of_mean(cycles_means))
            print(f"{kind:8s} roughness {roughness:.2f}: {ratio:.3f} ± {error:.3f}", flush=True)


def relative_variance_of_mean(means):
    """The squared standard error of the mean of independent seeds' image means, relative."""
    return np.var(means, ddof=1) / len(means) / np.mean(means) ** 2


if __name__ == "__main__":
    main()
