"""Renders each public corpus scene (blend_scenes/corpus_scenes.py) with Dial's defaults and with
Cycles, and writes them side by side (Dial left, Cycles right, sRGB) to docs/corpus/NAME.png
(SIZE pixels high, as wide as the scene's ASPECT makes it),
with the image means in docs/corpus/means.txt:

    .venv/bin/python bench/corpus_gallery.py [--size 128] [--passes 256] [--samples 512] [NAME ...]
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

OUT = os.path.join(HERE, "..", "docs", "corpus")


def save_png(image, path):
    """Linear RGB, top row first -> an 8-bit sRGB PNG."""
    encoded = helpers.srgb_encode(np.clip(image, 0.0, 1.0))
    rgba = np.concatenate([encoded[::-1], np.ones(image.shape[:2] + (1,))], axis=2).astype(np.float32)
    png = bpy.data.images.new("gallery", image.shape[1], image.shape[0])
    png.pixels.foreach_set(rgba.ravel())
    png.filepath_raw, png.file_format = path, "PNG"
    png.save()
    bpy.data.images.remove(png)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=sorted(corpus_scenes.SCENES))
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--passes", type=int, default=256)
    parser.add_argument("--samples", type=int, default=512)
    args = parser.parse_args()
    os.makedirs(OUT, exist_ok=True)
    lines = []
    for name in args.names:
        scene = corpus_scenes.SCENES[name]()
        helpers.ensure_registered()
        width = round(args.size * corpus_scenes.ASPECT.get(name, 1.0))
        start = time.monotonic()
        dial_image = helpers.render_dial(scene, width, args.size, args.passes, 1, "dial", 12)
        dial_seconds = time.monotonic() - start
        cycles_image, cycles_seconds = cycles_reference.render_cycles_timed(scene, args.samples, 1, 12)
        save_png(np.concatenate([dial_image, cycles_image], axis=1), os.path.join(OUT, f"{name}.png"))
        line = (
            f"{name}: {width} x {args.size}, Dial defaults {args.passes} passes {dial_seconds:.1f} s, "
            f"Cycles {args.samples} samples {cycles_seconds:.1f} s; image mean Dial / Cycles "
            f"{dial_image.mean() / cycles_image.mean():.4f}"
        )
        print(line)
        lines.append(line)
    # Scenes not rendered this time keep their earlier line.
    path = os.path.join(OUT, "means.txt")
    kept = []
    if os.path.exists(path):
        with open(path) as f:
            kept = [line.rstrip("\n") for line in f if line.split(":")[0] not in args.names]
    with open(path, "w") as f:
        f.write("\n".join(sorted(kept + lines)) + "\n")


if __name__ == "__main__":
    main()
