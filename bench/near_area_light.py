"""A near-field area light, for `bench/sample_variance.py --blend`: a 2 m × 1 m rectangle 0.4 m
above a diffuse floor, facing down, with a cube beside it and a dim grey world. Most of the
floor sees the light at grazing angles or from close by, where uniform-area light samples
carry each point's 1/d² and cosines as variance (`rust/dial/src/emitter/area.rs`).

    .venv/bin/python bench/near_area_light.py OUT.blend
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "blend_scenes"))
import make_scenes as m  # noqa: E402


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/near_area_light.blend"
    m.new_scene("Near Area Light", world_color=(0.05, 0.05, 0.05))
    m.plane("Floor", 4.0, m.diffuse("Floor", (0.6, 0.6, 0.6)))
    m.box("Cube", (0.5, 0.5, 0.5), (0.9, 0.4, 0.25), m.diffuse("Clay", (0.7, 0.45, 0.3)))
    m.light(
        "Softbox", "AREA", (0.0, 0.0, 0.4), 150.0, rotation=(0.0, 0.0, 0.0), shape="RECTANGLE", size=2.0, size_y=1.0
    )
    m.camera((0.0, -4.5, 2.2), target=(0.0, 0.3, 0.0), lens=30.0)
    m.save(out)


if __name__ == "__main__":
    main()
