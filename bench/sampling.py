"""Stratified (quasi-Monte Carlo) against independent random passes, at equal pass counts:

    .venv/bin/python bench/sampling.py [SCENE,...] [--passes 4,16,64,256] [--seeds 6] [--size 64]
                                       [--reference-passes 4096]

For each scene of blend_scenes/ (default floor_contact, cornell_box, depth_of_field), each
integrator and each pass count: the median over seeds of the relMSE (Σ (x - r)² / Σ r²) per
pixel and on 4 × 4-pixel box means, and the time per pass, with `stratified` on (the default)
and off. The reference is two `path` renders of REFERENCE_PASSES independent passes each,
averaged: independent of the sampler compared.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import helpers  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="?", default="floor_contact,cornell_box,depth_of_field")
    parser.add_argument("--passes", default="4,16,64,256")
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--reference-passes", type=int, default=4096)
    args = parser.parse_args()
    core = import_core()
    size = args.size

    def box(image):
        return image.reshape(size // 4, 4, size // 4, 4, 3).mean(axis=(1, 3))

    for name in args.scenes.split(","):
        core_scene = build_core_scene(helpers.export_through_render(helpers.open_blend(name)))

        def render(integrator, passes, seed, stratified):
            session = core.Session(
                core_scene, size, size, integrator=integrator, max_passes=passes, seed=seed, stratified=stratified
            )
            session.start()
            session.wait()
            return session.image()[..., :3].astype(np.float64), session.stats()["seconds_per_pass"]

        references = [render("path", args.reference_passes, 1000 + k, False)[0] for k in range(2)]
        reference = np.mean(references, axis=0)
        signal, box_signal = np.sum(reference**2), np.sum(box(reference) ** 2)
        own = 0.25 * np.sum((references[0] - references[1]) ** 2) / signal
        print(
            f"{name} at {size}², {args.seeds} seeds; reference 2 × {args.reference_passes} path passes, own relMSE {own:.1e}"
        )
        for integrator in ("path", "dial"):
            for passes in [int(p) for p in args.passes.split(",")]:
                line = f"  {integrator:4s} {passes:5d} passes:"
                for stratified in (True, False):
                    errors, box_errors, seconds = [], [], []
                    for seed in range(args.seeds):
                        image, per_pass = render(integrator, passes, seed, stratified)
                        errors.append(np.sum((image - reference) ** 2) / signal)
                        box_errors.append(np.sum((box(image) - box(reference)) ** 2) / box_signal)
                        seconds.append(per_pass)
                    label = "stratified" if stratified else "independent"
                    line += (
                        f" {label} relMSE {np.median(errors):.2e} boxes {np.median(box_errors):.2e} "
                        f"{np.median(seconds) * 1e3:.1f} ms/pass;"
                    )
                print(line, flush=True)


if __name__ == "__main__":
    main()
