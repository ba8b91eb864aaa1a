"""Interleaved VPL sets: dial's time per pass and its time to relMSE 3e-3 and 1e-3, per pixel and
on 4×4-pixel box means, for several `vpl_sets` (docs/benchmarks.md, "Interleaved VPL sets"):

    .venv/bin/python bench/vpl_sets.py [--scenes cornell_box lights_room cornell_spheres closed_room]
        [--sets 1,16,64] [--seconds 8] [--seeds 2] [--flip 8,32,128]

Against the benchmark's newest cached `path` reference of each scene at 128² (bench/cache/, made
by `bench/bench --doc`), less that reference's own noise (from its two halves, per pixel and on
boxes). Budgets double from one pass until a render takes longer than --seconds or both errors
are below 1e-3; each budget's error and time are means over seeds 1..--seeds, every render a
fresh one. Times are interpolated as bench/bench's (`metrics.time_to_reach`).

--flip P1,P2,...: instead, mean HDR-FLIP (`metrics.flip`) against the same references at those
pass counts, for seeds 1..3, per scene and number of sets.
"""

import argparse
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import metrics  # noqa: E402
import scenes  # noqa: E402

SIZE = 128


def cached_path_reference(scene):
    found = list((HERE / "cache").glob(f"{scene}-path-{SIZE}-*.npz"))
    if not found:
        sys.exit(f"no cached path reference for {scene} at {SIZE}²: run bench/bench first")
    data = np.load(max(found, key=lambda f: f.stat().st_mtime))
    return data["image"], data["half_difference"]


def own_noise(reference, half_difference):
    """The reference's own relMSE per pixel and on boxes (`metrics.reference_noise`)."""
    box_ref, box_diff = metrics.box_average(reference), metrics.box_average(half_difference)
    per_pixel = float(np.mean(half_difference**2 / (reference**2 + 0.01))) / 4.0
    boxes = float(np.mean(box_diff**2 / (box_ref**2 + 0.01))) / 4.0
    return per_pixel, boxes


def convergence(reference, noise, sets, seconds, seeds):
    pixels, boxes, budget = [], [], 1
    while True:
        renders = [scenes.render_dial("dial", budget, seed, SIZE, vpl_sets=sets) for seed in range(1, seeds + 1)]
        t = float(np.mean([r.seconds for r in renders]))
        pixels.append((t, float(np.mean([metrics.rel_mse(r.image, reference) for r in renders])) - noise[0]))
        boxes.append((t, float(np.mean([metrics.rel_mse_boxes(r.image, reference) for r in renders])) - noise[1]))
        if t > seconds or (pixels[-1][1] < 1e-3 and boxes[-1][1] < 1e-3):
            return pixels, boxes, budget
        budget *= 2


def flip_table(args):
    print("| scene | passes | " + " | ".join(f"FLIP, {k} sets (seeds 1-3)" for k in args.sets.split(",")) + " |")
    print("|---|---|" + "---|" * len(args.sets.split(",")))
    for scene in args.scenes:
        reference, _ = cached_path_reference(scene)
        scenes.open_scene(HERE.parent / "blend_scenes" / f"{scene}.blend", SIZE)
        for passes in [int(p) for p in args.flip.split(",")]:
            cells = []
            for sets in [int(s) for s in args.sets.split(",")]:
                flips = [
                    metrics.flip(scenes.render_dial("dial", passes, seed, SIZE, vpl_sets=sets).image, reference)
                    for seed in (1, 2, 3)
                ]
                cells.append(f"{np.mean(flips):.4f} ({', '.join(f'{f:.4f}' for f in flips)})")
            print(f"| {scene} | {passes} | " + " | ".join(cells) + " |", flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", nargs="+", default=["cornell_box", "lights_room", "cornell_spheres", "closed_room"])
    parser.add_argument("--sets", default="1,16,64")
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--flip", default="", help="pass counts for mean FLIP instead of the times")
    args = parser.parse_args()
    if args.flip:
        return flip_table(args)

    def reached(points, target):
        t = metrics.time_to_reach(points, target)
        return f"{t:.2f}" if t is not None else "never"

    print(
        "| scene | VPL sets | time per pass (ms) | to 3e-3 (s) | to 1e-3 (s) | to 3e-3 on boxes (s) | to 1e-3 on boxes (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for scene in args.scenes:
        reference, half_difference = cached_path_reference(scene)
        noise = own_noise(reference, half_difference)
        scenes.open_scene(HERE.parent / "blend_scenes" / f"{scene}.blend", SIZE)
        for sets in [int(s) for s in args.sets.split(",")]:
            pixels, boxes, budget = convergence(reference, noise, sets, args.seconds, args.seeds)
            per_pass = 1e3 * pixels[-1][0] / budget
            times = [reached(pixels, 3e-3), reached(pixels, 1e-3), reached(boxes, 3e-3), reached(boxes, 1e-3)]
            print(f"| {scene} | {sets} | {per_pass:.1f} | " + " | ".join(times) + " |", flush=True)


if __name__ == "__main__":
    main()
