"""Throughput and memory figures of the issue's benchmark list, one function each:
rays per second by kind, Dial's visibility rays against obvhs' own occlusion rate, resident
memory against the pass count, and the BVH's build time and size on a million triangles.
"""

import time

import bpy
import numpy as np

import scenes


def resident_mib():
    """Current resident set size of this process (Linux /proc), MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def core_scene_of_open_file():
    scenes.ensure_dial()
    from dial import sync
    from dial.engine import session

    data = sync.sync_depsgraph(bpy.context.evaluated_depsgraph_get())
    return session.build_core_scene(data)


def rays_by_kind(stats):
    """{kind: (rays, rays per second of the technique that casts them)} from session stats."""
    rays = stats.get("rays") or {}
    t = stats.get("techniques") or {}
    seconds = {
        "eye": t.get("eye_paths", 0.0),
        "light_paths": max(t.get("vpl", 0.0) - stats.get("gather_seconds", 0.0), 0.0),
        "visibility": stats.get("gather_seconds", 0.0),
        "photon": t.get("caustic", 0.0),
        "compensation": t.get("bias_compensation", 0.0),
    }
    return {k: (n, n / seconds[k] if seconds.get(k) else 0.0) for k, n in rays.items() if n}


def visibility(size, seed=1):
    """The core's visibility benchmark on the open scene (see rust/dial-bench/src/visibility.rs), with
    every visibility ray cast (shadow roulette off: the like-for-like throughput against
    obvhs), and with the default roulette under "with_roulette" (fewer rays, same work per
    connection, so a lower rate per ray but less time per pass)."""
    import dial_core

    core = core_scene_of_open_file()
    result = dial_core.visibility_benchmark(core, size, size, seed=seed, threads=2, repeats=3, shadow_roulette=0.0)
    if result is not None:
        result = dict(result)
        result["with_roulette"] = dict(
            dial_core.visibility_benchmark(core, size, size, seed=seed, threads=2, repeats=3)
        )
    return result


def memory_against_passes(size, passes, integrator="dial", checkpoints=None):
    """[(pass, resident MiB)] while one session renders the open scene for `passes` passes."""
    import dial_core

    core = core_scene_of_open_file()
    checkpoints = sorted(checkpoints or {1, 10, 100, passes})
    session = dial_core.Session(core, size, size, integrator=integrator, seed=1, max_passes=passes, threads=2)
    samples = []
    session.start()
    try:
        while checkpoints:
            session.wait(0.002)
            done = session.stats()["passes"]
            while checkpoints and done >= checkpoints[0]:
                samples.append((done, resident_mib()))
                checkpoints.pop(0)
            if not session.stats()["running"]:
                break
    finally:
        session.stop()
        session.wait()
    return samples


def million_triangle_bvh(target=1_000_000):
    """Builds a core scene of a wavy grid with at least `target` triangles; BVH figures."""
    import dial_core

    n = int(np.ceil(np.sqrt(target / 2.0)))
    u, v = np.meshgrid(np.linspace(-1, 1, n + 1, dtype=np.float32), np.linspace(-1, 1, n + 1, dtype=np.float32))
    z = 0.05 * np.sin(17 * u) * np.cos(13 * v)
    positions = np.stack([u, v, z], -1).reshape(-1, 3).astype(np.float32)
    i = np.arange(n, dtype=np.uint32)
    a = (i[None, :] + (n + 1) * i[:, None]).reshape(-1)
    tris = np.concatenate([np.stack([a, a + 1, a + n + 2], -1), np.stack([a, a + n + 2, a + n + 1], -1)]).astype(
        np.uint32
    )
    material = {
        "name": "grey",
        "emission": (0.0, 0.0, 0.0),
        "components": [
            {
                "weight": 1.0,
                "layers": [
                    {
                        "kind": "reflect",
                        "kappa": 0.0,
                        "color": (0.5, 0.5, 0.5),
                        "ior": 1.5,
                        "weight": 1.0,
                        "fresnel": False,
                    }
                ],
            }
        ],
    }
    camera = {"type": "persp", "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 3, 0, 0, 0, 1], "lens": 40.0}
    rss_before = resident_mib()
    start = time.perf_counter()
    scene = dial_core.Scene(positions, tris, np.zeros(len(tris), np.uint32), [material], camera)
    scene_seconds = time.perf_counter() - start
    stats = dict(dial_core.bvh_stats(scene))
    stats["scene_seconds"] = scene_seconds
    stats["resident_growth_mib"] = resident_mib() - rss_before
    del scene
    return stats
