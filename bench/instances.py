"""Export and build of a geometry-nodes scatter (issue 16, item 5): COUNT instances of one
mesh of about 1 000 triangles (an icosphere, Blender's subdivision 4: 1 280) on a plane, lit by
a sun. Times the add-on's export (sync_depsgraph) and the core's build (BVH, emitters), and
Cycles' own sync and BVH build of the same scene (a 1-sample 16 × 16 render, whose time is
almost all of that), and the process's resident memory after each:

    .venv/bin/python bench/instances.py [--count 100000] [--skip-cycles] [--skip-dial] [--flatten]
                                        [--passes N]

The add-on exports the sphere once with the instances' matrices, and the core keeps them as
instances (a two-level BVH); the bytes per instance printed are the core's (transform, indices
and the top-level BVH). `--flatten` exports every instance as world-space triangles instead, as
the add-on did before: 100 000 of these spheres are then 1.28e8 triangles, more than this
machine's memory holds. The export reads the scatter in bulk (sync/instances.py:
`Object.evaluated_geometry().instances_pointcloud()`'s "instance_transform" attribute, 4 x 4
column-major, by one foreach_get, also timed alone here); it is timed again reading every
instance through the loop over `depsgraph.object_instances`, as it does for other instancing.
"""

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
sys.path.insert(0, os.path.join(HERE, "..", "blend_scenes"))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import corpus_scenes  # noqa: E402
import cycles_reference  # noqa: E402
import helpers  # noqa: E402
from throughput import resident_mib  # noqa: E402

from dial import sync  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

dial_core = import_core()


def scatter_scene(count):
    scene = helpers.factory_empty_scene()
    bpy.ops.mesh.primitive_plane_add(size=100.0)
    ground = bpy.context.active_object

    def icosphere(nodes):
        sphere = nodes.new("GeometryNodeMeshIcoSphere")
        sphere.inputs["Radius"].default_value = 0.2
        sphere.inputs["Subdivisions"].default_value = 4
        return sphere.outputs["Mesh"]

    tree = corpus_scenes.scatter_tree(count / 100.0**2, icosphere)
    ground.modifiers.new("Scatter", "NODES").node_group = tree
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    helpers.add_camera((0.0, -60.0, 30.0), lens=35.0).rotation_euler = (1.1, 0.0, 0.0)
    return scene


# Instances past which the flattened scene is not rendered: 10 000 spheres flattened held 2.7 GiB
# after their build, and the export of 100 000 was killed by the kernel at 24 GiB.
FLATTENED_LIMIT = 20_000


def render_passes(depsgraph, instancing, passes):
    """Seconds and rays per second of ``passes`` passes of dial's defaults at 256 x 256."""
    core = build_core_scene(sync.sync_depsgraph(depsgraph, instancing=instancing))
    session = dial_core.Session(core, 256, 256, max_passes=passes)
    session.start()
    session.wait(3600)
    stats = session.stats()
    return stats["elapsed"], stats["rays_per_second"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100_000)
    parser.add_argument("--skip-cycles", action="store_true")
    parser.add_argument("--skip-dial", action="store_true")
    parser.add_argument("--flatten", action="store_true", help="export every instance as world-space triangles")
    parser.add_argument(
        "--passes", type=int, default=0, help="also render this many dial passes at 256 x 256, instanced and flattened"
    )
    args = parser.parse_args()
    helpers.ensure_registered()
    scene = scatter_scene(args.count)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    start = time.perf_counter()
    instances = sum(1 for inst in depsgraph.object_instances if inst.is_instance)
    loop = time.perf_counter() - start
    start = time.perf_counter()
    geometry = bpy.data.objects["Plane"].evaluated_get(depsgraph).evaluated_geometry()  # owns the cloud
    cloud = geometry.instances_pointcloud()
    transforms = np.empty(len(cloud.points) * 16, dtype=np.float32)
    cloud.attributes["instance_transform"].data.foreach_get("value", transforms)
    bulk = time.perf_counter() - start
    print(f"{instances} instances: depsgraph.object_instances loop {loop:.2f} s, bulk transform read {bulk:.3f} s")
    if not args.skip_dial:
        start = time.perf_counter()
        data = sync.sync_depsgraph(depsgraph, instancing=not args.flatten)
        export = time.perf_counter() - start
        after_export = resident_mib()
        start = time.perf_counter()
        core = build_core_scene(data)
        build = time.perf_counter() - start
        stats = dial_core.bvh_stats(core)
        per_instance = stats["instance_bytes"] / max(stats["instances"], 1)
        print(
            f"Dial ({data.instance_reader}): {data.geometry.triangle_count} world-space triangles and {data.geometry.instance_count} "
            f"instances of {len(data.geometry.instanced_meshes)} meshes ({stats['triangles']} triangles placed): "
            f"export {export:.2f} s, build {build:.2f} s (two-level BVH {stats['instanced_build_seconds']:.2f} s), "
            f"resident {after_export:.0f} MiB after export, {resident_mib():.0f} MiB after build; "
            f"instanced meshes {stats['instanced_mesh_bytes'] / 2**20:.2f} MiB, instances {per_instance:.1f} bytes each"
        )
        del core, data
        start = time.perf_counter()
        looped = sync.sync_depsgraph(depsgraph, instancing=not args.flatten, bulk_instances=False)
        print(
            f"Dial export by the object_instances loop instead of the bulk read: "
            f"{time.perf_counter() - start:.2f} s ({looped.geometry.instance_count} instances)"
        )
        del looped
    if args.passes:
        for instancing in (True, False):
            if not instancing and args.count > FLATTENED_LIMIT:
                print(
                    f"Dial flattened: not rendered, {args.count} spheres flattened do not fit in this machine's memory"
                )
                continue
            seconds, rays = render_passes(depsgraph, instancing, args.passes)
            label = "instanced" if instancing else "flattened"
            print(
                f"Dial {label}: {args.passes} passes at 256 x 256: {seconds / args.passes:.3f} s/pass, {rays / 1e6:.2f} Mrays/s"
            )
    if not args.skip_cycles:
        scene.render.resolution_x = scene.render.resolution_y = 16
        _, seconds = cycles_reference.render_cycles_timed(scene, 1, 0, 1)
        print(
            f"Cycles 1 sample at 16 x 16 (sync, BVH build, render): {seconds:.2f} s, resident {resident_mib():.0f} MiB"
        )


if __name__ == "__main__":
    main()
