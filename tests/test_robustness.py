"""Issue 5: bad input through the binding and the add-on, extreme resolutions and memory, and
faults over time (Esc at any stage, many renders in one process, a panic in a worker thread).
docs/robustness.md lists each case with the test that shows it."""

import os
import subprocess
import sys
import time
import types

import bpy
import numpy as np
import pytest

import dial_core
import helpers
from dial import sync
from dial.engine import final, session
from test_binding import CAMERA, lambert, quad_scene

# ---------------------------------------------------------------------------
# The binding: arrays it cannot take


def scene_args(**changes):
    positions, triangles, material_ids, materials = quad_scene()
    args = dict(
        positions=positions, triangles=triangles, material_ids=material_ids, materials=materials, camera=dict(CAMERA)
    )
    args.update(changes)
    return args


def render(scene, width=16, height=12, passes=2, **settings):
    session = dial_core.Session(scene, width, height, max_passes=passes, seed=3, **settings)
    session.start()
    assert session.wait(120)
    return session


@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan])
def test_non_finite_positions_are_refused_naming_the_row(value):
    positions = quad_scene()[0].copy()
    positions[3, 0] = value
    with pytest.raises(dial_core.InvalidSceneError, match="positions holds a non-finite value at row 3"):
        dial_core.Scene(**scene_args(positions=positions))


@pytest.mark.parametrize(
    "triangles, message",
    [
        # Signed indices (as numpy makes them by default): refused by dtype, so -1 never wraps.
        (np.array([[0, 1, 2], [0, 2, -1]], np.int32), "triangles must be a uint32 numpy array, got int32"),
        (np.array([[0, 1, 2], [0, 2, 3]], np.int64), "triangles must be a uint32 numpy array, got int64"),
        (np.array([[0, 1, 2], [0, 2, 3]], np.float32), "triangles must be a uint32 numpy array, got float32"),
        (
            np.array([[0, 1, 2], [0, 2, 0xFFFFFFFF]], np.uint32),
            "triangles[1] = [0, 2, 4294967295] indexes past the 4 positions",
        ),
        (np.array([[0, 1, 2, 3]], np.uint32), "triangles must have shape (N, 3)"),
        (np.array([0, 1, 2], np.uint32), "triangles must have shape (N, 3)"),
    ],
)
def test_bad_index_arrays_are_refused_with_what_was_expected(triangles, message):
    with pytest.raises(dial_core.InvalidSceneError) as info:
        dial_core.Scene(**scene_args(triangles=triangles, material_ids=np.zeros(len(triangles), np.uint32)))
    assert message in str(info.value)


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(material_ids=np.zeros((2, 2), np.uint32)), "material_ids must have shape (N), got [2, 2]"),
        (dict(material_ids=np.zeros(3, np.uint32)), "material_ids has 3 entries for 2 triangles"),
        (dict(positions=np.zeros(12, np.float32)), "positions must have shape (N, 3)"),
        (dict(normals=np.zeros((2, 3), np.float32)), "normals must have shape (N, 3, 3)"),
        (dict(materials="glass"), "materials"),
        (dict(positions=[[0, 0, 0]] * 4), "positions must be a float32 numpy array"),
    ],
)
def test_wrong_shapes_and_types_are_refused(change, message):
    with pytest.raises(dial_core.InvalidSceneError) as info:
        dial_core.Scene(**scene_args(**change))
    assert message in str(info.value)


@pytest.mark.parametrize(
    "change, message",
    [
        (
            dict(lights=[{"type": "point", "power": (1, 1, 1), "location": (0, 0, 1)}]),
            "lights[0] has an unknown key 'location' (it takes: type, radius, soft_falloff, power, position",
        ),
        (dict(camera=dict(CAMERA, focal_length=50.0)), "camera has an unknown key 'focal_length'"),
        (
            dict(materials=[dict(lambert("m", (0.5, 0.5, 0.5)), roughness=0.3)]),
            "material 'm' has an unknown key 'roughness'",
        ),
        (
            dict(
                materials=[
                    {
                        "name": "m",
                        "components": [{"layers": [{"kind": "reflect", "kappa": 0, "color": (1, 1, 1), "colour": 1}]}],
                    }
                ]
            ),
            "material 'm' component 0 layer 0 has an unknown key 'colour'",
        ),
    ],
)
def test_a_misspelt_or_unsupported_key_is_an_error_not_ignored(change, message):
    # A key nothing reads would otherwise be a setting silently dropped (a light at the origin
    # instead of where it was meant to be).
    with pytest.raises(dial_core.InvalidSceneError) as info:
        dial_core.Scene(**scene_args(**change))
    assert message in str(info.value)


def test_non_contiguous_arrays_give_the_same_image_as_contiguous_ones():
    positions, triangles, material_ids, materials = quad_scene()
    # A strided view (every other row of a larger array), a Fortran-ordered copy, and a
    # reversed view: the binding reads them in logical order.
    padded = np.zeros((8, 3), np.float32)
    padded[::2] = positions
    strided = padded[::2]
    fortran = np.asfortranarray(triangles)
    reversed_ids = np.ascontiguousarray(material_ids[::-1])[::-1]
    assert not strided.flags.c_contiguous and not fortran.flags.c_contiguous and not reversed_ids.flags.c_contiguous
    odd = dial_core.Scene(strided, fortran, reversed_ids, materials, camera=CAMERA)
    plain = dial_core.Scene(positions, triangles, material_ids, materials, camera=CAMERA)
    np.testing.assert_array_equal(render(odd).image(), render(plain).image())


def test_empty_arrays_give_a_finite_black_image():
    lights = [{"type": "point", "power": (100.0, 100.0, 100.0), "position": (0.0, -1.0, 1.0)}]
    # Vertices but no triangles, and nothing at all, both with a light that has nothing to light.
    for positions in (quad_scene()[0], np.zeros((0, 3), np.float32)):
        scene = dial_core.Scene(
            positions, np.zeros((0, 3), np.uint32), np.zeros(0, np.uint32), [], camera=CAMERA, lights=lights
        )
        assert scene.triangle_count == 0
        for integrator in ("dial", "path"):
            image = render(scene, integrator=integrator).image()
            assert np.isfinite(image).all() and np.all(image[..., :3] == 0)


def test_ten_million_triangles_build_and_render():
    # A grid of 2237² quads: 10 008 338 triangles filling the view, lit by a point light.
    n = 2237
    xs = np.linspace(-3.0, 3.0, n + 1, dtype=np.float32)
    gx, gz = np.meshgrid(xs, xs + 1.0)
    positions = np.stack([gx.ravel(), np.zeros(gx.size, np.float32), gz.ravel()], axis=1).astype(np.float32)
    corner = (np.arange(n, dtype=np.uint32)[None, :] + (n + 1) * np.arange(n, dtype=np.uint32)[:, None]).ravel()
    triangles = np.concatenate(
        [np.stack([corner, corner + 1, corner + n + 2], 1), np.stack([corner, corner + n + 2, corner + n + 1], 1)]
    )
    del gx, gz, corner
    lights = [{"type": "point", "power": (200.0, 200.0, 200.0), "position": (0.0, -1.0, 1.0)}]
    start = time.monotonic()
    scene = dial_core.Scene(
        positions,
        triangles,
        np.zeros(len(triangles), np.uint32),
        [lambert("grid", (0.5, 0.5, 0.5))],
        camera=CAMERA,
        lights=lights,
    )
    built = time.monotonic() - start
    assert scene.triangle_count == 2 * n * n > 10_000_000
    image = render(scene, 16, 12, passes=1).image()
    assert np.isfinite(image).all() and image[..., :3].min() > 0.0
    print(f"10M triangles: scene built in {built:.1f} s")


# ---------------------------------------------------------------------------
# Resolutions: the smallest, odd ones, 4096², and one that does not fit


@pytest.mark.parametrize("width, height", [(1, 1), (3, 7), (7, 3)])
@pytest.mark.parametrize("integrator", ["dial", "path"])
def test_tiny_and_odd_resolutions_render(width, height, integrator):
    session = render(dial_core.Scene(*quad_scene(), camera=CAMERA), width, height, passes=3, integrator=integrator)
    image = session.image()
    assert image.shape == (height, width, 4) and np.isfinite(image).all() and image.min() >= 0.0
    assert session.stats()["passes"] == 3


MEMORY_PROBE = r"""
import sys, numpy as np, dial_core

def peak_resident():
    # VmHWM, not ru_maxrss: Linux keeps ru_maxrss across exec, so it would be the parent's.
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:"))

sys.path.insert(0, {tests!r})
from test_binding import CAMERA, lambert
size, integrator, passes, mirror = {size}, {integrator!r}, {passes}, {mirror}
# A wall filling the view (an eye vertex in every pixel), lit by a point light; with `mirror`,
# a small mirror behind the camera sends the light back onto the wall (caustics, whose bins
# are built for every eye vertex), and a dark wall behind it faces the first 7 m away, where
# the clamp binds on nearly every connection: nearly every eye vertex's compensation walk
# makes a caustic bin too, the most a pass holds.
positions = [[-100, 0, -100], [100, 0, -100], [100, 0, 100], [-100, 0, 100], [-0.3, -5, 0.7], [0.3, -5, 0.7], [0, -5, 1.3],
             [-100, -7, -100], [100, -7, -100], [100, -7, 100], [-100, -7, 100]]
triangles = [[0, 1, 2], [0, 2, 3]] + ([[4, 5, 6], [7, 9, 8], [7, 10, 9]] if mirror else [])
ids = [0, 0] + ([1, 2, 2] if mirror else [])
shiny = lambert("mirror", (0.9, 0.9, 0.9))
shiny["components"][0]["layers"][0]["kappa"] = 1.0
scene = dial_core.Scene(np.array(positions, np.float32), np.array(triangles, np.uint32), np.array(ids, np.uint32),
                        [lambert("wall", (0.5, 0.5, 0.5)), shiny, lambert("dark", (0.1, 0.1, 0.1))], camera=CAMERA,
                        lights=[dict(type="point", power=(100, 100, 100), position=(0, -2, 1))])
before = peak_resident()
session = dial_core.Session(scene, size, size, integrator=integrator, max_passes=passes)
session.start(); session.wait()
image = session.image()
assert np.isfinite(image).all() and image[..., :3].max() > 0
assert session.stats()["techniques"].get("caustics_ran", False) == (mirror and integrator == "dial"), session.stats()
after = peak_resident()
print(after - before, dial_core.memory_estimate(size, size, integrator, caustics=mirror))
"""


@pytest.mark.parametrize(
    "size, integrator, passes, mirror",
    [(1024, "path", 2, False), (1024, "dial", 2, False), (4096, "dial", 2, False), (2048, "dial", 2, True)],
)
def test_the_memory_estimate_bounds_the_measured_peak(size, integrator, passes, mirror):
    # In a fresh process, so the peak resident size is this render's. Two passes
    # touch both half sums of the film.
    code = MEMORY_PROBE.format(tests=helpers.TESTS, size=size, integrator=integrator, passes=passes, mirror=mirror)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    measured, estimate = (int(v) for v in proc.stdout.split()[-2:])
    print(
        f"{size}² {integrator} (mirror {mirror}): peak {measured / 2**20:.0f} MiB, estimate {estimate / 2**20:.0f} MiB"
    )
    # An upper bound that is not wildly loose: the render never exceeds the estimate, and the
    # estimate is within 2x of what was used (plus 64 MiB for allocator and thread stacks).
    assert measured <= estimate, (
        f"{size}² {integrator}: measured {measured / 2**20:.0f} MiB > estimate {estimate / 2**20:.0f} MiB"
    )
    assert estimate <= 2 * measured + (64 << 20), (
        f"{size}² {integrator}: estimate {estimate / 2**20:.0f} MiB, measured {measured / 2**20:.0f} MiB"
    )


def available_memory():
    with open("/proc/meminfo") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))


def test_a_render_larger_than_the_memory_available_is_refused_before_allocating():
    width, height = 65536, 4096  # 2^28 pixels, the most the settings allow
    estimate = dial_core.memory_estimate(width, height)
    if estimate <= available_memory():
        pytest.skip(f"this machine has more than the {estimate / 2**30:.0f} GiB such a render needs")
    start = time.monotonic()
    with pytest.raises(
        dial_core.InvalidSettingsError, match=r"a 65536x4096 render needs about \d+\.\d GiB .* lower the resolution"
    ):
        dial_core.Session(dial_core.Scene(*quad_scene(), camera=CAMERA), width, height)
    assert time.monotonic() - start < 1.0, "refused after trying to allocate"


def test_a_memory_limit_from_the_environment_is_honoured(monkeypatch):
    monkeypatch.setenv("DIAL_MEMORY_LIMIT_MB", "64")
    with pytest.raises(dial_core.InvalidSettingsError, match="only 0.1 GiB of memory is available"):
        dial_core.Session(dial_core.Scene(*quad_scene(), camera=CAMERA), 1024, 1024)
    dial_core.Session(dial_core.Scene(*quad_scene(), camera=CAMERA), 64, 64)  # 1.3 MiB fits


@pytest.mark.parametrize("value", ["lots", "-5", "1.5", ""])
def test_a_memory_limit_that_is_not_a_number_is_an_error_not_ignored(monkeypatch, value):
    monkeypatch.setenv("DIAL_MEMORY_LIMIT_MB", value)
    with pytest.raises(dial_core.InvalidSettingsError, match="DIAL_MEMORY_LIMIT_MB=.* is not a whole number of MiB"):
        dial_core.Session(dial_core.Scene(*quad_scene(), camera=CAMERA), 64, 64)


# ---------------------------------------------------------------------------
# Faults over time: a panic in a worker thread, many renders, scenes back to back


def test_a_panic_in_a_worker_thread_becomes_an_exception_and_the_next_render_works():
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    session = dial_core.Session(scene, 16, 12, max_passes=10, _panic_at_pass=3)
    session.start()
    with pytest.raises(dial_core.InternalError, match=r"injected fault at pass 3 in thread dial-worker-\d"):
        session.wait(60)
    stats = session.stats()
    assert not stats["running"] and "injected fault" in stats["error"]
    # The three passes before the fault are intact.
    assert stats["passes"] == 3
    image = session.image()
    assert np.isfinite(image).all() and image[6, 8, 0] == pytest.approx(5.0, rel=1e-5)
    # The process and the scene are fine: the same scene renders again.
    again = render(scene, passes=2)
    assert again.stats()["error"] is None and again.image()[6, 8, 0] == pytest.approx(5.0, rel=1e-5)


def two_scenes():
    lit_floor = dial_core.Scene(
        *quad_scene(emission=(0.0, 0.0, 0.0)),
        camera=CAMERA,
        lights=[{"type": "point", "power": (300.0, 200.0, 100.0), "position": (0.3, -1.0, 1.2)}],
    )
    glow = dial_core.Scene(*quad_scene(emission=(2.0, 3.0, 4.0)), camera=CAMERA)
    return lit_floor, glow


def test_two_scenes_rendered_back_to_back_share_no_state():
    a, b = two_scenes()
    first = [render(s, 24, 16, passes=4).image() for s in (a, b)]
    second = [render(s, 24, 16, passes=4).image() for s in (b, a)][::-1]
    # Seeded renders are deterministic: any state carried from one session to the next
    # would show up as a difference.
    for x, y in zip(first, second):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(first[0], first[1])


def resident_mib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def test_twenty_renders_through_the_addon_keep_memory_flat(open_blend):
    scene = open_blend("cornell_box")
    resident = []
    for i in range(20):
        outcome = helpers.render_outcome(scene, 64, 48, passes=2, seed=i % 2, integrator="dial")
        assert np.isfinite(outcome.image).all()
        resident.append(resident_mib())
    # The first renders warm up allocator pools and caches; after that, a leak of even one
    # 64x48 film per render (36 KiB) x 15 would show, but allocator noise of a few MiB may not.
    growth = resident[-1] - resident[4]
    assert growth < 8.0, f"resident memory grew by {growth:.1f} MiB over renders 5-20: {[round(r) for r in resident]}"


# ---------------------------------------------------------------------------
# The add-on: Esc during export, BVH build and a pass; odd scenes; the batch command


class EscAt(helpers.FakeRenderEngine):
    """A fake RenderEngine whose test_break turns True once ``pressed()`` does."""

    def __init__(self, pressed):
        super().__init__(stop_after=1e9)
        self.pressed = pressed
        self.breaks = 0

    def test_break(self):
        self.breaks += 1
        return self.pressed(self)


def render_with(fake, monkeypatch):
    # An interactive render (Esc is only honoured when it can be pressed).
    monkeypatch.setattr(final, "bpy", types.SimpleNamespace(app=types.SimpleNamespace(background=False)))
    start = time.monotonic()
    outcomes = final.render_final(fake, bpy.context.evaluated_depsgraph_get())
    return outcomes.last, time.monotonic() - start


def many_objects_scene(count=40, subdivisions=0):
    scene = helpers.factory_empty_scene()
    helpers.add_camera(location=(0.0, 0.0, 12.0))
    grey = helpers.diffuse_material("Grey")
    for i in range(count):
        obj = helpers.cube(f"Cube {i}", [grey], size=0.3, location=((i % 8) - 3.5, (i // 8) - 2.0, 0.0))
        if subdivisions:
            modifier = obj.modifiers.new("Subdivision", "SUBSURF")
            modifier.levels = modifier.render_levels = subdivisions
    helpers.add_light("Lamp", "POINT", location=(0.0, 0.0, 6.0), energy=2000.0)
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 32, 24, 100
    scene.dial.passes = 0
    scene.dial.time_limit = 0.0
    return scene


def assert_cancelled_cleanly(outcome, fake):
    assert outcome is not None and outcome.cancelled and not outcome.error, outcome and outcome.error
    assert fake.ended and not any("ERROR" in kind for kind, _ in fake.reports), fake.reports
    final = fake.results[0].combined.writes[-1]
    assert final.shape == (24, 32, 4) and np.isfinite(final).all()


def test_esc_during_the_export_stops_before_the_other_objects_are_read(clean_scene, monkeypatch):
    many_objects_scene()
    read = []
    original = sync.mesh._read_local_mesh
    monkeypatch.setattr(sync.mesh, "_read_local_mesh", lambda obj, *rest: read.append(obj.name) or original(obj, *rest))
    fake = EscAt(lambda f: len(read) >= 5)
    outcome, _ = render_with(fake, monkeypatch)
    assert_cancelled_cleanly(outcome, fake)
    assert len(read) == 5, f"{len(read)} of 40 objects were read after Esc"
    assert outcome.passes == 0 and np.all(outcome.image == 0)


def test_esc_during_the_bvh_build_returns_without_waiting_for_it(clean_scene, monkeypatch):
    many_objects_scene(count=8, subdivisions=6)  # 8 x 6 x 4^6 x 2 = 393 216 triangles
    built = []
    original = session.build_core_scene

    def slow_build(data, specular_threshold=0.2):
        built.append("started")
        scene = original(data, specular_threshold)
        time.sleep(3.0)  # stands for the build of a far larger scene
        built.append("done")
        return scene

    monkeypatch.setattr(session, "build_core_scene", slow_build)
    fake = EscAt(lambda f: bool(built))
    outcome, elapsed = render_with(fake, monkeypatch)
    assert_cancelled_cleanly(outcome, fake)
    assert built == ["started"], "render_final waited for the build"
    assert elapsed < 2.5, f"Esc during the build took {elapsed:.1f} s to return"
    # Blender is usable: the next render of the same scene works and is lit.
    monkeypatch.setattr(session, "build_core_scene", original)
    monkeypatch.setattr(final, "bpy", bpy)
    again = helpers.render_outcome(bpy.context.scene, 32, 24, passes=1)
    assert again.passes == 1 and again.image.max() > 0.0


def test_esc_during_a_pass_keeps_the_passes_so_far(clean_scene, monkeypatch):
    many_objects_scene()
    fake = EscAt(lambda f: any("Pass 3" in line for line in f.stats))
    outcome, _ = render_with(fake, monkeypatch)
    assert_cancelled_cleanly(outcome, fake)
    assert outcome.passes >= 3 and outcome.image.max() > 0.0
    np.testing.assert_array_equal(fake.results[0].combined.writes[-1][::-1, :, :3], outcome.image)


def test_an_object_without_material_renders_as_cycles_default_surface(clean_scene):
    helpers.add_camera()
    helpers.quad("Bare", (0.0, 0.0, -4.0), 4.0, 4.0)  # no material slot at all
    helpers.add_light("Lamp", "POINT", location=(0.0, 0.0, 1.0), energy=500.0)
    bare = helpers.render_outcome(bpy.context.scene, 16, 16, passes=4, seed=2, integrator="path").image
    assert np.isfinite(bare).all() and bare.mean() > 0.01
    # The default is Cycles': the same image, sample for sample, as a Principled BSDF left at
    # the node's defaults (grey 0.8, roughness 0.5, a specular layer of IOR 1.5).
    principled = bpy.data.materials.new("Default Principled")
    principled.use_nodes = True
    bpy.data.objects["Bare"].data.materials.append(principled)
    default = helpers.render_outcome(bpy.context.scene, 16, 16, passes=4, seed=2, integrator="path").image
    np.testing.assert_array_equal(bare, default)
    # Not a grey Lambertian surface: the specular layer takes its Fresnel share.
    bpy.data.objects["Bare"].data.materials[0] = helpers.diffuse_material("Grey", (0.8, 0.8, 0.8))
    grey = helpers.render_outcome(bpy.context.scene, 16, 16, passes=4, seed=2, integrator="path").image
    assert not np.array_equal(bare, grey)


def test_a_resolution_dial_cannot_allocate_is_a_report_before_anything_is_allocated(clean_scene, monkeypatch):
    # The memory limit stands in for a machine too small for the render; the check is the
    # same one that refuses 2^28 pixels on this machine (test above). It runs before Blender's
    # render result or Dial's image exist, so the outcome has no image at all.
    monkeypatch.setenv("DIAL_MEMORY_LIMIT_MB", "16")
    scene = helpers.lit_test_scene()
    outcome = helpers.render_outcome(scene, 512, 512, passes=1, allow_error=True)
    assert "needs about" in outcome.error and "lower the resolution" in outcome.error
    assert "the render result" in outcome.error  # Blender's buffers are counted too
    assert outcome.image.size == 0 and outcome.passes == 0


@pytest.mark.parametrize("damage", ["truncated_half", "truncated_95", "header_only", "garbage", "empty"])
def test_the_batch_command_reports_a_damaged_blend_file(tmp_path, damage):
    source = open(os.path.join(helpers.BLEND_DIR, "cornell_box.blend"), "rb").read()
    content = {
        "truncated_half": source[: len(source) // 2],
        "truncated_95": source[: len(source) * 95 // 100],
        "header_only": source[:64],
        "garbage": bytes(range(256)) * 64,
        "empty": b"",
    }[damage]
    path = tmp_path / "damaged.blend"
    path.write_bytes(content)
    proc = subprocess.run(
        [
            os.path.join(helpers.VENV_BIN, "dial"),
            "render",
            str(path),
            "--output",
            str(tmp_path / "y.png"),
            "--passes",
            "1",
            "--resolution",
            "8x8",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert f"dial: error: cannot open {path}" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "y.png").exists()


@pytest.mark.parametrize("energy", [0.0, 1e-30])
def test_a_light_of_zero_or_vanishing_power_changes_nothing(clean_scene, energy):
    # Switching a lamp off by its energy is ordinary use: no warning, and the image is the one
    # without it, to the bit: a lamp of zero power is left out, and one of 1e-30 W (against
    # 500 W) is never the one a light sample picks, and adds nothing float32 can hold.
    scene = helpers.lit_test_scene()
    reference = helpers.render_outcome(scene, 16, 16, passes=2, seed=4).image
    helpers.add_light("Dim", "POINT", location=(1.0, 0.0, -1.0), energy=energy)
    outcome = helpers.render_outcome(scene, 16, 16, passes=2, seed=4)
    assert not outcome.warnings and np.isfinite(outcome.image).all()
    np.testing.assert_array_equal(outcome.image, reference)
