"""Cycles, which ships inside bpy, as the independent cross-check of Dial's physics.

`render_cycles` renders the open scene with Cycles set up for a fair side-by-side (the
settings of ../shared/design/blender-notes.md: CPU, fixed samples, no adaptive sampling, no
denoising, a one-pixel box filter, no clamping, caustics on, no glossy filter, the same bounce
limits as Dial, Standard view) and returns linear float32 H×W×3, top row first.

`block_z_scores` compares two renders on block means. Each renderer is run twice with
independent seeds; the per-pixel difference of the two runs estimates that pixel's noise
variance (E[(x1-x2)²]/2 = σ²), and a block mean of n pixels averaged over both runs has
variance Σσ²/(2n²). Block means are sensitive to bias (a constant offset adds up over the
block) while the noise shrinks by √n, so a z-score per block is the test.
"""

import os
import tempfile
import time

import bpy
import numpy as np


def configure_cycles(scene, samples, seed, bounces, threads=2):
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    for name in (
        "max_bounces",
        "diffuse_bounces",
        "glossy_bounces",
        "transmission_bounces",
        "transparent_max_bounces",
        "volume_bounces",
    ):
        setattr(c, name, bounces)
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.caustics_reflective = True
    c.caustics_refractive = True
    c.blur_glossy = 0.0
    c.seed = seed
    c.use_animated_seed = False
    if hasattr(c, "use_light_tree"):
        c.use_light_tree = True
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0


def render_cycles(scene, samples, seed, bounces, threads=2, rgba=False, view_suffix=""):
    """Renders with Cycles and returns linear RGB, float32 (H, W, 3), top row first (RGBA with
    ``rgba``; one view of a multiview render with ``view_suffix``)."""
    return render_cycles_timed(scene, samples, seed, bounces, threads, rgba, view_suffix)[0]


def render_cycles_timed(scene, samples, seed, bounces, threads=2, rgba=False, view_suffix=""):
    """`render_cycles` and the wall time of the render itself (not of reading it back).

    ``rgba``: keep the alpha channel (H, W, 4). ``view_suffix``: with multiview, the view whose
    file to read ("_L", "_R": Blender writes one file per view)."""
    configure_cycles(scene, samples, seed, bounces, threads)
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGBA" if rgba else "RGB"
    with tempfile.TemporaryDirectory() as tmp:
        scene.render.filepath = os.path.join(tmp, "cycles.exr")
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds = time.perf_counter() - start
        image = bpy.data.images.load(os.path.join(tmp, f"cycles{view_suffix}.exr"))
        try:
            w, h = image.size
            pixels = np.empty(w * h * 4, np.float32)
            image.pixels.foreach_get(pixels)
        finally:
            bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[::-1, :, : 4 if rgba else 3].copy(), seconds


def block_means(image, block):
    h, w, c = image.shape
    hb, wb = h // block, w // block
    return image[: hb * block, : wb * block].reshape(hb, block, wb, block, c).mean(axis=(1, 3))


def block_noise_variance(run_a, run_b, block):
    """Variance of a block mean of the average of the two runs, from their per-pixel difference."""
    sigma2 = 0.5 * (run_a - run_b) ** 2  # per-pixel noise variance of one run
    n = block * block
    return block_means(sigma2, block) / n / 2.0


def block_z_scores(dial_runs, cycles_runs, block):
    """z-scores of the block-mean differences, per block and channel."""
    dial_mean = block_means(0.5 * (dial_runs[0] + dial_runs[1]), block)
    cycles_mean = block_means(0.5 * (cycles_runs[0] + cycles_runs[1]), block)
    var = block_noise_variance(*dial_runs, block) + block_noise_variance(*cycles_runs, block)
    return (dial_mean - cycles_mean) / np.sqrt(np.maximum(var, 1e-12)), dial_mean, cycles_mean
