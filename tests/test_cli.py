"""The batch command ``dial render`` as subprocesses (each starts bpy: ~0.5-1 s).

The Cornell box at 40x30, 2 passes is rendered once per output format (module-scoped
fixture); the files are then compared with each other in this process.
"""

import os
import re
import subprocess
import sys

import numpy as np
import pytest

import helpers

CORNELL = os.path.join(helpers.BLEND_DIR, "cornell_box.blend")
DIAL = os.path.join(helpers.VENV_BIN, "dial")
RENDER_ARGS = ["--passes", "2", "--resolution", "40x30", "--seed", "5"]
TIMEOUT = 120


def run(args, command=None):
    command = command or [DIAL]
    return subprocess.run(command + args, capture_output=True, text=True, timeout=TIMEOUT, cwd=helpers.REPO)


@pytest.fixture(scope="module")
def cli_outputs(tmp_path_factory):
    """{extension: (path, CompletedProcess)} for .npy, .exr (dial script) and .png (python -m dial)."""
    out = tmp_path_factory.mktemp("cli")
    results = {}
    for extension, command in ((".npy", None), (".exr", None), (".png", [sys.executable, "-m", "dial"])):
        path = str(out / ("x" + extension))
        results[extension] = (path, run(["render", CORNELL, "--output", path] + RENDER_ARGS, command))
    return results


@pytest.mark.parametrize("extension", [".npy", ".exr", ".png"])
def test_cli_render_succeeds_and_prints_progress(cli_outputs, extension):
    path, proc = cli_outputs[extension]
    assert proc.returncode == 0, proc.stderr
    assert os.path.isfile(path)
    assert f"Dial: wrote {path}" in proc.stdout
    assert "at 40x30" in proc.stdout and "2 passes" in proc.stdout
    # Progress lines "Dial: pass N/2 ..." whenever the pass count rose (fast passes may be
    # folded into one line): increasing, ending at 2/2.
    passes = [int(n) for n in re.findall(r"^Dial: pass (\d+)/2 ", proc.stdout, flags=re.M)]
    assert passes and passes == sorted(set(passes)) and passes[-1] == 2, proc.stdout
    assert "Dial: done: 2 passes" in proc.stdout
    assert "Traceback" not in proc.stderr


def _npy(cli_outputs):
    path, proc = cli_outputs[".npy"]
    assert proc.returncode == 0, proc.stderr
    return np.load(path)


def test_cli_npy_is_float32_top_row_first(cli_outputs):
    image = _npy(cli_outputs)
    assert image.dtype == np.float32 and image.shape == (30, 40, 3)
    assert np.isfinite(image).all() and image.min() >= 0.0
    # The ceiling light (radiance 15) is at the top middle of the frame: the top rows hold
    # the brightest pixels, the bottom rows (floor, blocks) nothing close to it.
    assert image[:3, 16:24].max() > 10.0
    assert image[-10:].max() < 5.0


def test_cli_exr_holds_the_same_linear_values_as_the_npy(cli_outputs):
    image = _npy(cli_outputs)
    path, proc = cli_outputs[".exr"]
    assert proc.returncode == 0, proc.stderr
    exr, info = helpers.load_image_top_first(path)
    assert info["is_float"] and info["size"] == (40, 30)
    # Same seed and pass count: the same render; a 32-bit float EXR is lossless (ZIP).
    np.testing.assert_allclose(exr[..., :3], image, rtol=1e-6, atol=1e-6)


def test_cli_png_is_8bit_through_the_standard_view_transform(cli_outputs):
    image = _npy(cli_outputs)
    path, proc = cli_outputs[".png"]
    assert proc.returncode == 0, proc.stderr
    png, info = helpers.load_image_top_first(path)
    assert not info["is_float"] and info["size"] == (40, 30)
    assert info["depth"] in (24, 32)  # 8 bits per channel
    expected = helpers.srgb_encode(image)  # the sample scenes use view transform Standard, look None
    # 8-bit rounding (0.5/255) plus Blender's render dither (dither_intensity 1 adds noise
    # below 1/255 before quantising): seen at most 1.3/255. 2/255 leaves room, while a
    # missing or wrong transform is off by tens of levels (linear output: ~55/255 median).
    difference = np.abs(png[..., :3] - expected)
    assert np.percentile(difference, 99) <= 1.5 / 255, np.percentile(difference, 99) * 255
    assert difference.max() <= 2.0 / 255, difference.max() * 255
    assert png[:3, 16:24].max() == 1.0  # the light is clipped to white


def test_cli_factory_startup_cube_is_lit(tmp_path):
    path = str(tmp_path / "cube.npy")
    proc = run(["render", "--factory-startup", "--output", path, "--passes", "4", "--resolution", "48x36"])
    assert proc.returncode == 0, proc.stderr
    assert "factory startup" in proc.stdout
    image = np.load(path)
    assert image.shape == (36, 48, 3) and np.isfinite(image).all()
    centre = helpers.region(image, 0.4, 0.6, 0.4, 0.6)
    # The cube in the middle, lit by the default 1000 W point light: ~0.2 (black would be 0).
    assert helpers.luminance(centre) > 0.02, centre


BAD_ARGUMENTS = [
    (["render", "no_such_scene.blend", "--output", "{tmp}/y.png"], "no such file: no_such_scene.blend"),
    (["render", CORNELL, "--output", "{tmp}/y.png", "--resolution", "40by30"], "bad --resolution '40by30'"),
    (["render", CORNELL, "--output", "{tmp}/y.png", "--integrator", "bdpt"], "unknown integrator 'bdpt'"),
]


@pytest.mark.parametrize("args, message", BAD_ARGUMENTS)
def test_cli_bad_arguments_exit_non_zero_with_a_message(tmp_path, args, message):
    proc = run([a.replace("{tmp}", str(tmp_path)) for a in args])
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert not os.path.exists(tmp_path / "y.png")


@pytest.mark.parametrize(
    "args, message",
    BAD_ARGUMENTS
    + [
        (["render", CORNELL, "--output", "{tmp}/y.png", "--resolution", "0x30"], "bad --resolution '0x30'"),
        (["render", CORNELL, "--output", "{tmp}/y.tiff"], "unsupported output"),
        (["render", CORNELL, "--output", "{tmp}/y.png", "--threads", "-2"], "--threads must be between 0 and 1024"),
    ],
)
def test_cli_main_in_process_exits_2_with_a_message(tmp_path, capsys, args, message):
    # The same argument errors through cli.main in this process (no Blender start-up).
    from dial import cli

    with pytest.raises(SystemExit) as info:
        cli.main([a.replace("{tmp}", str(tmp_path)) for a in args])
    assert info.value.code == 2
    assert f"dial: error: {message}" in capsys.readouterr().err


def test_cli_arguments_are_validated_without_blender(tmp_path):
    from dial import cli

    parser = cli.build_parser()
    with pytest.raises(cli.UsageError, match="either FILE.blend or --factory-startup"):
        cli.validate(parser.parse_args(["render", CORNELL, "--factory-startup", "-o", str(tmp_path / "a.png")]))
    with pytest.raises(cli.UsageError, match="no input"):
        cli.validate(parser.parse_args(["render", "-o", str(tmp_path / "a.png")]))
    with pytest.raises(cli.UsageError, match="--passes must be 0 or more"):
        cli.validate(parser.parse_args(["render", CORNELL, "-o", str(tmp_path / "a.png"), "--passes", "-1"]))
    assert cli.parse_resolution(" 640 x 480 ") == (640, 480)
    resolution, output, extension = cli.validate(
        parser.parse_args(["render", CORNELL, "-o", str(tmp_path / "a.EXR"), "--resolution", "8x6"])
    )
    assert resolution == (8, 6) and extension == ".exr" and os.path.isabs(output)
