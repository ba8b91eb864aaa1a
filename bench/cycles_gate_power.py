"""How strong are the Cycles cross-check gates? Scales Dial's images by a bias and reports the
gates of tests/test_cycles.py for each scene (run: .venv/bin/python bench/cycles_gate_power.py)."""

import math
import pathlib
import statistics
import sys

import bpy  # noqa: F401  (first: the tests' modules need Blender loaded)
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests"))
import cycles_reference  # noqa: E402
import test_cycles  # noqa: E402

SCENES = [("cornell_box", 64, 256, 256), ("cornell_spheres", 64, 512, 512), ("lights_room", 64, 512, 512)]
BIASES = [1.0, 1.005, 1.01, 1.02]

for name, size, dial_passes, cycles_samples in SCENES:
    scene = test_cycles.open_scene(name, size)
    dial_runs = [test_cycles.render_dial(dial_passes, seed, size) for seed in (11, 12)]
    cycles_runs = [cycles_reference.render_cycles(scene, cycles_samples, seed, 12) for seed in (11, 12)]
    for bias in BIASES:
        z, _, _ = cycles_reference.block_z_scores([image * bias for image in dial_runs], cycles_runs, 8)
        z_gate = statistics.NormalDist().inv_cdf(1 - cycles_reference.FAMILY_FALSE_ALARM / (2 * z.size))
        mean_gate = 4 / math.sqrt(z.shape[0] * z.shape[1])
        print(
            f"POWER {name} {bias} max|z| {np.abs(z).max():.2f} (gate {z_gate:.2f}) "
            f"mean z {z.mean():.3f} (gate {mean_gate:.3f})"
        )
