"""Converged references, cached on disk (bench/cache/, not in git).

A reference is the mean of two independent halves (seeds 1001 and 1002), so its own noise
is known: `metrics.reference_noise`. Dial's `path` integrator gives the reference of every
scene; Cycles gives a second one for scenes whose physics it shares. The cache key holds
everything the image depends on: the .blend's content, the size, the sample count, the
renderer, and for Dial a digest of the sources that make its image (the core crate and the
add-on's export), so a change to the physics or to the export is never measured against a
reference the old code rendered. (A key of the core's version alone kept `path` references
from before issue 5's glossy change.)
"""

import functools
import hashlib
import json
import pathlib

import numpy as np

import metrics
import scenes

CACHE = pathlib.Path(__file__).resolve().parent / "cache"
SEEDS = (1001, 1002)


REPO = pathlib.Path(__file__).resolve().parent.parent


@functools.lru_cache(maxsize=None)
def dial_sources_digest():
    """sha1 of the core crate's and the add-on's sources, in path order, read once per run (so an
    edit during a run does not split its references between two keys). The binding must have
    been built from these sources (scripts/setup.sh does it)."""
    h = hashlib.sha1()
    files = sorted([*(REPO / "rust" / "dial" / "src").rglob("*.rs"), *(REPO / "addon").rglob("*.py")])
    for f in files:
        h.update(str(f.relative_to(REPO)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


def _key(blend, renderer, size, budget):
    digest = hashlib.sha1(pathlib.Path(blend).read_bytes()).hexdigest()[:12]
    version = ""
    if renderer != "cycles":
        import dial_core

        version = f"{dial_core.__version__}.{dial_sources_digest()}"
    return f"{pathlib.Path(blend).stem}-{renderer}-{size}-{budget}-{digest}-{version}"


def reference(blend, renderer, size, budget, log=print, target_noise=None, max_seconds=0.0):
    """(image, info) of the scene open in bpy (which must be `blend`), rendered by
    `renderer`: two halves of `budget` // 2 passes or samples each, and while the mean's own
    relMSE is above `target_noise` and fewer than `max_seconds` went by, as many again
    (new seeds), so scenes that converge slowly (caustics) get longer references."""
    CACHE.mkdir(exist_ok=True)
    key = _key(blend, renderer, size, budget) + (f"-t{target_noise:g}-{max_seconds:g}" if target_noise else "")
    path = CACHE / f"{key}.npz"
    if path.exists():
        data = np.load(path)
        info = json.loads(str(data["info"]))
        return data["image"], info
    log(f"  reference {renderer} from {budget} at {size}² (cached as bench/cache/{path.name})")
    sums = [None, None]
    rounds, seconds = 0, 0.0
    while True:
        for half in (0, 1):
            r = scenes.render(renderer, budget // 2, SEEDS[half] + 2 * rounds, size)
            sums[half] = r.image if sums[half] is None else sums[half] + r.image
            seconds += r.seconds
        rounds += 1
        halves = [h / rounds for h in sums]
        noise = metrics.reference_noise(*halves)
        if not target_noise or noise <= target_noise or seconds >= max_seconds:
            break
    image = 0.5 * (halves[0] + halves[1])
    info = {"renderer": renderer, "budget": budget * rounds, "size": size, "seconds": seconds, "noise_rel_mse": noise}
    np.savez_compressed(path, image=image, half_difference=halves[0] - halves[1], info=json.dumps(info))
    return image, info


def half_difference(blend, renderer, size, budget, target_noise=None, max_seconds=0.0):
    """The difference of a cached reference's two halves (its per-pixel noise)."""
    key = _key(blend, renderer, size, budget) + (f"-t{target_noise:g}-{max_seconds:g}" if target_noise else "")
    return np.load(CACHE / f"{key}.npz")["half_difference"]


def block_z(image_a, diff_a, image_b, diff_b, block=8):
    """z-scores of block means of two references, each with the difference of its halves
    (a reference's per-pixel variance is diff²/4: each half has twice its variance)."""
    h, w, c = image_a.shape
    hb, wb = h // block, w // block

    def means(x):
        return x[: hb * block, : wb * block].reshape(hb, block, wb, block, c).mean(axis=(1, 3))

    var = (means(diff_a**2 / 4.0) + means(diff_b**2 / 4.0)) / (block * block)
    return (means(image_a) - means(image_b)) / np.sqrt(np.maximum(var, 1e-20))
