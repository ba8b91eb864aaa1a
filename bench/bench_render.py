"""Speed and memory of a render, per sample scene: seconds per pass, rays per second, and
the process's peak resident memory before and after many more passes (memory must stay
constant however long a render runs).

    .venv/bin/python bench/bench_render.py [--integrator path] [--size 256] [--passes 32]

Prints one Markdown table row per scene; bench/RESULTS.md keeps the figures with the command.
"""

import argparse
import pathlib
import resource
import sys
import time

import bpy

REPO = pathlib.Path(__file__).resolve().parent.parent
SCENES = ["cornell_box", "cornell_spheres", "caustic", "roughness_spheres", "depth_of_field", "lights_room", "prism"]


def peak_rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--integrator", default="path")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--passes", type=int, default=32)
    parser.add_argument("--scenes", nargs="*", default=SCENES)
    args = parser.parse_args()

    import dial

    if not dial.is_registered():
        dial.register()
    from dial.engine import session
    from dial.engine.settings import RenderSettings

    print(
        f"| scene | {args.size}² px | passes | s/pass | Mrays/s | peak RSS after {args.passes} / {4 * args.passes} passes (MiB) | time shares (the paper's Figure 11) | VPLs kept / stored per pass | photons traced / emitted |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.scenes:
        bpy.ops.wm.open_mainfile(filepath=str(REPO / "blend_scenes" / f"{name}.blend"))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        rows = []
        for passes in (args.passes, 4 * args.passes):
            settings = RenderSettings(integrator=args.integrator, passes=passes, seed=1)
            start = time.perf_counter()
            outcome = session.render_scene(depsgraph, settings, args.size, args.size)
            rows.append((outcome, time.perf_counter() - start, peak_rss_mib()))
        outcome, _, rss_short = rows[0]
        _, _, rss_long = rows[1]
        stats = rows[1][0].stats
        t = stats.get("techniques", {})
        seconds = {k: t.get(k, 0.0) for k in ("eye_paths", "vpl", "caustic", "bias_compensation")}
        total = sum(seconds.values()) or 1.0
        shares = " ".join(f"{k} {100 * v / total:.0f}%" for k, v in seconds.items() if v > 0) or "-"
        vpls = f"{stats.get('vpls_kept_per_pass', 0):.1f} / {stats.get('vpls_stored_per_pass', 0):.1f}"
        emitted = stats.get("photons_emitted", 0)
        photons = f"{stats.get('photons_traced', 0) / emitted:.3f}" if emitted else "-"
        print(
            f"| {name} | {args.size}² | {4 * args.passes} | {stats['seconds_per_pass']:.3f} | "
            f"{stats['rays_per_second'] / 1e6:.2f} | {rss_short:.0f} / {rss_long:.0f} | {shares} | {vpls} | {photons} |"
        )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
