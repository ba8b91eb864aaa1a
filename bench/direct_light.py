"""The default integrator (`auto`), `dial` with direct light per pixel (next-event estimation,
its default) and from the paper's primary VPLs, and `path`, at equal pass counts:

    .venv/bin/python bench/direct_light.py [SCENE,...] [--passes 16,64,256] [--seeds 6] [--size 64]
                                           [--reference-passes 4096] [--variants LABEL,...]
                                           [--sweep SETTING=V1,V2,...]

For each scene of blend_scenes/ (default floor_contact, cornell_box, roughness_spheres,
lights_room) and each pass count: the median over seeds of the relMSE (Σ (x - r)² / Σ r²) per
pixel and on 4 × 4-pixel box means, the median time per pass, the image mean over the
reference's, and the work-normalised error relMSE × seconds (lower is faster to a given error,
for an estimator whose error falls as 1/time). The reference is two `path` renders of
REFERENCE_PASSES passes each (seeds 1000 and 1001), averaged. `--sweep` replaces the variants by
`dial` at each value of one of its settings (e.g. `photons_per_pixel=0.375,1.5,6`), and `path`.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import helpers  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

VARIANTS = [
    ("auto (the default)", "auto", {}),
    ("path", "path", {}),
    ("dial", "dial", {}),
    ("dial, primary VPLs", "dial", {"next_event_direct": False}),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="?", default="floor_contact,cornell_box,roughness_spheres,lights_room")
    parser.add_argument("--passes", default="16,64,256")
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--reference-passes", type=int, default=4096)
    parser.add_argument("--variants", default="", help="comma-separated labels of VARIANTS to run (default all)")
    parser.add_argument("--sweep", default="", help="SETTING=V1,V2,...: dial at each value, and path")
    args = parser.parse_args()
    chosen = [v for v in VARIANTS if not args.variants or v[0] in args.variants.split(",")]
    if args.sweep:
        setting, values = args.sweep.split("=")
        chosen = [
            (f"dial, {setting} {v}", "dial", {setting: int(v) if v.isdigit() else float(v)}) for v in values.split(",")
        ]
        chosen.append(("path", "path", {}))
    core = import_core()
    size = args.size

    def box(image):
        return image.reshape(size // 4, 4, size // 4, 4, 3).mean(axis=(1, 3))

    first_passes = int(args.passes.split(",")[0])
    for name in args.scenes.split(","):
        core_scene = build_core_scene(helpers.export_through_render(helpers.open_blend(name)))

        def render(integrator, passes, seed, settings):
            session = core.Session(
                core_scene, size, size, integrator=integrator, max_passes=passes, seed=seed, **settings
            )
            session.start()
            session.wait()
            stats = session.stats()
            if integrator in ("auto", "dial") and seed == 0 and passes == first_passes and stats["auto_reason"]:
                print(f"  auto chose {stats['auto_reason']}", flush=True)
            return session.image()[..., :3].astype(np.float64), stats["seconds_per_pass"]

        references = [render("path", args.reference_passes, 1000 + k, {})[0] for k in range(2)]
        reference = np.mean(references, axis=0)
        signal, box_signal = np.sum(reference**2), np.sum(box(reference) ** 2)
        own = 0.25 * np.sum((references[0] - references[1]) ** 2) / signal
        print(
            f"{name} at {size}², {args.seeds} seeds; reference 2 × {args.reference_passes} path passes, own relMSE {own:.1e}"
        )
        for passes in [int(p) for p in args.passes.split(",")]:
            for label, integrator, settings in chosen:
                errors, box_errors, seconds, means = [], [], [], []
                for seed in range(args.seeds):
                    image, per_pass = render(integrator, passes, seed, settings)
                    errors.append(np.sum((image - reference) ** 2) / signal)
                    box_errors.append(np.sum((box(image) - box(reference)) ** 2) / box_signal)
                    seconds.append(per_pass)
                    means.append(image.mean() / reference.mean())
                e, b, t = np.median(errors), np.median(box_errors), np.median(seconds)
                print(
                    f"  {passes:5d} passes {label:20s} relMSE {e:.2e} boxes {b:.2e} {t * 1e3:6.1f} ms/pass "
                    f"mean {min(means):.3f}-{max(means):.3f}  relMSE×s {e * t * passes:.2e} boxes×s {b * t * passes:.2e}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
