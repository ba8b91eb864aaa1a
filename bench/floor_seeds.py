"""dial's error at one pass count over many seeds, against the benchmark's cached `path`
reference: how far apart independent seeds are, and what the two-halves floor estimate of
`bench/run.py` (`error_floor`) would say for every pair of them.

    .venv/bin/python bench/floor_seeds.py caustic 512 1 21 22 23 24 25

Prints each seed's relMSE (less the reference's own), each pair's floor estimate (the pair's
mean's relMSE less its own noise and the reference's) and the relMSE of the mean of all seeds.
The scene's reference must be in bench/cache/ (a run of `bench/bench` at 128² makes it).
"""

import argparse
import itertools
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import metrics  # noqa: E402
import run  # noqa: E402
import scenes  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene")
    parser.add_argument("passes", type=int)
    parser.add_argument("seeds", type=int, nargs="+")
    parser.add_argument("--size", type=int, default=128)
    args = parser.parse_args()
    config = run.Config(quick=False, size=args.size, seconds=None)
    blend = scenes.REPO / "blend_scenes" / f"{args.scene}.blend"
    scenes.open_scene(blend, args.size)
    reference, info = run.path_reference(config, blend)
    ref_noise = info["noise_rel_mse"]
    print(f"reference: path, {info['budget']} passes, own relMSE {ref_noise:.2e}")
    images = {}
    for seed in args.seeds:
        r = scenes.render_dial("dial", args.passes, seed, args.size)
        images[seed] = r.image
        print(f"seed {seed}: {r.seconds:.1f} s, relMSE {metrics.rel_mse(r.image, reference) - ref_noise:.2e}")
    for a, b in itertools.combinations(args.seeds, 2):
        mean = 0.5 * (images[a] + images[b])
        own = metrics.reference_noise(images[a], images[b])
        print(f"seeds {a}, {b}: floor estimate {metrics.rel_mse(mean, reference) - own - ref_noise:.2e}")
    everything = np.mean(list(images.values()), axis=0)
    print(f"mean of all {len(images)} seeds: relMSE {metrics.rel_mse(everything, reference) - ref_noise:.2e}")


if __name__ == "__main__":
    main()
