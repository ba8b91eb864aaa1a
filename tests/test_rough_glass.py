"""Rough glass against Cycles (issue 16, item 6): a Principled glass sphere (Transmission
Weight 1) under a uniform world, beside an emissive square (tests/sphere_scenes.py).

Cycles is rendered by BSDF sampling alone (sphere_scenes.cycles_bsdf_sampling_only): its light
sampling evaluates rough refraction for direction pairs no microfacet joins, and at roughness 1
makes this sphere 2.2× as bright as its own BSDF sampling does (docs/benchmarks.md). The gate
is cycles_reference.assert_runs_agree: block z-tests with both renders' noise, four seeds each.

At roughness 0.3 the models are the same. Rougher, they differ by the glass albedo table each
scales its lobe with: Cycles' table for light leaving the glass lies above the lobe's albedo at
grazing angles (0.67 against 0.60 at cos 0.2, roughness 0.8; Dial's agrees with an independent
Monte Carlo estimate, rust/dial/src/material/ggx_energy.rs), so Cycles gives back less of the
light lost inside and its sphere is 3.6 % (roughness 0.5) to 5.9 % (roughness 1) darker. With
Cycles' table in its place, Dial matched Cycles within 0.4 % (docs/benchmarks.md). The model
tolerance of 10 % covers that difference per block.
"""

import pytest

import cycles_reference
import helpers
import sphere_scenes

SIZE = 32
BOUNCES = 12
SEEDS = (21, 22, 23, 24)


@pytest.mark.parametrize("roughness, model_tolerance", [(0.3, 0.0), (0.6, 0.10), (1.0, 0.10)])
def test_rough_glass_agrees_with_cycles_bsdf_sampling(roughness, model_tolerance):
    scene = sphere_scenes.build("glass", roughness, SIZE, lamp="mesh")
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 512, seed, "path", BOUNCES) for seed in SEEDS]
    sphere_scenes.cycles_bsdf_sampling_only(scene)
    cycles_runs = [cycles_reference.render_cycles(scene, 512, seed, BOUNCES) for seed in SEEDS]
    cycles_reference.assert_runs_agree(f"rough glass {roughness}", dial_runs, cycles_runs, SIZE, model_tolerance)
