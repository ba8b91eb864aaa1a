"""The speed–accuracy benchmark: Dial's default (`auto`), `dial`, `path` and Cycles over
doubling budgets against a converged reference, per scene, plus the throughput and memory
figures. Writes results.json and PNG plots into --out, and with --doc the tables of
docs/benchmarks.md (between its generated-section markers).

    bench/bench [--quick] [--size N] [--seconds T] [--out DIR] [--doc] [--resume] [--scenes NAME ...] [FILE.blend ...]

--quick: 32² images, short budgets, small references, every stage run once; for CI, to keep
the benchmark working (it asserts nothing about speed). The full run is for people.

Every render is a fresh render of the scene (export and BVH included), and the renderers take
turns at each budget so that drift of the machine hits all of them alike.

A full run takes hours on a 2-core machine. After each scene the results so far are kept in
partial.json beside results.json; --resume continues a run that was stopped, skipping the
scenes it finished, if the core's and the add-on's sources are still those it measured (the
same key the references' cache uses) and its command line is the same.
"""

import argparse
import json
import pathlib
import platform
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import metrics  # noqa: E402
import references  # noqa: E402
import scenes  # noqa: E402
import throughput  # noqa: E402

SCENES = [
    "cornell_box",
    "cornell_spheres",
    "caustic",
    "lamp_in_glass",
    "roughness_spheres",
    "depth_of_field",
    "lights_room",
    "prism",
    "floor_contact",
    "closed_room",
    "roughness_sweep",
]
# Scenes whose physics Cycles shares with Dial (Lambertian, perfect mirror, smooth glass,
# Blender lights): Cycles' converged image is a second reference for them.
CYCLES_SHARES = {
    "cornell_box",
    "cornell_spheres",
    "caustic",
    "lamp_in_glass",
    "lights_room",
    "floor_contact",
    "closed_room",
}
# auto: the default integrator (dial or path, chosen for the scene; its stats say which).
RENDERERS = ["auto", "dial", "path", "cycles"]
TARGETS = (3e-3, 1e-3)
# Errors measured per pixel and on 4×4-pixel box means (metrics.rel_mse_boxes), the issue's two.
MEASURES = {"pixels": "rel_mse", "boxes": "rel_mse_boxes"}
BOX = 4


class Config:
    def __init__(self, quick, size, seconds):
        self.quick = quick
        self.size = size or (32 if quick else 128)
        # A renderer stops doubling once one render takes longer than this, or its error is
        # below STOP_ERROR (then both targets are bracketed).
        self.max_seconds = seconds or (0.6 if quick else 16.0)
        self.stop_error = 1e-3
        self.reference_budget = 256 if quick else 8192
        # References grow (by reference_budget at a time) until their own relMSE is below
        # reference_noise or they took reference_seconds.
        self.reference_noise = 1e-2 if quick else 1e-4
        self.reference_seconds = 5.0 if quick else 300.0
        # Above this own relMSE (which is subtracted from every error), path's reference cannot
        # measure errors of 3e-3 (see dial_reference).
        self.reference_limit = 1e-2 if quick else 3e-3
        self.floor_passes = 32 if quick else 512  # per half, two halves
        self.memory_passes = 100 if quick else 1000
        self.memory_size = 32 if quick else 64
        self.bvh_triangles = 20_000 if quick else 1_000_000


def log(*args):
    print(*args, flush=True)


def measure(render, reference, ref_noise):
    return {
        "renderer": render.renderer,
        "budget": render.budget,
        "seconds": render.seconds,
        # Less the reference's own error, which adds to every measurement against it. On box
        # means that error is taken as 1/16 of the per-pixel one: exact for path's reference,
        # whose pixels are independent; an underestimate for a dial reference (VPL error is
        # correlated across pixels), which then makes dial's box errors look larger.
        "rel_mse": metrics.rel_mse(render.image, reference) - ref_noise,
        "rel_mse_boxes": metrics.rel_mse_boxes(render.image, reference, BOX) - ref_noise / BOX**2,
        "rmse": metrics.rmse(render.image, reference),
        "flip": metrics.flip(render.image, reference),
    }


def convergence(config, blend, name, reference, ref_noise):
    """Doubling budgets, renderers interleaved; returns the points and the images kept."""
    # Cycles runs on every scene: it is what a user would use instead. Where its physics
    # differs (glossy lobes, dispersion) its error against Dial's reference has a floor.
    renderers = RENDERERS
    active = set(renderers)
    points, images = [], {}
    budget = 1
    while active:
        for renderer in renderers:
            if renderer not in active:
                continue
            render = scenes.render(renderer, budget, 1, config.size)
            point = measure(render, reference, ref_noise)
            if renderer in ("auto", "dial"):
                point["stats"] = summarize_stats(render.stats)
            points.append(point)
            images[(renderer, budget)] = render.image
            log(
                f"  {renderer:6} {budget:6} {render.seconds:8.3f} s  relMSE {point['rel_mse']:.3e}  "
                f"on {BOX}×{BOX} boxes {point['rel_mse_boxes']:.3e}  FLIP {point['flip']:.4f}"
            )
            converged = max(point["rel_mse"], point["rel_mse_boxes"]) < config.stop_error
            if render.seconds > config.max_seconds or converged:
                active.discard(renderer)
        budget *= 2
    return points, images


def summarize_stats(stats):
    t = stats.get("techniques") or {}
    passes = max(stats.get("passes", 1), 1)
    return {
        "passes": passes,
        "seconds_per_pass": stats.get("seconds_per_pass"),
        "technique_seconds": {k: t.get(k, 0.0) / passes for k in ("eye_paths", "vpl", "caustic", "bias_compensation")},
        "gather_seconds": stats.get("gather_seconds", 0.0) / passes,
        "vpls_stored_per_pass": stats.get("vpls_stored_per_pass"),
        "vpls_kept_per_pass": stats.get("vpls_kept_per_pass"),
        "photons_emitted_per_pass": stats.get("photons_emitted", 0) / passes,
        "photons_traced_per_pass": stats.get("photons_traced", 0) / passes,
        "photons_stored_per_pass": stats.get("photons_stored", 0) / passes,
        "rays_per_second_by_kind": {k: rate for k, (_, rate) in throughput.rays_by_kind(stats).items()},
        "rays_per_second": stats.get("rays_per_second"),
        "auto_reason": stats.get("auto_reason"),
    }


def error_floor(config, reference, ref_noise):
    """dial's error at convergence, compensation off and on: the relMSE of the mean of two
    independent halves against the reference, less both images' own noise."""
    out = {}
    for compensation in (False, True):
        halves = [
            scenes.render_dial("dial", config.floor_passes, seed, config.size, bias_compensation=compensation)
            for seed in (21, 22)
        ]
        mean = 0.5 * (halves[0].image + halves[1].image)
        own = metrics.reference_noise(halves[0].image, halves[1].image)
        total = metrics.rel_mse(mean, reference)
        boxes = [metrics.box_average(h.image, BOX) for h in halves]
        own_boxes = metrics.reference_noise(*boxes)
        total_boxes = metrics.rel_mse_boxes(mean, reference, BOX)
        out["on" if compensation else "off"] = {
            "passes": 2 * config.floor_passes,
            "seconds": sum(h.seconds for h in halves),
            "rel_mse": total,
            "own_noise": own,
            "floor": total - own - ref_noise,
            "floor_boxes": total_boxes - own_boxes - ref_noise / BOX**2,
        }
        log(
            f"  floor, compensation {'on ' if compensation else 'off'}: {out['on' if compensation else 'off']['floor']:.2e} (own noise {own:.1e})"
        )
    return out


def target_key(measure, target):
    """The key of a time to `target` in results.json: "0.003" per pixel, "boxes 0.003"."""
    return f"{target:g}" if measure == "pixels" else f"{measure} {target:g}"


def times_to_targets(points):
    out = {}
    for renderer in RENDERERS:
        if not any(p["renderer"] == renderer for p in points):
            continue
        out[renderer] = {}
        for measure, field in MEASURES.items():
            series = [(p["seconds"], p[field]) for p in points if p["renderer"] == renderer]
            for target in TARGETS:
                reached = metrics.time_to_reach(series, target)
                out[renderer][target_key(measure, target)] = {
                    "seconds": reached,
                    "extrapolated": None if reached is not None else metrics.extrapolated_time(series, target),
                }
    return out


def dial_reference(config, blend, path_reference, path_info, result):
    """For a scene `path` cannot converge in the reference's time (caustics from small
    lights): dial with bias compensation converged, checked against path's reference on
    block means (where path's noise averages out) and used as the reference instead."""
    args = dict(target_noise=config.reference_noise, max_seconds=config.reference_seconds)
    image, info = references.reference(
        blend, "dial_compensated", config.size, config.reference_budget // 8, log=log, **args
    )
    z = references.block_z(
        image,
        references.half_difference(blend, "dial_compensated", config.size, config.reference_budget // 8, **args),
        path_reference,
        references.half_difference(
            blend,
            "path",
            config.size,
            config.reference_budget,
            target_noise=config.reference_noise,
            max_seconds=config.reference_seconds,
        ),
    )
    info["path_reference"] = path_info
    info["block_z_max"] = float(np.abs(z).max())
    info["block_z_mean"] = float(z.mean())
    info["mean_ratio_to_path"] = float(image.mean() / max(path_reference.mean(), 1e-12))
    log(
        f"  path's reference is too noisy ({path_info['noise_rel_mse']:.1e}): reference dial+compensation, {info['budget']} passes, "
        f"own relMSE {info['noise_rel_mse']:.1e}; 8×8 block z against path max {info['block_z_max']:.1f}, mean {info['block_z_mean']:+.2f}, "
        f"mean ratio {info['mean_ratio_to_path']:.4f}"
    )
    result["reference"] = info
    return image, info


def path_reference(config, blend, log=log):
    """(image, info): `path`'s converged reference of the open scene `blend` as the benchmark
    makes and caches it (bench/cache/), so other scripts measure against the same image."""
    return references.reference(
        blend,
        "path",
        config.size,
        config.reference_budget,
        log=log,
        target_noise=config.reference_noise,
        max_seconds=config.reference_seconds,
    )


def bench_scene(config, blend, out_dir):
    name = blend.stem
    log(f"{name}:")
    scenes.ensure_dial()
    scenes.open_scene(blend, config.size)
    reference, ref_info = path_reference(config, blend)
    result = {"scene": name, "size": config.size, "reference": ref_info}
    log(f"  reference: path, {ref_info['budget']} passes, own relMSE {ref_info['noise_rel_mse']:.1e}")
    if name in CYCLES_SHARES:
        cycles_ref, cycles_info = references.reference(
            blend,
            "cycles",
            config.size,
            config.reference_budget // 2,
            log=log,
            target_noise=config.reference_noise,
            max_seconds=config.reference_seconds / 2,
        )
        difference = metrics.rel_mse(cycles_ref, reference) - ref_info["noise_rel_mse"] - cycles_info["noise_rel_mse"]
        result["cycles_reference"] = dict(
            cycles_info,
            rel_mse_to_path_reference=difference,
            mean_ratio=float(cycles_ref.mean() / max(reference.mean(), 1e-12)),
        )
        log(
            f"  Cycles reference {cycles_info['budget']} samples: relMSE to the path reference {difference:.1e} beyond both noises, mean ratio {result['cycles_reference']['mean_ratio']:.4f}"
        )
    if ref_info["noise_rel_mse"] > config.reference_limit:
        reference, ref_info = dial_reference(config, blend, reference, ref_info, result)

    points, images = convergence(config, blend, name, reference, ref_info["noise_rel_mse"])
    result["points"] = points
    result["times"] = times_to_targets(points)
    result["floor"] = error_floor(config, reference, ref_info["noise_rel_mse"])
    result["visibility"] = throughput.visibility(config.size)
    import report

    report.convergence_plot(result, out_dir / f"convergence_{name}.png")
    report.equal_time_crops(result, images, reference, out_dir / f"equal_time_{name}.png")
    return result


def machine():
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=HERE, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        commit, dirty = "unknown", ""
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import bpy
    import os

    return {
        "commit": commit + ("+changes" if dirty else ""),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "blender": bpy.app.version_string,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }


def merged(old, new):
    """`old` results with the scenes (and memory, BVH figures) of `new` put in their place."""
    names = {r["scene"] for r in new["scenes"]}
    out = dict(new)
    out["scenes"] = [
        next(n for n in new["scenes"] if n["scene"] == r["scene"]) if r["scene"] in names else r for r in old["scenes"]
    ]
    out["scenes"] += [r for r in new["scenes"] if r["scene"] not in {o["scene"] for o in old["scenes"]}]
    out["command"] = f"{old['command']}; then {new['command']}"
    # The runs may come from different machines (this project's VM has changed between
    # sessions): the header names both.
    cpu = (
        new["machine"]["cpu"]
        if old["machine"]["cpu"] == new["machine"]["cpu"]
        else f"{old['machine']['cpu']} (then {new['machine']['cpu']})"
    )
    out["machine"] = dict(
        new["machine"], commit=f"{old['machine']['commit']} (then {new['machine']['commit']})", cpu=cpu
    )
    out["seconds"] = old["seconds"] + new["seconds"]
    return out


def resumed(partial, fresh):
    """The stopped run's results and seconds, if it measured these sources with this command."""
    if not partial.exists():
        log(f"--resume: no {partial}; starting afresh")
        return fresh, 0.0
    old = json.loads(partial.read_text())
    if old.get("sources") != fresh["sources"] or old.get("command") != fresh["command"]:
        sys.exit(
            f"--resume: {partial} measured sources {old.get('sources')} with `{old.get('command')}`; "
            f"these are {fresh['sources']} with `{fresh['command']}`. Run without --resume."
        )
    log(f"--resume: {len(old['scenes'])} scenes measured before ({', '.join(r['scene'] for r in old['scenes'])})")
    return old, old.get("seconds", 0.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="*", help="more .blend files to benchmark")
    parser.add_argument("--quick", action="store_true", help="small images and budgets (CI)")
    parser.add_argument("--size", type=int, default=0, help="image side in pixels (default 128, quick 32)")
    parser.add_argument(
        "--seconds", type=float, default=0.0, help="stop doubling a renderer's budget after a render this long"
    )
    parser.add_argument(
        "--scenes", nargs="*", default=None, help=f"sample scenes (default: all of {', '.join(SCENES)})"
    )
    parser.add_argument(
        "--out", default=str(HERE.parent / "out" / "bench"), help="directory for results.json and plots"
    )
    parser.add_argument(
        "--doc",
        action="store_true",
        help="also rewrite the generated part of docs/benchmarks.md (plots into docs/benchmarks/)",
    )
    parser.add_argument(
        "--merge", action="store_true", help="with --doc: replace only this run's scenes in the existing results.json"
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the run partial.json in the output directory holds"
    )
    args = parser.parse_args(argv)
    config = Config(args.quick, args.size, args.seconds)
    out_dir = pathlib.Path(args.out)
    if args.doc:
        out_dir = HERE.parent / "docs" / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)

    blends = [scenes.REPO / "blend_scenes" / f"{n}.blend" for n in (args.scenes if args.scenes is not None else SCENES)]
    blends += [pathlib.Path(f).resolve() for f in args.files]
    missing = [str(b) for b in blends if not b.exists()]
    if missing:
        parser.error("no such .blend: " + ", ".join(missing))

    started = time.perf_counter()
    arguments = [a for a in (argv if argv is not None else sys.argv[1:]) if a != "--resume"]
    results = {
        "machine": machine(),
        "command": " ".join(["bench/bench"] + arguments),
        "config": vars(config),
        "sources": references.dial_sources_digest(),
        "scenes": [],
    }
    partial = out_dir / "partial.json"
    earlier = 0.0
    if args.resume:
        results, earlier = resumed(partial, results)
    done = {r["scene"] for r in results["scenes"]}
    for blend in blends:
        if blend.stem in done:
            log(f"{blend.stem}: measured before this resume")
            continue
        results["scenes"].append(bench_scene(config, blend, out_dir))
        partial.write_text(json.dumps(dict(results, seconds=earlier + time.perf_counter() - started), indent=1))
    scenes.ensure_dial()
    scenes.open_scene(scenes.REPO / "blend_scenes" / "cornell_box.blend", config.memory_size)
    checkpoints = sorted({1, 10, 20, 50, 100, 200, 500, config.memory_passes} & set(range(1, config.memory_passes + 1)))
    results["memory"] = {
        "scene": "cornell_box",
        "size": config.memory_size,
        "samples": throughput.memory_against_passes(config.memory_size, config.memory_passes, checkpoints=checkpoints),
    }
    log(f"memory (resident MiB at passes): {results['memory']['samples']}")
    results["bvh"] = throughput.million_triangle_bvh(config.bvh_triangles)
    log(f"BVH: {results['bvh']}")
    results["seconds"] = earlier + time.perf_counter() - started
    import report

    report.memory_plot(results["memory"], out_dir / "memory.png")
    previous = out_dir / "results.json"
    if args.merge and previous.exists():
        results = merged(json.loads(previous.read_text()), results)
    (out_dir / "results.json").write_text(json.dumps(results, indent=1))
    if args.doc:
        report.write_doc(results, HERE.parent / "docs" / "benchmarks.md")
    partial.unlink(missing_ok=True)
    log(f"benchmark done in {results['seconds']:.0f} s: {out_dir / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
