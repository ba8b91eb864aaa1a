"""Dial's defaults on Blender's default cube (startup file: a 1000 W point light, the grey
world): every seed's image is near the converged one, and the noise estimate (the stats
line's "noise", what Noise Target stops on) is never far below the error it estimates.

The startup cube once showed the VPL error's heavy tail: the point light takes ~98 % of the
16 light paths a pass, so the world was sampled once in several passes with all its light,
and 64-pass image means ranged 0.93-1.23 of the reference over 12 seeds (the noise estimate
said 1e-3 for a 16-pass image 2.15x too bright).
"""

import os

import numpy as np
import pytest

import helpers
from dial.engine.core import import_core
from dial.engine.session import build_core_scene

SIZE = 48
OLD_DEFAULTS = dict(bias_compensation=False, indirect_caustic_depth=0)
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


def render(core_scene, integrator, passes, seed, stratified=True):
    core = import_core()
    session = core.Session(
        core_scene, SIZE, SIZE, integrator=integrator, max_passes=passes, seed=seed, stratified=stratified
    )
    session.start()
    session.wait()
    return session.image()[..., :3].astype(np.float64), session.stats()


@pytest.mark.parametrize("passes, stratified", [(4, True), (16, True), (64, True), (16, False)])
def test_every_seed_of_the_default_cube_is_near_the_reference_and_its_noise_estimate_is_honest(
    cube, passes, stratified
):
    core_scene, reference = cube
    signal = np.sum(reference**2)
    means, ratios = [], []
    for seed in range(SEEDS):
        image, stats = render(core_scene, "dial", passes, seed, stratified)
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
    # Issue 15's bar: never below a third of the measured error (0.55 at the least here with
    # independent passes; 48 seeds at 64² gave 0.51). With independent passes the estimate
    # measures their noise, and this scene has no clamp bias (nothing lights the convex cube
    # but the emitters), so it should not be far above either: below 3. Stratified passes (the
    # default) are not independent: the estimate counts them as if they were and overstates
    # their mean's error, by 2.7-5.1 at 4 passes, 4.8-10.6 at 16 and 8.7-23.4 at 64 here (the
    # error falls faster than the estimate): a Noise Target stops late, never early.
    assert ratios.min() > 1.0 / 3.0, ratios
    assert ratios.max() < (3.0 if not stratified else 40.0), ratios


def sample_scene(name):
    return build_core_scene(helpers.export_through_render(helpers.open_blend(name)))


@pytest.mark.parametrize("name", ["floor_contact", "closed_room", "cornell_spheres"])
def test_the_defaults_converge_to_path_on_contact_shadows_and_light_through_glass(name):
    """dial's defaults against path on block means of 8x8 pixels, with each block's standard
    error from the spread of independent seeds (one seed's VPLs light the whole image together,
    so its pixels are not independent samples).

    With DIAL_OLD_DEFAULTS=1 in the environment dial runs with the defaults before issue 15
    (clamp uncompensated, no indirect caustics), and the test fails: image means 0.984, 0.950
    and 0.960 of path's, block |z| up to 6.6, 6.7 and 12.7; with today's defaults 0.996, 0.994
    and 1.000, |z| at most 2.0 (32x32, 12 seeds of 64 passes against 4 of 512 path passes)."""
    size, seeds, passes = 32, 12, 64
    core_scene = sample_scene(name)
    block = 8

    def blocks(image):
        h, w = image.shape[0] // block, image.shape[1] // block
        return image.reshape(h, block, w, block, 3).mean(axis=(1, 3, 4))

    def render_at(integrator, passes, seed):
        core = import_core()
        extra = OLD_DEFAULTS if integrator == "dial" and os.environ.get("DIAL_OLD_DEFAULTS") else {}
        session = core.Session(core_scene, size, size, integrator=integrator, max_passes=passes, seed=seed, **extra)
        session.start()
        session.wait()
        return blocks(session.image()[..., :3].astype(np.float64))

    dial_runs = np.array([render_at("dial", passes, seed) for seed in range(seeds)])
    path_runs = np.array([render_at("path", 512, 100 + seed) for seed in range(4)])
    error = np.sqrt(dial_runs.var(axis=0, ddof=1) / seeds + path_runs.var(axis=0, ddof=1) / len(path_runs))
    # Blocks of sky alone are exact in both (the world seen directly): float rounding only.
    error = np.maximum(error, 1e-5 * np.abs(path_runs.mean(axis=0)) + 1e-12)
    difference = dial_runs.mean(axis=0) - path_runs.mean(axis=0)
    z = difference / error
    ratio = dial_runs.mean() / path_runs.mean()
    print(f"{name}: image mean dial / path {ratio:.4f}, block |z| max {np.abs(z).max():.2f}")
    # 16 blocks and a t statistic of 11 and 3 degrees of freedom: |z| < 6 is a false alarm
    # well under once in a thousand runs; 2 % on the image mean leaves three times the largest
    # difference seen with today's defaults.
    assert np.abs(z).max() < 6.0, z
    assert abs(ratio - 1.0) < 0.02, ratio
