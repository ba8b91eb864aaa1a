"""Per-pass time and the stats' time per technique (caustic histogram, bias compensation) of
`dial` with its defaults on the sample scenes with specular layers, 128², 48 passes, seeds 1-3
(median; single timings on a shared machine move by up to ±20 %):

    .venv/bin/python bench/technique_times.py

docs/benchmarks.md, "The compensation and light that came through glass", gives its figures
before and after the compensation's walk bins.
"""

import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests"))

import helpers  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

SCENES = ["cornell_spheres", "caustic", "lamp_in_glass", "prism", "closed_room"]
SIZE, PASSES, SEEDS = 128, 48, (1, 2, 3)


def main():
    core = import_core()
    for name in SCENES:
        scene = build_core_scene(helpers.export_through_render(helpers.open_blend(name)))
        per_pass, caustic, compensation = [], [], []
        for seed in SEEDS:
            session = core.Session(scene, SIZE, SIZE, integrator="dial", max_passes=PASSES, seed=seed)
            start = time.perf_counter()
            session.start()
            session.wait()
            per_pass.append((time.perf_counter() - start) / PASSES)
            techniques = session.stats()["techniques"]
            caustic.append(techniques["caustic"] / PASSES)
            compensation.append(techniques["bias_compensation"] / PASSES)
        print(
            f"{name}: {1e3 * np.median(per_pass):.1f} ms/pass (runs {', '.join(f'{1e3 * t:.1f}' for t in per_pass)}); "
            f"caustic {1e3 * np.median(caustic):.1f} ms, compensation {1e3 * np.median(compensation):.1f} ms",
            flush=True,
        )


if __name__ == "__main__":
    main()
