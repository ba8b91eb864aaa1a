"""The dial integrator as the add-on's default: its settings, the Light Transport panel,
render passes per technique (F12 and ``dial render``) and the stats line.

Renders are tiny (40x30 or less, a few passes). The CLI runs (subprocesses, ~1 s each)
render cornell_spheres once per output format (module-scoped fixture): its mirror and glass
spheres give the specular gathering pass something to hold, its ceiling light the direct one.
"""

import os
import re
import struct
import subprocess
import types
import zlib

import bpy
import numpy as np
import pytest

import dial
from dial import cli, properties
from dial.engine import result, session
from dial.engine.settings import RenderSettings
from dial.engine.stats import console_progress_line, stats_line

import helpers
from helpers import render_outcome

SPHERES = os.path.join(helpers.BLEND_DIR, "cornell_spheres.blend")
DIAL = os.path.join(helpers.VENV_BIN, "dial")
TIMEOUT = 120
TECHNIQUES = ("direct", "vpl", "specular", "caustic")
PASS_NAMES = ("Dial Direct", "Dial VPL", "Dial Specular Gathering", "Dial Caustic")
# The paper's settings where it gives them; bias compensation and indirect caustics are on,
# the clamp distance 0.2 and 16 interleaved VPL sets, by Dial's choice (docs/benchmarks.md).
DEFAULTS = dict(
    vpl_paths=16,
    vpl_sets=16,
    photons_per_pixel=1.5,
    caustic_radius_alpha=0.95,
    clamp_distance=0.2,
    bias_compensation=True,
    culling=True,
    projection_maps=True,
    indirect_caustic_depth=12,
    next_event_direct=True,
)

# The technique images sum to the combined one up to float32 rounding only: the core adds
# every contribution to the combined buffer and to its technique's buffer, and the parts are
# averaged over the passes separately, so the sum is taken in another order (a few ulps,
# ~1e-7 relative, per addition). 1e-4 relative leaves ~100x headroom at a few passes, while a
# missing, doubled or flipped part is off by O(1); 1e-5 absolute covers pixels near zero,
# where a purely relative bound would judge rounding noise of the larger parts.
SUM_RTOL, SUM_ATOL = 1e-4, 1e-5


def run(args):
    return subprocess.run([DIAL] + args, capture_output=True, text=True, timeout=TIMEOUT, cwd=helpers.REPO)


# ---------------------------------------------------------------------------
# The default integrator and its settings


def test_a_new_scene_uses_the_auto_integrator_with_the_papers_defaults(clean_scene):
    settings = clean_scene.dial
    assert settings.integrator == "auto"
    assert properties.INTEGRATOR_IDS[0] == "auto" and {"dial", "path"} <= set(properties.INTEGRATOR_IDS)
    names = {item.identifier: item.name for item in settings.bl_rna.properties["integrator"].enum_items}
    assert names == {"auto": "Auto", "dial": "Dial (progressive point-light GI)", "path": "Path Tracing (reference)"}
    for key, value in DEFAULTS.items():
        assert getattr(settings, key) == pytest.approx(value), key
    assert settings.technique_passes is False
    assert RenderSettings().integrator == "auto"
    tooltip = settings.bl_rna.properties["clamp_distance"].description
    assert "fraction of the scene size" in tooltip
    assert "sum is the Combined pass" in settings.bl_rna.properties["technique_passes"].description


def test_files_that_chose_path_keep_it(clean_scene):
    # A .blend stores an enum as its number: "path" keeps the 0 it had before "dial" existed,
    # so a file saved with path before this change still opens with path.
    clean_scene.dial.integrator = "path"
    assert clean_scene.dial["integrator"] == 0
    clean_scene.dial.integrator = "dial"
    assert clean_scene.dial["integrator"] == 1


def test_cli_integrator_defaults_to_the_files_which_is_dial():
    args = cli.build_parser().parse_args(["render", SPHERES, "-o", "x.npy"])
    assert args.integrator is None  # keep the file's, like every other option
    for name in cli.scene_options():
        assert getattr(args, name) is None


class _RecordingSession:
    """Stands in for dial_core.Session: records the arguments, renders with the real one."""

    calls = []

    def __new__(cls, *args, **kwargs):
        cls.calls.append(kwargs)
        return cls.real(*args, **kwargs)


@pytest.fixture
def recorded_sessions(monkeypatch):
    import dial_core

    _RecordingSession.calls = []
    _RecordingSession.real = dial_core.Session
    monkeypatch.setattr(dial_core, "Session", _RecordingSession)
    return _RecordingSession.calls


def test_the_papers_defaults_reach_the_session(clean_scene, recorded_sessions):
    scene = helpers.lit_test_scene()
    render_outcome(scene, 8, 8, passes=1)
    (kwargs,) = recorded_sessions
    assert kwargs["integrator"] == "auto"
    for key, value in DEFAULTS.items():
        assert kwargs[key] == pytest.approx(value), key
    assert kwargs["technique_passes"] is False


def test_changed_settings_reach_the_session(clean_scene, recorded_sessions):
    scene = helpers.lit_test_scene()
    changed = dict(
        vpl_paths=7,
        vpl_sets=5,
        photons_per_pixel=2.25,
        caustic_radius_alpha=0.8,
        clamp_distance=0.05,
        bias_compensation=False,
        culling=False,
        projection_maps=False,
        indirect_caustic_depth=2,
    )
    for key, value in changed.items():
        setattr(scene.dial, key, value)
    scene.dial.technique_passes = True
    outcome = render_outcome(scene, 8, 8, passes=1)
    kwargs = recorded_sessions[-1]
    for key, value in changed.items():
        assert kwargs[key] == pytest.approx(value), key
    assert kwargs["technique_passes"] is True
    assert set(outcome.techniques) == set(TECHNIQUES)
    assert not outcome.stats["techniques"]["bias_compensation_ran"]  # the core did what it was told

    # The path integrator has no techniques: no technique passes asked for, whatever the toggle.
    render_outcome(scene, 8, 8, passes=1, integrator="path")
    assert recorded_sessions[-1]["integrator"] == "path"
    assert recorded_sessions[-1]["technique_passes"] is False
    assert RenderSettings.from_scene(scene).technique_passes is False


def test_cli_options_set_the_scene_settings(clean_scene):
    args = cli.build_parser().parse_args(
        [
            "render",
            SPHERES,
            "-o",
            "x.npy",
            "--vpl-paths",
            "5",
            "--photons-per-pixel",
            "0",
            "--clamp-distance",
            "0.1",
            "--caustic-radius-alpha",
            "0.7",
            "--no-bias-compensation",
            "--no-culling",
            "--no-projection-maps",
            "--technique-passes",
            "--indirect-caustics",
            "3",
        ]
    )
    cli.apply_overrides(clean_scene, args, None)
    settings = clean_scene.dial
    assert (settings.vpl_paths, settings.photons_per_pixel) == (5, 0)
    assert settings.clamp_distance == pytest.approx(0.1)
    assert settings.caustic_radius_alpha == pytest.approx(0.7)
    assert not settings.bias_compensation and not settings.culling and not settings.projection_maps
    assert settings.technique_passes and settings.indirect_caustic_depth == 3
    args = cli.build_parser().parse_args(["render", SPHERES, "-o", "x.npy", "--specular-threshold", "0.5"])
    cli.apply_overrides(clean_scene, args, None)
    assert settings.specular_threshold == pytest.approx(0.5)
    assert RenderSettings.from_scene(clean_scene).specular_threshold == pytest.approx(0.5)
    cli.apply_overrides(
        clean_scene,
        cli.build_parser().parse_args(["render", SPHERES, "-o", "x.npy", "--culling", "--no-technique-passes"]),
        None,
    )
    assert settings.culling and not settings.technique_passes and settings.vpl_paths == 5


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--vpl-paths", "-1"], "--vpl-paths must be between 0 and 1048576"),
        (["--photons-per-pixel", "-1"], "--photons-per-pixel must be"),
        (["--clamp-distance", "-0.5"], "--clamp-distance must be 0 or more"),
        (["--clamp-distance", "nan"], "--clamp-distance must be a finite number"),
        (["--technique-passes", "--integrator", "path"], "--technique-passes needs the dial integrator"),
    ],
)
def test_cli_rejects_bad_light_transport_options(tmp_path, capsys, extra, message):
    with pytest.raises(SystemExit) as info:
        cli.main(["render", SPHERES, "--output", str(tmp_path / "y.npy")] + extra)
    assert info.value.code == 2
    assert f"dial: error: {message}" in capsys.readouterr().err


def test_cli_technique_passes_need_a_multi_image_output(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["render", SPHERES, "--output", str(tmp_path / "y.png"), "--technique-passes"])
    assert info.value.code == 2
    assert "--technique-passes needs .npy or .exr output" in capsys.readouterr().err


# ---------------------------------------------------------------------------
# Panels


class _Layout:
    """Records what a panel's draw() puts in its layout."""

    def __init__(self, log):
        self.log = log
        self.active = self.enabled = True
        self.use_property_split = self.use_property_decorate = False

    def column(self, **_kwargs):
        return _Layout(self.log)

    row = column

    def prop(self, data, name, **_kwargs):
        self.log.append(("prop", name, self.active))

    def label(self, text="", **_kwargs):
        self.log.append(("label", text, self.active))

    def separator(self, **_kwargs):
        pass


def _draw(panel, scene):
    log = []
    panel.draw(types.SimpleNamespace(layout=_Layout(log)), types.SimpleNamespace(scene=scene, engine="DIAL"))
    return log


def test_light_transport_panel_is_registered_and_shows_the_settings(clean_scene):
    panel = bpy.types.RENDER_PT_dial_light_transport
    assert panel.bl_context == "render" and panel.is_registered
    context = types.SimpleNamespace(engine="DIAL", scene=clean_scene)
    assert panel.poll(context)
    clean_scene.dial.integrator = "path"
    assert not panel.poll(context)  # shown only for the dial integrator
    assert not panel.poll(types.SimpleNamespace(engine="CYCLES", scene=clean_scene))
    clean_scene.dial.integrator = "dial"

    log = _draw(panel, clean_scene)
    shown = {name for kind, name, _active in log if kind == "prop"}
    assert shown == set(DEFAULTS) | {"specular_threshold"}


def test_view_layer_panel_toggles_the_technique_passes(clean_scene):
    panel = bpy.types.VIEWLAYER_PT_dial_passes
    assert panel.bl_context == "view_layer" and panel.is_registered
    assert ("prop", "technique_passes", True) in _draw(panel, clean_scene)
    clean_scene.dial.integrator = "path"
    assert ("prop", "technique_passes", False) in _draw(panel, clean_scene)  # greyed out


# ---------------------------------------------------------------------------
# Render passes per technique


class _PassRegistry:
    def __init__(self):
        self.passes = []

    def register_pass(self, scene, view_layer, name, channels, chan_id, kind):
        self.passes.append((name, channels, chan_id, kind))


def _registered(scene):
    registry = _PassRegistry()
    dial.DialRenderEngine.update_render_passes(registry, scene, scene.view_layers[0])
    return registry.passes


def test_update_render_passes_registers_the_four_technique_passes(clean_scene):
    combined = ("Combined", 4, "RGBA", "COLOR")
    assert _registered(clean_scene) == [combined]  # off by default
    clean_scene.dial.technique_passes = True
    assert _registered(clean_scene) == [combined] + [(name, 3, "RGB", "COLOR") for name in PASS_NAMES]
    clean_scene.dial.integrator = "path"
    assert _registered(clean_scene) == [combined]


def test_the_toggle_updates_the_compositor_sockets(clean_scene):
    # The property's update asks Blender to query the passes again: the Render Layers node
    # of the scene's compositor shows them.
    tree = bpy.data.node_groups.new("Compositing", "CompositorNodeTree")
    clean_scene.compositing_node_group = tree  # Blender 5.0: Render Layers nodes here are kept up to date
    node = tree.nodes.new("CompositorNodeRLayers")
    node.scene = clean_scene

    def sockets():
        return {output.name for output in node.outputs if output.enabled}

    clean_scene.dial.technique_passes = False
    assert "Image" in sockets() and not set(PASS_NAMES) & sockets()
    clean_scene.dial.technique_passes = True
    assert set(PASS_NAMES) <= sockets() and "Image" in sockets()


def test_technique_passes_are_written_into_blenders_render_result(clean_scene, monkeypatch):
    written = []
    original = result.write_render_result

    def spy(render_result, rgb, alpha=None, techniques=None):
        written.append(([(p.name, p.channels) for p in render_result.layers[0].passes], dict(techniques or {})))
        return original(render_result, rgb, alpha, techniques)

    monkeypatch.setattr(result, "write_render_result", spy)
    scene = helpers.lit_test_scene()
    scene.dial.technique_passes = True
    outcome = render_outcome(scene, 12, 8, passes=2)
    ((passes, techniques),) = written
    # Blender made the passes update_render_passes registered; the engine filled them.
    assert passes == [("Combined", 4)] + [(name, 3) for name in PASS_NAMES]
    assert set(techniques) == set(TECHNIQUES)
    total = sum(techniques[name] for name in TECHNIQUES)
    np.testing.assert_allclose(total, outcome.image, rtol=SUM_RTOL, atol=SUM_ATOL)
    assert techniques["vpl"].max() > 0.0  # the grey wall is lit through the VPLs


def test_write_render_result_flips_technique_passes_like_combined():
    width, height = 3, 2
    rgb = np.arange(height * width * 3, dtype=np.float32).reshape(height, width, 3)
    recorded = {}

    class Pass:
        def __init__(self, name, channels):
            self.name, self.channels, self.rect = name, channels, self

        def foreach_set(self, values):
            recorded[self.name] = np.array(values).reshape(height, width, self.channels)

    passes = {"Combined": Pass("Combined", 4), "Dial VPL": Pass("Dial VPL", 3)}
    render_result = types.SimpleNamespace(
        resolution_x=width, resolution_y=height, layers=[types.SimpleNamespace(passes=passes)]
    )
    result.write_render_result(
        render_result, rgb, techniques={"vpl": 2 * rgb, "direct": rgb}
    )  # no Dial Direct pass: skipped
    np.testing.assert_array_equal(recorded["Combined"][::-1, :, :3], rgb)
    np.testing.assert_array_equal(recorded["Dial VPL"][::-1], 2 * rgb)
    assert set(recorded) == {"Combined", "Dial VPL"}


# ---------------------------------------------------------------------------
# ``dial render --technique-passes``


@pytest.fixture(scope="module")
def cli_passes(tmp_path_factory):
    """{extension: (path, CompletedProcess)}: cornell_spheres with technique passes, same seed."""
    out = tmp_path_factory.mktemp("dial_cli")
    results = {}
    for extension in (".npy", ".exr"):
        path = str(out / ("spheres" + extension))
        args = [
            "render",
            SPHERES,
            "-o",
            path,
            "--passes",
            "3",
            "--resolution",
            "40x30",
            "--seed",
            "2",
            "--technique-passes",
        ]
        results[extension] = (path, run(args))
    return results


def _npy_passes(cli_passes):
    path, proc = cli_passes[".npy"]
    assert proc.returncode == 0, proc.stderr
    combined = np.load(path)
    parts = {name: np.load(cli.technique_path(path, name)) for name in TECHNIQUES}
    return path, proc, combined, parts


def test_cli_default_integrator_is_auto_and_progress_shows_technique_shares(cli_passes):
    _path, proc, _combined, _parts = _npy_passes(cli_passes)
    assert "integrator auto" in proc.stdout and "technique passes" in proc.stdout
    # Auto takes dial for the technique passes, and says so.
    assert "auto: dial: technique passes" in proc.stdout
    # "Dial: pass 3/3 ... | caustic 62% VPL 20% bias comp. 9% eye 1% | 23 VPLs": eye paths, VPLs
    # and bias compensation (on by default) always run, caustics because the scene has glass.
    last = re.findall(r"^Dial: pass 3/3 .*$", proc.stdout, flags=re.M)[-1]
    shares = re.search(r"\| ((?:(?:VPL|eye|caustic|bias comp\.) \d+% ?)+)\| \d+ VPLs$", last)
    named = set(re.findall(r"(VPL|eye|caustic|bias comp\.) \d+%", shares.group(1))) if shares else set()
    assert {"VPL", "eye", "caustic", "bias comp."} == named, last


def test_cli_npy_technique_passes_exist_and_sum_to_the_combined_image(cli_passes):
    path, proc, combined, parts = _npy_passes(cli_passes)
    for name in TECHNIQUES:
        part_path = cli.technique_path(path, name)
        assert part_path == path[: -len(".npy")] + f".{name}.npy"
        assert f"Dial: wrote {part_path}" in proc.stdout
        part = parts[name]
        assert part.dtype == np.float32 and part.shape == combined.shape == (30, 40, 3)
        assert np.isfinite(part).all() and part.min() >= 0.0, name
    total = sum(parts[name] for name in TECHNIQUES)
    np.testing.assert_allclose(total, combined, rtol=SUM_RTOL, atol=SUM_ATOL)
    # Each part holds its own light: the ceiling light (~15) seen directly is in Direct, the
    # walls are lit through the VPLs, the mirror and glass spheres show specular gathering.
    # Around the lamp's edge the top rows also show the ceiling 2 cm above its emitting back
    # (~11 where the lamp fills its view), which is VPL light: 1 to 2 there when
    # converged (256 passes), but a single pass may give one such pixel 11, so the mean is compared.
    lamp = (slice(0, 3), slice(16, 24))
    assert parts["direct"][lamp].max() > 10.0 and parts["vpl"][lamp].mean() < 0.5 * parts["direct"][lamp].mean()
    assert parts["vpl"].mean() > 0.05 and parts["specular"].max() > 0.1


def read_exr(path):
    """{channel name: float32 (H, W), top row first} of a scanline EXR, one- or multi-part,
    NONE / ZIPS / ZIP compression, HALF / FLOAT channels: what Blender writes here."""
    data = open(path, "rb").read()
    assert data[:4] == b"v/1\x01", "not an OpenEXR file"
    multipart = bool(struct.unpack_from("<I", data, 4)[0] & 0x1000)
    position, headers = 8, []
    while True:
        attributes = {}
        while True:
            end = data.index(b"\0", position)
            name = data[position:end].decode()
            position = end + 1
            if not name:
                break
            end = data.index(b"\0", position)
            size = struct.unpack_from("<i", data, end + 1)[0]
            attributes[name] = data[end + 5 : end + 5 + size]
            position = end + 5 + size
        headers.append(attributes)
        if not multipart or data[position] == 0:
            break
    position += 1 if multipart else 0
    parts = []
    for header in headers:
        x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"])
        compression = header["compression"][0]
        lines = {0: 1, 2: 1, 3: 16}[compression]
        chunks = (y1 - y0 + lines) // lines
        offsets = struct.unpack_from(f"<{chunks}Q", data, position)
        position += 8 * chunks
        raw, channels, k = header["channels"], [], 0
        while raw[k] != 0:
            end = raw.index(b"\0", k)
            channels.append(
                (raw[k:end].decode(), np.float16 if struct.unpack_from("<i", raw, end + 1)[0] == 1 else np.float32)
            )
            k = end + 17
        parts.append((x1 - x0 + 1, y0, y1, compression, lines, offsets, channels))
    planes = {}
    for width, y0, y1, compression, lines, offsets, channels in parts:
        part = {name: np.zeros((y1 - y0 + 1, width), np.float32) for name, _type in channels}
        for offset in offsets:
            offset += 4 if multipart else 0  # the part number
            y, size = struct.unpack_from("<ii", data, offset)
            block = data[offset + 8 : offset + 8 + size]
            rows = min(lines, y1 - y + 1)
            if compression and size < sum(width * rows * np.dtype(t).itemsize for _n, t in channels):
                b = np.frombuffer(zlib.decompress(block), np.uint8).astype(np.int64)
                b = (np.cumsum(np.concatenate([b[:1], b[1:] - 128])) & 0xFF).astype(np.uint8)  # predictor
                half = (b.size + 1) // 2
                interleaved = np.empty_like(b)
                interleaved[0::2], interleaved[1::2] = b[:half], b[half:]
                block = interleaved.tobytes()
            at = 0
            for row in range(rows):
                for name, kind in channels:
                    n = width * np.dtype(kind).itemsize
                    part[name][y - y0 + row] = np.frombuffer(block[at : at + n], kind)
                    at += n
        planes.update(part)
    return planes


def test_cli_exr_is_multilayer_with_the_technique_passes(cli_passes):
    _npy_path, _proc, combined, parts = _npy_passes(cli_passes)
    path, proc = cli_passes[".exr"]
    assert proc.returncode == 0, proc.stderr
    assert f"Dial: wrote {path}" in proc.stdout
    assert not any(os.path.exists(cli.technique_path(path, name)) for name in TECHNIQUES)  # all in the one file
    channels = read_exr(path)
    layers = {name.rsplit(".", 1)[0] for name in channels}
    assert layers == {"ViewLayer.Combined"} | {f"ViewLayer.{name}" for name in PASS_NAMES}, sorted(layers)

    def layer(name):
        return np.stack([channels[f"ViewLayer.{name}.{c}"] for c in "RGB"], axis=-1)

    # Same seed and passes as the .npy run; 32-bit float, lossless: the same values.
    np.testing.assert_allclose(layer("Combined"), combined, rtol=1e-6, atol=1e-6)
    for name, pass_name in zip(TECHNIQUES, PASS_NAMES):
        np.testing.assert_allclose(layer(pass_name), parts[name], rtol=1e-6, atol=1e-6, err_msg=pass_name)


# ---------------------------------------------------------------------------
# The stats line


def _stats(**techniques):
    times = dict(
        eye_paths=0.0,
        vpl=0.0,
        caustic=0.0,
        bias_compensation=0.0,
        caustics_ran=False,
        spectral_ran=False,
        bias_compensation_ran=False,
    )
    times.update(techniques)
    return {
        "passes": 3,
        "seconds_per_pass": 0.12,
        "rays_per_second": 4.1e6,
        "techniques": times,
        "vpls_kept_per_pass": 9.2,
    }


def test_stats_line_lists_the_share_of_each_technique_that_ran():
    stats = _stats(
        eye_paths=0.12, vpl=0.61, caustic=0.22, bias_compensation=0.05, caustics_ran=True, bias_compensation_ran=True
    )
    assert stats_line(stats, 64) == (
        "Dial | Pass 3/64 | 0.12 s/pass | 4.1 M rays/s | VPL 61% caustic 22% eye 12% bias comp. 5% | 9 VPLs"
    )
    # Caustics and bias compensation that did not run are not listed (their clocks still tick).
    stats = _stats(eye_paths=0.2, vpl=0.6, caustic=1e-7, bias_compensation=0.2)
    assert stats_line(stats, 0).endswith("| VPL 75% eye 25% | 9 VPLs")
    assert console_progress_line(stats, 8).endswith("Mrays/s | VPL 75% eye 25% | 9 VPLs")


def test_stats_line_of_the_path_integrator_has_no_techniques(clean_scene):
    scene = helpers.lit_test_scene()
    outcome = render_outcome(scene, 8, 8, passes=2, integrator="path")
    line = stats_line(outcome.stats, 2)
    # Two passes give each half-image one: the noise estimate is shown from then on.
    assert re.fullmatch(r"Dial \| Pass 2/2 \| [\d.]+ s/pass \| [\d.]+ M rays/s \| noise [\d.]+e[-+]\d+", line), line


def test_stats_line_of_a_dial_render_has_the_technique_shares(clean_scene):
    scene = helpers.lit_test_scene()
    outcome = render_outcome(scene, 8, 8, passes=2, integrator="dial")
    line = stats_line(outcome.stats, 2)
    assert re.fullmatch(
        r"Dial \| Pass 2/2 \| [\d.]+ s/pass \| [\d.]+ M rays/s \| noise [\d.]+e[-+]\d+ \| "
        r"(VPL|eye|bias comp\.) \d+% (VPL|eye|bias comp\.) \d+% (VPL|eye|bias comp\.) \d+% \| \d+ VPLs",
        line,
    ), line


@pytest.mark.parametrize(
    "name, chosen",
    [
        ("floor_contact", "path: lit directly"),
        ("cornell_box", "dial: interreflection"),
        ("caustic", "dial: mirror or smooth glass"),
    ],
)
def test_stats_line_says_what_auto_chose(open_blend, name, chosen):
    scene = open_blend(name)
    outcome = render_outcome(scene, 16, 16, passes=1)
    line = stats_line(outcome.stats, 1)
    assert f"| auto: {chosen}" in line, line
    assert ("VPLs" in line) == chosen.startswith("dial"), line


def test_a_noise_target_stops_the_render_there(clean_scene):
    scene = helpers.lit_test_scene()
    args = cli.build_parser().parse_args(["render", SPHERES, "-o", "x.npy", "--noise-target", "0.02", "--passes", "0"])
    cli.apply_overrides(scene, args, None)
    settings = RenderSettings.from_scene(scene)
    assert settings.noise_target == pytest.approx(0.02) and settings.passes == 0 and settings.has_halt_condition()
    outcome = session.render_scene(bpy.context.evaluated_depsgraph_get(), settings, 16, 16)
    # The core stops after the first pass (from the eighth) whose estimate is at or below it.
    assert outcome.stats["noise"] <= 0.02 and outcome.passes >= 8, outcome.stats
    assert "noise" in console_progress_line(outcome.stats, 0)
