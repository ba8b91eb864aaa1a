"""Public scenes nobody here made (blend_scenes/corpus/, built by blend_scenes/corpus_scenes.py
with Blender's importers) rendered by Dial and by Cycles inside the same bpy, compared on
block means with the tolerance from both renders' noise (cycles_reference.assert_runs_agree:
Bonferroni bound on max |z| and a 4-standard-error bound on the mean z, as in
tests/test_cycles.py). Four independent seeds each, not two: the box's edges against the
flat, noiseless world leave blocks with only a few noisy pixels, whose variance estimate
from two runs has 2-3 degrees of freedom (max |z| reached 5.1 on an unbiased block at 256
passes; with four runs each block's estimate has three times the degrees of freedom).

The textured box's surface is Lambertian in both (Specular IOR Level 0) and convex, so it
has no inter-reflection: both integrators estimate the same direct light from the sun and
the world, and only the texture lookup can tell the images apart.
"""

import math
import os
import sys

import bpy
import numpy as np
import pytest

import cycles_reference
import helpers

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blend_scenes"))
import corpus_scenes  # noqa: E402

SIZE = 64
BOUNCES = 12
SEEDS = (11, 12, 13, 14)


def render_pair(scene, integrator, passes, samples):
    helpers.ensure_registered()
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, passes, seed, integrator, BOUNCES) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, samples, seed, BOUNCES) for seed in SEEDS]
    return dial_runs, cycles_runs


def assert_the_defaults_agree(name, scene, mean_tolerance=0.0):
    """dial's defaults, 16 seeds of 64 passes, against 4 of Cycles' 256 samples: dial's error
    is block-correlated, so its standard error comes from the seeds' spread, not its pixels."""
    helpers.ensure_registered()
    dial_runs = [helpers.render_dial(scene, SIZE, SIZE, 64, seed, "dial", BOUNCES) for seed in range(16)]
    cycles_runs = [cycles_reference.render_cycles(scene, 256, seed, BOUNCES) for seed in SEEDS]
    cycles_reference.assert_seed_spread_agrees(name, dial_runs, cycles_runs, mean_tolerance=mean_tolerance)


def test_the_textured_box_agrees_with_cycles_with_path():
    scene = cycles_reference.with_independent_passes(corpus_scenes.box_textured())
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    cycles_reference.assert_runs_agree("BoxTextured, path", dial_runs, cycles_runs, SIZE)


def test_the_textured_box_agrees_with_cycles_with_the_defaults():
    """dial's error is block-correlated (the world's light reaches the box through a pass's
    few VPL paths): its standard error comes from 16 seeds' spread, not from its pixels."""
    scene = cycles_reference.with_independent_passes(corpus_scenes.box_textured())
    # A model tolerance of 0.1 % on the image mean: `path` is 1.0004 of Cycles' image mean on
    # this scene as well as `dial` (four renders of each at 1024 passes, 64², a spread over seeds
    # of 0.004 %), so the difference is Dial's against Cycles', not the defaults'; not explained.
    assert_the_defaults_agree("BoxTextured, dial", scene, mean_tolerance=0.001)


def test_the_textured_box_shows_its_texture():
    """The gate above has power against a missing texture: the same box with Base Color
    unlinked (its socket's grey) differs from Cycles' textured one by far more than the
    bound."""
    scene = corpus_scenes.box_textured()
    textured = helpers.render_dial(scene, SIZE, SIZE, 64, 11, "path", BOUNCES)
    for material in scene.objects["Mesh"].data.materials:
        tree = material.node_tree
        base = tree.nodes["Principled BSDF"].inputs["Base Color"]
        for link in list(base.links):
            tree.links.remove(link)
    plain = helpers.render_dial(scene, SIZE, SIZE, 64, 11, "path", BOUNCES)
    blocks = cycles_reference.block_means(np.abs(textured - plain), 8)
    assert blocks.max() > 0.1, blocks.max()


def test_the_textured_box_under_an_hdri_agrees_with_cycles_with_path():
    scene = corpus_scenes.box_textured_hdri()
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    cycles_reference.assert_runs_agree("BoxTextured under forest.exr, path", dial_runs, cycles_runs, SIZE)


@pytest.mark.parametrize(
    "model, tolerance", [("MULTIPLE_SCATTERING", 0.01), ("SINGLE_SCATTERING", 0.03), ("PREETHAM", 0.01)]
)
def test_the_textured_box_under_a_sky_agrees_with_cycles_with_path(model, tolerance):
    """The sky's light, its sun's shadow on the ground and the sky seen above the horizon, all
    from Dial's own bake of Blender's models, against Cycles' (image mean within 1 %). The
    camera's view of the sky is noiseless in both, so the bake's own difference from Cycles'
    is a model tolerance: above the horizon its texels are within 0.25 % of Cycles' (multiple
    scattering), 2.8 % (single scattering) and 0.11 % (Preetham) at the 99th percentile on two
    to four panoramas each (docs/benchmarks.md, "Sky Texture"); block means average a few such
    texels."""
    scene = corpus_scenes.box_textured_sky(model)
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    name = f"BoxTextured under a {model} sky, path"
    cycles_reference.assert_runs_agree(name, dial_runs, cycles_runs, SIZE, model_tolerance=tolerance)
    ratio = np.mean(dial_runs) / np.mean(cycles_runs)
    assert abs(ratio - 1.0) < 0.01, ratio


def test_the_textured_box_under_a_sky_agrees_with_cycles_with_the_defaults():
    """dial's error is block-correlated (VPLs leave the sky by its distribution, and the sun's
    few texels hold most of its power): its standard error from 16 seeds' spread. The image
    mean may differ from Cycles' by the sky bake's texel tolerance (0.25 %, the path test's
    docstring): `path` itself is 1.0014 ± 0.0004 of Cycles here (8 seeds of 256 passes), the
    defaults 1.0017 ± 0.0004 (16 seeds of 64), which failed the gate without the allowance."""
    scene = cycles_reference.with_independent_passes(corpus_scenes.box_textured_sky())
    assert_the_defaults_agree("BoxTextured under a sky, dial", scene, mean_tolerance=0.0025)


def test_the_sky_gate_sees_the_suns_direction():
    """The gate above has power against a sun in the wrong place: with the sun turned by 90
    degrees (the shadow falls elsewhere) Dial's blocks differ from Cycles' by more than four
    times as much as with the sun where it is, at the same 64 samples."""
    scene = corpus_scenes.box_textured_sky()
    helpers.ensure_registered()
    same = helpers.render_dial(scene, SIZE, SIZE, 64, 11, "path", BOUNCES)  # also sets the resolution
    cycles = cycles_reference.render_cycles(scene, 64, 11, BOUNCES)
    scene.world.node_tree.nodes["Sky Texture"].sun_rotation += math.radians(90.0)
    turned = helpers.render_dial(scene, SIZE, SIZE, 64, 11, "path", BOUNCES)
    bound = cycles_reference.block_means(np.abs(same - cycles), 8).max()
    blocks = cycles_reference.block_means(np.abs(turned - cycles), 8)
    assert blocks.max() > 4.0 * bound, (blocks.max(), bound)


def lambertian_helmet():
    """The helmet with its Principled made Lambertian (Metallic and Roughness unlinked, Metallic
    0, Specular IOR Level 0): its Base Color, Normal Map and Emission Color textures remain,
    on physics Dial and Cycles share."""
    scene = corpus_scenes.damaged_helmet()
    tree = bpy.data.materials["Material_MR"].node_tree
    principled = tree.nodes["Principled BSDF"]
    for name in ("Metallic", "Roughness"):
        for link in list(principled.inputs[name].links):
            tree.links.remove(link)
    principled.inputs["Metallic"].default_value = 0.0
    principled.inputs["Specular IOR Level"].default_value = 0.0
    return scene


def test_the_damaged_helmets_textures_agree_with_cycles_with_path():
    """Model tolerance 1 %: Cycles darkens light on shading normals that a normal map tilts
    away from the geometric one (its bump_shadowing_term, tests/test_textures.py: 3 % at a
    30 degree tilt), which Dial does not model; the helmet's normal map tilts most texels by
    far less. Without it, one block of 64 reached |z| 4.0 with a difference of 0.6 %."""
    scene = lambertian_helmet()
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    name = "DamagedHelmet (Lambertian) under courtyard.exr, path"
    cycles_reference.assert_runs_agree(name, dial_runs, cycles_runs, SIZE, model_tolerance=0.01)
    # The gate has power against a texture dropped: the helmet with Base Color at its socket's
    # grey differs from Cycles' textured helmet by far more than the tolerance.
    tree = bpy.data.materials["Material_MR"].node_tree
    for link in list(tree.nodes["Principled BSDF"].inputs["Base Color"].links):
        tree.links.remove(link)
    plain = helpers.render_dial(scene, SIZE, SIZE, 64, SEEDS[0], "path", BOUNCES)
    blocks = cycles_reference.block_means(np.abs(plain - np.mean(cycles_runs, axis=0)), 8)
    assert blocks.max() > 0.1, blocks.max()


def test_the_alpha_cut_outs_agree_with_cycles_with_path():
    """Cut-outs at three thresholds and a blended panel, seen directly and in the shadows they
    cast on the bed. Model tolerance 1 % for the bed's Normal Map, as for the helmet's."""
    scene = corpus_scenes.alpha_cutouts()
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    cycles_reference.assert_runs_agree("AlphaBlendModeTest, path", dial_runs, cycles_runs, SIZE, model_tolerance=0.01)
    # The gate has power against alpha dropped: the panels made opaque differ from Cycles'
    # cut-outs by far more than the tolerance.
    for material in bpy.data.materials:
        tree = material.node_tree
        for node in tree.nodes:
            if node.bl_idname == "ShaderNodeBsdfPrincipled":
                for link in list(node.inputs["Alpha"].links):
                    tree.links.remove(link)
    opaque = helpers.render_dial(scene, SIZE, SIZE, 64, SEEDS[0], "path", BOUNCES)
    blocks = cycles_reference.block_means(np.abs(opaque - np.mean(cycles_runs, axis=0)), 8)
    assert blocks.max() > 0.1, blocks.max()


def test_the_alpha_cut_outs_agree_with_cycles_with_the_defaults():
    """Shadow rays, VPL paths and gathering's visibility cross the cut-outs too: 16 seeds of
    dial against Cycles, as for the textured box. Model tolerance 0.2 % on the image mean:
    `path` itself is 1.0017 of Cycles there (4 renders of 1024 each, a mean's noise of
    0.005 %; the same without the bed's Normal Map), a difference `path`'s own gate above
    keeps within its block tolerance."""
    scene = corpus_scenes.alpha_cutouts()
    assert_the_defaults_agree("AlphaBlendModeTest, dial", scene, mean_tolerance=0.002)


def test_the_scattered_boxes_agree_with_cycles_with_path():
    """A geometry-nodes scatter of the textured box: exported once with its 150 matrices, and
    the instances' textures, shadows and inter-reflection against Cycles' (Lambertian)."""
    scene = corpus_scenes.scattered_boxes()
    geometry = helpers.export_through_render(scene).geometry
    assert [len(m["transforms"]) for m in geometry.instanced_meshes] == [150]
    assert geometry.triangle_count == 2  # the ground
    dial_runs, cycles_runs = render_pair(scene, "path", 256, 256)
    cycles_reference.assert_runs_agree("scattered BoxTextured, path", dial_runs, cycles_runs, SIZE)


def test_the_scattered_boxes_agree_with_cycles_with_the_defaults():
    """VPL paths, gathering (whose packets test instances ray by ray) and the emitters' world:
    16 seeds of dial against Cycles, as for the textured box."""
    scene = corpus_scenes.scattered_boxes()
    assert_the_defaults_agree("scattered BoxTextured, dial", scene)
