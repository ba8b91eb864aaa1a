"""Converged references, cached on disk (bench/cache/, not in git).

A reference is the mean of two independent halves (seeds 1001 and 1002), so its own noise
is known: `metrics.reference_noise`. Dial's `path` integrator gives the reference of every
scene; Cycles gives a second one for scenes whose physics it shares. The cache key holds
everything the image depends on: the .blend's content, the size, the sample count, the
renderer, and for Dial the core's version.
"""
import hashlib
import json
import pathlib

import numpy as np

import metrics
import scenes

CACHE = pathlib.Path(__file__).resolve().parent / "cache"
SEEDS = (1001, 1002)


def _key(blend, renderer, size, budget):
    digest = hashlib.sha1(pathlib.Path(blend).read_bytes()).hexdigest()[:12]
    version = ""
    if renderer != "cycles":
        import dial_core
        version = dial_core.__version__
    return f"{pathlib.Path(blend).stem}-{renderer}-{size}-{budget}-{digest}-{version}"


def reference(blend, renderer, size, budget, log=print):
    """(image, info) of the scene open in bpy (which must be `blend`), rendered by
    `renderer` with `budget` passes or samples in all, split over two seeds."""
    CACHE.mkdir(exist_ok=True)
    key = _key(blend, renderer, size, budget)
    path = CACHE / f"{key}.npz"
    if path.exists():
        data = np.load(path)
        info = json.loads(str(data["info"]))
        return data["image"], info
    log(f"  reference {renderer} {budget} at {size}² (cached as bench/cache/{path.name})")
    halves = [scenes.render(renderer, budget // 2, seed, size) for seed in SEEDS]
    image = 0.5 * (halves[0].image + halves[1].image)
    info = {
        "renderer": renderer,
        "budget": budget,
        "size": size,
        "seconds": sum(h.seconds for h in halves),
        "noise_rel_mse": metrics.reference_noise(halves[0].image, halves[1].image),
    }
    np.savez_compressed(path, image=image, info=json.dumps(info))
    return image, info
