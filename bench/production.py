"""Production scale (issue 16, item 7): every sample scene, and the Cornell box with a
1.3-million-triangle sphere added, rendered at 1920×1080 with dial's defaults and with `path`
for a few passes. Prints a markdown table of export and build time, time per pass, rays per
second and the process's resident memory once the passes are done:

    .venv/bin/python bench/production.py [--width 1920] [--height 1080] [--passes 3] [NAME ...]

Run it with the machine otherwise idle; the figures go to docs/benchmarks.md with the command.
"""

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
import bpy  # noqa: E402

import helpers  # noqa: E402
from throughput import resident_mib  # noqa: E402

from dial import sync  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

MILLION = "cornell_box + 1.3M-triangle sphere"


def open_scene(name):
    if name != MILLION:
        return helpers.open_blend(name)
    scene = helpers.open_blend("cornell_box")
    # Blender counts the icosahedron as subdivision 1: 9 gives 20 × 4^8 = 1 310 720 triangles.
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=9, radius=0.35, location=(0.3, 0.3, 0.35))
    return scene


def measure(name, width, height, passes):
    open_scene(name)
    start = time.monotonic()
    data = sync.sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    export = time.monotonic() - start
    start = time.monotonic()
    scene = build_core_scene(data)
    build = time.monotonic() - start
    rows = []
    for integrator in ("dial", "path"):
        session = import_core().Session(scene, width, height, integrator=integrator, max_passes=passes, seed=1)
        session.start()
        session.wait()
        stats = session.stats()
        rows.append(
            f"| {name} | {data.geometry.triangle_count:,} | {integrator} | {export:.2f} | {build:.2f} | "
            f"{stats['seconds_per_pass']:.2f} | {stats['rays_per_second'] / 1e6:.2f} | {resident_mib():,.0f} |"
        )
        del session
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(helpers.SCENE_NAMES) + [MILLION])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--passes", type=int, default=3)
    args = parser.parse_args()
    helpers.ensure_registered()
    print(f"{args.width}×{args.height}, {args.passes} passes, seed 1, {os.cpu_count()} cores")
    print("| scene | triangles | integrator | export s | build s | s/pass | M rays/s | resident MiB |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.names:
        for row in measure(name, args.width, args.height, args.passes):
            print(row, flush=True)


if __name__ == "__main__":
    main()
