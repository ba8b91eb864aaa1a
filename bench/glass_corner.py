"""lamp_in_glass: dial's light along the room's ceiling–back-wall edge against path's, per
setting, to tell the clamp's compensation from the caustic bins (docs/benchmarks.md, "The
compensation misses light that came through glass"):

    .venv/bin/python bench/glass_corner.py [--passes 512] [--seeds 1,2]

The reference is the benchmark's cached `path` reference at 128² (bench/cache/, made by
`bench/bench --doc`); Cycles' cached one is printed as a check on it. Ratios are means over the
8×8-pixel blocks of block row 3, columns 3–12 (the edge), over the reference's.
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
    "clamp 0.05": {"clamp_distance": 0.05},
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


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--passes", type=int, default=512)
    parser.add_argument("--seeds", default="1,2")
    args = parser.parse_args()
    reference, cycles = cached("path"), cached("cycles")
    print(f"Cycles over path at the edge: {edge_ratio(cycles, reference):.3f}")
    scene = build_core_scene(helpers.export_through_render(helpers.open_blend("lamp_in_glass")))
    core = import_core()
    for name, settings in VARIANTS.items():
        for seed in (int(s) for s in args.seeds.split(",")):
            session = core.Session(scene, SIZE, SIZE, integrator="dial", max_passes=args.passes, seed=seed, **settings)
            session.start()
            session.wait()
            image = session.image()[..., :3].astype(np.float64)
            print(
                f"{name}, seed {seed}: edge {edge_ratio(image, reference):.3f}, image mean {image.mean() / reference.mean():.4f}"
            )


if __name__ == "__main__":
    main()
