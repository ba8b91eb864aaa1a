"""lamp_in_glass: dial's light along the room's ceiling–back-wall edge against path's, per
setting, to tell the clamp's compensation from the caustic bins (docs/benchmarks.md, "The
compensation and light that came through glass"):

    .venv/bin/python bench/glass_corner.py [--passes 128] [--seeds 8]

The reference is the benchmark's cached `path` reference at 128² (bench/cache/, made by
`bench/bench --doc`); Cycles' cached one is printed as a check on it. Ratios are means over the
8×8-pixel blocks of block row 3, columns 3–12 (the edge), over the reference's, per seed and
as a mean over seeds 1..N with its standard error from their spread: one seed's VPLs light the
whole edge together, so its blocks are not independent samples, and two seeds can both sit
1-2 % to one side.
"""

import argparse
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE))

import helpers  # noqa: E402
import metrics  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

SIZE = 128
VARIANTS = {
    "defaults": {},
    "clamp 0.01": {"clamp_distance": 0.01},
    "caustic_radius_alpha 0.5": {"caustic_radius_alpha": 0.5},
}


def cached(renderer):
    found = list((HERE / "cache").glob(f"lamp_in_glass-{renderer}-{SIZE}-*.npz"))
    if not found:
        sys.exit(f"no cached {renderer} reference for lamp_in_glass at {SIZE}²: run bench/bench first")
    newest = max(found, key=lambda f: f.stat().st_mtime)
    return np.load(newest)["image"][..., :3].astype(np.float64)


def edge_ratio(image, reference):
    def blocks(x):
        return metrics.box_average(x, 8).mean(axis=2)

    return (blocks(image) / blocks(reference))[3, 3:13].mean()


def mean_and_error(values):
    values = np.asarray(values)
    return values.mean(), values.std(ddof=1) / np.sqrt(len(values))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--passes", type=int, default=128)
    parser.add_argument("--seeds", type=int, default=8, help="seeds 1..N (at least 2)")
    args = parser.parse_args()
    if args.seeds < 2:
        sys.exit("--seeds must be at least 2: the error comes from the spread of the seeds")
    reference, cycles = cached("path"), cached("cycles")
    print(f"Cycles over path at the edge: {edge_ratio(cycles, reference):.3f}")
    scene = build_core_scene(helpers.export_through_render(helpers.open_blend("lamp_in_glass")))
    core = import_core()
    for name, settings in VARIANTS.items():
        edges, means = [], []
        for seed in range(1, args.seeds + 1):
            session = core.Session(scene, SIZE, SIZE, integrator="dial", max_passes=args.passes, seed=seed, **settings)
            session.start()
            session.wait()
            image = session.image()[..., :3].astype(np.float64)
            edges.append(edge_ratio(image, reference))
            means.append(image.mean() / reference.mean())
            print(f"{name}, seed {seed}: edge {edges[-1]:.3f}, image mean {means[-1]:.4f}")
        (edge, edge_se), (mean, mean_se) = mean_and_error(edges), mean_and_error(means)
        print(f"{name}, {args.seeds} seeds: edge {edge:.3f} ± {edge_se:.3f}, image mean {mean:.4f} ± {mean_se:.4f}")


if __name__ == "__main__":
    main()
