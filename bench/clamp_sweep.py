"""dial's error against the path reference for clamp distances and pass counts (three seeds
each), and its error floor (two 512-pass halves) per clamp distance:

    .venv/bin/python bench/clamp_sweep.py [SCENE] [--clamps 0.02,0.05,0.1,0.2] [--passes 16,64] [--size 128] [--bias-compensation]

The figures behind the default clamp distance (docs/benchmarks.md). The reference is the
benchmark's cached one (bench/cache/).
"""

import argparse
import sys

import numpy as np

sys.path.insert(0, __import__("os").path.dirname(__file__))
import metrics  # noqa: E402
import references  # noqa: E402
import scenes  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default="cornell_box")
    parser.add_argument("--clamps", default="0.02,0.05,0.1,0.2")
    parser.add_argument("--passes", default="16,64")
    parser.add_argument("--floor-passes", type=int, default=512)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument(
        "--bias-compensation",
        action="store_true",
        help="render with bias compensation on (default off, as a user gets)",
    )
    args = parser.parse_args()
    settings = {"bias_compensation": True} if args.bias_compensation else {}
    blend = scenes.REPO / "blend_scenes" / f"{args.scene}.blend"
    scenes.open_scene(blend, args.size)
    ref, info = references.reference(blend, "path", args.size, 8192, target_noise=1e-4, max_seconds=300.0)
    noise = info["noise_rel_mse"]
    print(f"reference: path {info['budget']} passes, own relMSE {noise:.1e}")
    for clamp in (float(c) for c in args.clamps.split(",")):
        for passes in (int(p) for p in args.passes.split(",")):
            runs = [
                scenes.render_dial("dial", passes, seed, args.size, clamp_distance=clamp, **settings)
                for seed in (11, 12, 13)
            ]
            errors = [metrics.rel_mse(r.image, ref) - noise for r in runs]
            ratio = np.mean([r.image.mean() for r in runs]) / ref.mean()
            print(
                f"clamp {clamp}: {passes} passes in {np.mean([r.seconds for r in runs]):.2f} s, relMSE {np.mean(errors):.2e} "
                f"± {np.std(errors) / np.sqrt(len(errors)):.1e}, image mean / reference {ratio:.4f}",
                flush=True,
            )
        halves = [
            scenes.render_dial("dial", args.floor_passes, seed, args.size, clamp_distance=clamp, **settings)
            for seed in (21, 22)
        ]
        mean = 0.5 * (halves[0].image + halves[1].image)
        own = metrics.reference_noise(halves[0].image, halves[1].image)
        print(
            f"clamp {clamp}: floor after {2 * args.floor_passes} passes {metrics.rel_mse(mean, ref) - own - noise:.1e} (own noise {own:.1e})",
            flush=True,
        )


if __name__ == "__main__":
    main()
