"""The speed–accuracy trade of dial's settings: for each setting changed from the defaults, its
time per pass, its time to relMSE 3e-3 and 1e-3 (per pixel and on 4×4-pixel box means), and its
error floor, on a few sample scenes, against the benchmark's converged reference (bench/cache/):

    .venv/bin/python bench/settings_trade.py [--scenes cornell_box floor_contact cornell_spheres]
        [--size 128] [--seconds 16] [--floor-passes 256] [--out out/settings] [--quick]

Each variant is rendered as bench/bench renders `dial`: budgets doubling from one pass until a
render takes longer than --seconds or its error is below 1e-3, every render a fresh one. The
floor is the relMSE of the mean of two --floor-passes halves (seeds 21 and 22) less both
images' own noise and the reference's. Prints a markdown table and writes results.json.
"""

import argparse
import json
import pathlib
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import metrics  # noqa: E402
import references  # noqa: E402
import run  # noqa: E402
import scenes  # noqa: E402

# (label, the settings changed from dial's defaults). The core's defaults (rust/dial/src/
# integrator/ppgi/settings.rs): 16 VPL paths, clamp 0.1, compensation on, culling on,
# indirect caustics to depth 12.
VARIANTS = [
    ("defaults", {}),
    ("compensation off", {"bias_compensation": False}),
    ("indirect caustics off", {"indirect_caustic_depth": 0}),
    ("paper's defaults (both off)", {"bias_compensation": False, "indirect_caustic_depth": 0}),
    ("64 VPL paths", {"vpl_paths": 64}),
    ("clamp 0.05", {"clamp_distance": 0.05}),
    ("clamp 0.2", {"clamp_distance": 0.2}),
    ("culling off", {"culling": False}),
]
DEFAULT_SCENES = ["cornell_box", "floor_contact", "cornell_spheres"]


def scene_reference(config, blend):
    """The reference bench/bench measures this scene against (path's, or dial+compensation's
    where path's is too noisy), from the cache when the benchmark made it."""
    args = dict(target_noise=config.reference_noise, max_seconds=config.reference_seconds)
    reference, info = references.reference(blend, "path", config.size, config.reference_budget, log=run.log, **args)
    if info["noise_rel_mse"] > config.reference_limit:
        reference, info = run.dial_reference(config, blend, reference, info, {})
    return reference, info["noise_rel_mse"]


def convergence(config, reference, ref_noise, settings):
    points, budget = [], 1
    while True:
        render = scenes.render_dial("dial", budget, 1, config.size, **settings)
        points.append(
            {
                "budget": budget,
                "seconds": render.seconds,
                "seconds_per_pass": render.stats.get("seconds_per_pass"),
                "rel_mse": metrics.rel_mse(render.image, reference) - ref_noise,
                "rel_mse_boxes": metrics.rel_mse_boxes(render.image, reference, run.BOX) - ref_noise / run.BOX**2,
            }
        )
        if render.seconds > config.max_seconds or max(points[-1]["rel_mse"], points[-1]["rel_mse_boxes"]) < 1e-3:
            return points
        budget *= 2


def floor(config, reference, ref_noise, settings, passes):
    halves = [scenes.render_dial("dial", passes, seed, config.size, **settings) for seed in (21, 22)]
    mean = 0.5 * (halves[0].image + halves[1].image)
    own = metrics.reference_noise(halves[0].image, halves[1].image)
    own_boxes = metrics.reference_noise(*(metrics.box_average(h.image, run.BOX) for h in halves))
    return {
        "passes": 2 * passes,
        "floor": metrics.rel_mse(mean, reference) - own - ref_noise,
        "floor_boxes": metrics.rel_mse_boxes(mean, reference, run.BOX) - own_boxes - ref_noise / run.BOX**2,
        "own_noise": own,
    }


def times(points):
    out = {}
    for measure, field in run.MEASURES.items():
        series = [(p["seconds"], p[field]) for p in points]
        for target in run.TARGETS:
            out[run.target_key(measure, target)] = metrics.time_to_reach(series, target)
    return out


def bench_variant(config, reference, ref_noise, label, settings, floor_passes):
    points = convergence(config, reference, ref_noise, settings)
    result = {
        "variant": label,
        "settings": settings,
        "points": points,
        # The largest render's: the most passes over which export and BVH are spread.
        "seconds_per_pass": points[-1]["seconds_per_pass"],
        "times": times(points),
        "floor": floor(config, reference, ref_noise, settings, floor_passes),
    }
    run.log(
        f"  {label:30} {result['seconds_per_pass'] * 1e3:7.1f} ms/pass  to 3e-3 {fmt(result['times']['0.003'])}  "
        f"to 1e-3 {fmt(result['times']['0.001'])}  floor {result['floor']['floor']:.1e} "
        f"(boxes {result['floor']['floor_boxes']:.1e})"
    )
    return result


def fmt(seconds):
    return "never" if seconds is None else f"{seconds:.2f} s"


def table(results):
    lines = [
        "| scene | setting | time per pass (ms) | to 3e-3 (s) | to 1e-3 (s) | to 3e-3 on boxes (s) | to 1e-3 on boxes (s) | floor | floor on boxes |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for scene in results["scenes"]:
        for v in scene["variants"]:
            t = v["times"]
            cells = [fmt(t[k]).removesuffix(" s") for k in ("0.003", "0.001", "boxes 0.003", "boxes 0.001")]
            lines.append(
                f"| {scene['scene']} | {v['variant']} | {v['seconds_per_pass'] * 1e3:.1f} | "
                + " | ".join(cells)
                + f" | {v['floor']['floor']:.1e} | {v['floor']['floor_boxes']:.1e} |"
            )
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", nargs="*", default=DEFAULT_SCENES)
    parser.add_argument("--size", type=int, default=0, help="image side (default 128, quick 32)")
    parser.add_argument("--seconds", type=float, default=0.0, help="stop doubling after a render this long")
    parser.add_argument("--floor-passes", type=int, default=0, help="passes per floor half (default 256, quick 16)")
    parser.add_argument("--quick", action="store_true", help="small images and budgets (to check the script)")
    parser.add_argument("--out", default=str(HERE.parent / "out" / "settings"))
    args = parser.parse_args()
    config = run.Config(args.quick, args.size, args.seconds)
    floor_passes = args.floor_passes or (16 if args.quick else 256)
    started = time.perf_counter()
    results = {"machine": run.machine(), "command": " ".join(["bench/settings_trade.py", *sys.argv[1:]]), "scenes": []}
    for name in args.scenes:
        blend = scenes.REPO / "blend_scenes" / f"{name}.blend"
        run.log(f"{name}:")
        scenes.open_scene(blend, config.size)
        reference, ref_noise = scene_reference(config, blend)
        variants = [bench_variant(config, reference, ref_noise, label, s, floor_passes) for label, s in VARIANTS]
        results["scenes"].append(
            {"scene": name, "size": config.size, "reference_noise": ref_noise, "variants": variants}
        )
    results["seconds"] = time.perf_counter() - started
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float))
    print(table(results))
    print(f"done in {results['seconds']:.0f} s: {out / 'results.json'}")
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
