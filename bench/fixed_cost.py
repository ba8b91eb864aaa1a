"""A render's fixed cost: the time of a 1-pass render, and where it goes, against Cycles' 1 sample:

    .venv/bin/python bench/fixed_cost.py [SCENE ...] [--size 128] [--repeats 5] [--passes 16]

For each scene of blend_scenes/ (default floor_contact roughness_spheres): the median over
REPEATS fresh renders (bench/scenes.py: export and BVH included, as a user waits) of `auto` and
`path` at 1 pass and at PASSES, and of Cycles at 1 and PASSES samples; then a `path` render of 1
pass split into the add-on's sync of the depsgraph, the core's scene build (BVH included) and
the session (medians of REPEATS, timed around the add-on's own functions); and the cost of
`auto`'s pilot: the median of 3 × REPEATS one-pass core sessions of the built scene with `auto`,
less that of the integrator it chose (alternating).
"""

import argparse
import time

import bpy
import numpy as np

import scenes


def median_seconds(renderer, budget, size, repeats):
    return float(np.median([scenes.render(renderer, budget, 1, size).seconds for _ in range(repeats)]))


def split_path_render(size, repeats):
    """Medians of (sync, scene build, session) seconds of a 1-pass `path` render."""
    from dial import sync
    from dial.engine import session
    from dial.engine.settings import RenderFrame, RenderSettings

    settings = RenderSettings(integrator="path", passes=1, seed=1, max_bounces=scenes.BOUNCES)
    frame = RenderFrame(size, size, 0, 0, size, size)
    parts = []
    for _ in range(repeats):
        depsgraph = bpy.context.evaluated_depsgraph_get()
        t0 = time.perf_counter()
        data = sync.sync_depsgraph(depsgraph)
        t1 = time.perf_counter()
        core_scene = session.build_core_scene(data, settings.specular_threshold)
        t2 = time.perf_counter()
        session.render_view(core_scene, frame, settings, False)
        parts.append((t1 - t0, t2 - t1, time.perf_counter() - t2))
    return np.median(np.array(parts), axis=0)


def pilot_cost(size, repeats):
    """(auto's median seconds, the chosen integrator's, its name and auto's reason) of one-pass
    core sessions of the open scene."""
    from dial import sync
    from dial.engine.core import import_core
    from dial.engine.session import build_core_scene

    core = import_core()
    core_scene = build_core_scene(sync.sync_depsgraph(bpy.context.evaluated_depsgraph_get()))

    def run(integrator):
        start = time.perf_counter()
        session = core.Session(core_scene, size, size, integrator=integrator, max_passes=1, seed=1)
        session.start()
        session.wait()
        return time.perf_counter() - start, session.stats()

    stats = run("auto")[1]
    chosen = stats["auto_integrator"]
    times = {"auto": [], chosen: []}
    for _ in range(3 * repeats):
        for integrator in times:
            times[integrator].append(run(integrator)[0])
    return float(np.median(times["auto"])), float(np.median(times[chosen])), chosen, stats["auto_reason"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["floor_contact", "roughness_spheres"])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--passes", type=int, default=16)
    args = parser.parse_args()
    for name in args.scenes:
        scenes.open_scene(scenes.REPO / "blend_scenes" / f"{name}.blend", args.size)
        scenes.render("path", 1, 1, args.size)  # the first render loads what later ones reuse
        row = [
            f"{renderer} {budget}: {median_seconds(renderer, budget, args.size, args.repeats):.3f} s"
            for budget in (1, args.passes)
            for renderer in ("auto", "path", "cycles")
        ]
        sync_s, build_s, session_s = split_path_render(args.size, args.repeats)
        print(f"{name} at {args.size}², medians of {args.repeats}: " + ", ".join(row), flush=True)
        print(
            f"  path 1 pass: sync {sync_s * 1e3:.1f} ms, scene build {build_s * 1e3:.1f} ms, session {session_s * 1e3:.1f} ms"
        )
        auto_s, chosen_s, chosen, reason = pilot_cost(args.size, args.repeats)
        print(
            f"  one-pass sessions: auto {auto_s * 1e3:.1f} ms, {chosen} {chosen_s * 1e3:.1f} ms:"
            f" the pilot {(auto_s - chosen_s) * 1e3:.1f} ms ({reason})"
        )


if __name__ == "__main__":
    main()
