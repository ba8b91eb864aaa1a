"""dial's spread over independent seeds against a converged path reference, and how its noise
estimate compares with the error it estimates:

    .venv/bin/python bench/seed_spread.py [SCENE] [--passes 4,16,64] [--seeds 24] [--size 64] [--reference-passes 1024]
        [--set NAME=VALUE ...]

--set: a dial setting by its core name (dial_core.settings()), e.g. --set bias_compensation=true.

SCENE: a .blend of blend_scenes/ (name or path), "startup" (Blender's startup file, the
default cube; the default), or "corpus:NAME", a scene of blend_scenes/corpus_scenes.py built
from the public corpus (e.g. corpus:box_textured_sky). For each pass count: the range over seeds of the image mean /
the reference's, and of the estimate / the measured relMSE (Σ (x - r)² / Σ r²). The
reference is four path renders of REFERENCE_PASSES each, averaged. VPL error is
block-correlated and heavy-tailed: two seeds, or two halves of one render, hide a tail that
many seeds show.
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
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default="startup")
    parser.add_argument("--passes", default="4,16,64")
    parser.add_argument("--seeds", type=int, default=24)
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--reference-passes", type=int, default=1024)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    settings = dict(parse_setting(text) for text in args.set)
    scene = open_scene(args.scene)
    core_scene = build_core_scene(helpers.export_through_render(scene))
    core = import_core()

    def render(integrator, passes, seed, **extra):
        session = core.Session(
            core_scene, args.size, args.size, integrator=integrator, max_passes=passes, seed=seed, **extra
        )
        session.start()
        session.wait()
        stats = session.stats()
        return session.image()[..., :3].astype(np.float64), stats["noise"], stats["seconds_per_pass"]

    reference = np.mean([render("path", args.reference_passes, 1000 + k)[0] for k in range(4)], axis=0)
    signal = np.sum(reference**2)
    print(
        f"{args.scene} at {args.size}², {args.seeds} seeds, reference 4 × {args.reference_passes} path passes, dial {settings}"
    )
    for passes in [int(p) for p in args.passes.split(",")]:
        means, ratios, errors, seconds = [], [], [], []
        for seed in range(args.seeds):
            image, noise, per_pass = render("dial", passes, seed, **settings)
            error = np.sum((image - reference) ** 2) / signal
            means.append(image.mean() / reference.mean())
            errors.append(error)
            ratios.append(noise / error)
            seconds.append(per_pass)
        print(
            f"{passes:5d} passes: mean / reference {min(means):.3f}..{max(means):.3f} (mean {np.mean(means):.4f}), "
            f"relMSE {min(errors):.1e}..{max(errors):.1e} (median {np.median(errors):.1e}), "
            f"noise estimate / relMSE {min(ratios):.2f}..{max(ratios):.2f}, {np.median(seconds) * 1e3:.1f} ms/pass"
        )


def open_scene(name):
    if name == "startup":
        return helpers.factory_startup_scene()
    if name.startswith("corpus:"):
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blend_scenes"))
        import corpus_scenes

        scene = corpus_scenes.SCENES[name.removeprefix("corpus:")]()  # from factory settings
        helpers.ensure_registered()
        return scene
    return helpers.open_blend(name)


def parse_setting(text):
    name, _, value = text.partition("=")
    if value.lower() in ("true", "false"):
        return name, value.lower() == "true"
    try:
        return name, int(value)
    except ValueError:
        return name, float(value)


if __name__ == "__main__":
    main()
