"""Dial's defaults on Blender's default cube (startup file: a 1000 W point light, the grey
world): every seed's image is near the converged one, and the noise estimate (the stats
line's "noise", what Noise Target stops on) is never far below the error it estimates.

The startup cube once showed the VPL error's heavy tail: the point light takes ~98 % of the
16 light paths a pass, so the world was sampled once in several passes with all its light,
and 64-pass image means ranged 0.93-1.23 of the reference over 12 seeds (the noise estimate
said 1e-3 for a 16-pass image 2.15x too bright).
"""

import numpy as np
import pytest

import helpers
from dial.engine.core import import_core
from dial.engine.session import build_core_scene

SIZE = 48
SEEDS = 24


@pytest.fixture(scope="module")
def cube():
    """The startup file's scene as the add-on exports it, and a converged `path` reference."""
    scene = helpers.factory_startup_scene()
    core_scene = build_core_scene(helpers.export_through_render(scene))
    # Four independent 1024-pass path renders: the reference's own relMSE is ~1e-5, below a
    # tenth of the smallest error measured against it here (64 dial passes: ~3e-4).
    reference = np.mean([render(core_scene, "path", 1024, 1000 + k)[0] for k in range(4)], axis=0)
    return core_scene, reference


def render(core_scene, integrator, passes, seed):
    core = import_core()
    session = core.Session(core_scene, SIZE, SIZE, integrator=integrator, max_passes=passes, seed=seed)
    session.start()
    session.wait()
    return session.image()[..., :3].astype(np.float64), session.stats()


@pytest.mark.parametrize("passes", [4, 16, 64])
def test_every_seed_of_the_default_cube_is_near_the_reference_and_its_noise_estimate_is_honest(cube, passes):
    core_scene, reference = cube
    signal = np.sum(reference**2)
    means, ratios = [], []
    for seed in range(SEEDS):
        image, stats = render(core_scene, "dial", passes, seed)
        assert np.isfinite(image).all()
        measured = np.sum((image - reference) ** 2) / signal
        means.append(image.mean() / reference.mean())
        ratios.append(stats["noise"] / measured)
    means, ratios = np.array(means), np.array(ratios)
    print(
        f"{passes} passes: image mean / reference {means.min():.3f}..{means.max():.3f}, "
        f"noise estimate / measured error {ratios.min():.2f}..{ratios.max():.2f}"
    )
    # Measured over these 24 seeds: 0.991-1.007 at 4 passes, 0.997-1.001 at 16, 0.998-1.001 at
    # 64; the bounds are three times that. The heavy tail put a seed in 12 at 1.43 (16 passes).
    bound = 0.03 if passes < 16 else 0.01
    assert np.abs(means - 1.0).max() < bound, means
    # Issue 15's bar: never below a third of the measured error (0.55 at the least here; 48
    # seeds at 64² gave 0.51); the estimate measures noise, and this scene has no clamp bias
    # (nothing lights the convex cube but the emitters), so it should not be far above either.
    assert ratios.min() > 1.0 / 3.0, ratios
    assert ratios.max() < 3.0, ratios
