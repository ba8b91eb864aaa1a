"""Shared helpers of the headless-bpy add-on tests (also used by test_cycles.py).

    open_blend(name)                 -> bpy scene of blend_scenes/NAME.blend
    render_dial(scene, w, h, passes, seed, integrator="path", max_bounces=12)
                                     -> float32 (H, W, 3) linear RGB, top row first
    render_outcome(...)              -> the engine's RenderOutcome (image, passes, warnings, error)
    render_outcomes(...)             -> every view's RenderOutcome, keyed by (view layer, view)
    export_through_render(scene)     -> the SceneData the add-on built during a real render

Every render goes through the add-on's real path: ``bpy.ops.render.render()`` with the
render engine DIAL, which calls ``DialRenderEngine.render`` -> ``engine.final.render_final``;
in background mode Blender's Render Result has no readable pixels, so the image is taken
from the outcomes recorded by ``dial.engine.outcome.record_outcomes`` (as the CLI does).
"""

import os
import sys
import time
import types

import bpy  # first: mathutils comes with it

import numpy as np

import dial
from dial import sync
from dial.engine.outcome import record_outcomes

TESTS = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(TESTS)
BLEND_DIR = os.path.join(REPO, "blend_scenes")
SCENE_NAMES = (
    "cornell_box",
    "cornell_spheres",
    "caustic",
    "roughness_spheres",
    "depth_of_field",
    "lights_room",
    "prism",
    "lamp_in_glass",
    "floor_contact",
    "closed_room",
    "roughness_sweep",
)
VENV_BIN = os.path.dirname(sys.executable)


def ensure_registered():
    if not dial.is_registered():
        dial.register()


# ---------------------------------------------------------------------------
# Scenes


def open_blend(name):
    """Open blend_scenes/NAME.blend (NAME with or without .blend); returns its active scene."""
    ensure_registered()  # before loading, so Blender knows the file's render engine
    filename = name if name.endswith(".blend") else name + ".blend"
    path = filename if os.path.isabs(filename) else os.path.join(BLEND_DIR, filename)
    bpy.ops.wm.open_mainfile(filepath=path)
    ensure_registered()
    return bpy.context.scene


def factory_empty_scene():
    """Blender's factory settings with an empty scene, render engine DIAL."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ensure_registered()
    scene = bpy.context.scene
    scene.render.engine = "DIAL"
    return scene


def factory_startup_scene():
    """Blender's factory startup file (cube, point light, camera), render engine DIAL."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    ensure_registered()
    scene = bpy.context.scene
    scene.render.engine = "DIAL"
    return scene


# ---------------------------------------------------------------------------
# Rendering through the add-on


class RenderFailed(AssertionError):
    pass


def configure_dial(scene, width, height, passes, seed=0, integrator="path", max_bounces=12, time_limit=0.0):
    scene.render.engine = "DIAL"
    scene.render.resolution_x = int(width)
    scene.render.resolution_y = int(height)
    scene.render.resolution_percentage = 100
    dial_settings = scene.dial
    dial_settings.passes = int(passes)
    dial_settings.time_limit = float(time_limit)
    dial_settings.seed = int(seed)
    dial_settings.integrator = integrator
    dial_settings.max_bounces = int(max_bounces)


def render_outcome(scene, *args, **kwargs):
    """Render ``scene`` with bpy.ops.render.render (engine DIAL); returns the engine's RenderOutcome
    (of the view layer rendered last, its first view). Arguments as render_outcomes."""
    return render_outcomes(scene, *args, **kwargs).last


def render_outcomes(
    scene,
    width=None,
    height=None,
    passes=None,
    seed=None,
    integrator=None,
    max_bounces=None,
    write_still=False,
    allow_error=False,
):
    """Render ``scene`` with bpy.ops.render.render (engine DIAL); returns the engine's outcomes
    (RenderOutcomes: every view of every view layer, keyed by (view layer, view)).

    Arguments left at None keep the scene's own settings. Raises RenderFailed when the
    engine did not run or reported an error (unless ``allow_error``).
    """
    scene.render.engine = "DIAL"
    if width is not None:
        scene.render.resolution_x = int(width)
        scene.render.resolution_percentage = 100
    if height is not None:
        scene.render.resolution_y = int(height)
        scene.render.resolution_percentage = 100
    if passes is not None:
        scene.dial.passes = int(passes)
        scene.dial.time_limit = 0.0
    if seed is not None:
        scene.dial.seed = int(seed)
    if integrator is not None:
        scene.dial.integrator = integrator
    if max_bounces is not None:
        scene.dial.max_bounces = int(max_bounces)
    if bpy.context.window is not None and bpy.context.window.scene != scene:
        bpy.context.window.scene = scene
    blender_error = None
    with record_outcomes() as outcomes:
        try:
            bpy.ops.render.render(write_still=write_still, scene=scene.name)
        except RuntimeError as error:  # raised when the engine reported an ERROR
            blender_error = str(error).strip()
    outcome = outcomes.last
    if outcome is None:
        raise RenderFailed(f"the DIAL engine did not run (Blender said: {blender_error})")
    if outcome.error and not allow_error:
        raise RenderFailed(f"the render failed: {outcome.error}")
    if blender_error and not allow_error:
        raise RenderFailed(f"Blender raised: {blender_error}")
    return outcomes


def render_dial(scene, width, height, passes, seed, integrator="path", max_bounces=12):
    """float32 (H, W, 3) linear RGB, top row first, rendered through the add-on's real path."""
    configure_dial(scene, width, height, passes, seed, integrator, max_bounces)
    outcome = render_outcome(scene)
    image = np.ascontiguousarray(outcome.image, dtype=np.float32)
    assert image.shape == (int(height), int(width), 3), image.shape
    return image


# A stand-in for bpy.types.RenderEngine, to drive engine.final.render_final directly.


class _FakePass:
    def __init__(self, width, height):
        self.rect = self
        self.writes = []
        self.shape = (height, width, 4)

    def foreach_set(self, values):
        assert values.dtype == np.float32  # Blender rejects float64
        self.writes.append(np.array(values, dtype=np.float32).reshape(self.shape))


class FakeRenderEngine:
    """Stands in for a bpy RenderEngine: records results, reports; Esc is 'pressed' after ``stop_after`` s."""

    def __init__(self, stop_after):
        self.stop_after = stop_after
        self.start = None
        self.reports = []
        self.stats = []
        self.progress = []
        self.updates = 0
        self.ended = False
        self.results = []
        self.views = []

    def begin_result(self, x, y, width, height, layer=None, view=""):
        result = types.SimpleNamespace(resolution_x=width, resolution_y=height, layer=layer)
        result.combined = _FakePass(width, height)
        result.layers = [types.SimpleNamespace(passes={"Combined": result.combined})]
        self.results.append(result)
        self.start = time.monotonic()
        return result

    def update_result(self, result):
        self.updates += 1

    def active_view_set(self, view):
        self.views.append(view)

    def camera_model_matrix(self, camera, use_spherical_stereo=False):
        return camera.matrix_world  # both eyes at the camera: enough to drive the view loop

    def camera_shift_x(self, camera, use_spherical_stereo=False):
        return camera.data.shift_x

    def end_result(self, result):
        self.ended = True

    def report(self, kind, message):
        self.reports.append((set(kind), message))

    def update_stats(self, a, b):
        self.stats.append(b)

    def update_progress(self, fraction):
        self.progress.append(fraction)

    def test_break(self):
        return self.start is not None and time.monotonic() - self.start > self.stop_after


def export_through_render(scene, width=4, height=4, instancing=True, bulk_instances=True):
    """The SceneData the add-on exported in a real (tiny, one-pass) render of ``scene``
    (``instancing`` False: every instance as world-space triangles, sync_geometry;
    ``bulk_instances`` False: the instances read by the loop over object_instances).

    The render depsgraph differs from the viewport's (render levels of modifiers,
    hide_render, ...), so export details are tested on what a render really sees.
    """
    captured = []
    original = sync.sync_depsgraph

    def capture(depsgraph, should_stop=None):
        data = original(depsgraph, should_stop, instancing, bulk_instances)
        captured.append(data)
        return data

    sync.sync_depsgraph = capture
    try:
        render_outcome(scene, width, height, passes=1)
    finally:
        sync.sync_depsgraph = original
    assert len(captured) == 1, f"{len(captured)} view layers were rendered"
    return captured[0]


def world_corners(geometry):
    """float64 (T, 3, 3): every triangle's corners in world space, the world-space triangles'
    first, then each instanced mesh's, instance by instance."""
    parts = [geometry.positions.astype(np.float64)[geometry.triangles]]
    for mesh in geometry.instanced_meshes:
        local = mesh["positions"].astype(np.float64)[mesh["triangles"]]
        for m in mesh["transforms"].astype(np.float64):
            parts.append(local @ m[:, :3].T + m[:, 3])
    return np.concatenate(parts)


def viewport_export(scene=None):
    """SceneData of the viewport depsgraph (no render needed)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    return sync.sync_depsgraph(depsgraph)


# ---------------------------------------------------------------------------
# Images


def region(image, y0, y1, x0, x1):
    """Mean RGB over the region given in fractions of the image (y from the top)."""
    h, w = image.shape[:2]
    r0, r1 = int(round(y0 * h)), max(int(round(y1 * h)), int(round(y0 * h)) + 1)
    c0, c1 = int(round(x0 * w)), max(int(round(x1 * w)), int(round(x0 * w)) + 1)
    return image[r0:r1, c0:c1].reshape(-1, 3).mean(axis=0)


def luminance(rgb):
    rgb = np.asarray(rgb, dtype=np.float64)
    return float(rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722)


def load_image_top_first(path):
    """An image file read by Blender: float32 (H, W, channels), top row first."""
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        channels = image.channels
        pixels = np.empty(width * height * channels, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        info = {"is_float": image.is_float, "depth": image.depth, "channels": channels, "size": (width, height)}
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, channels)[::-1].copy(), info


def srgb_encode(linear):
    """Blender's 'Standard' view transform (sRGB OETF), clipped to 0..1."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


# ---------------------------------------------------------------------------
# Building test scenes from scratch


def link(obj, collection=None):
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def add_camera(location=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), lens=50.0, name="Camera"):
    """A camera (by default at the origin looking down -Z, up +Y), made the scene camera."""
    data = bpy.data.cameras.new(name)
    data.lens = lens
    data.sensor_fit = "AUTO"
    obj = link(bpy.data.objects.new(name, data))
    obj.location = location
    obj.rotation_euler = rotation
    bpy.context.scene.camera = obj
    return obj


def material_with(name, node_type, **inputs):
    """A material whose surface is one shader node ``node_type`` with the given input values."""
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    for node in list(tree.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            tree.nodes.remove(node)
    output = tree.nodes["Material Output"]
    node = tree.nodes.new(node_type)
    for key, value in inputs.items():
        socket = node.inputs[key.replace("_", " ")]
        if isinstance(value, tuple) and len(value) == 3 and len(socket.default_value) == 4:
            value = (*value, 1.0)
        socket.default_value = value
    tree.links.new(node.outputs[0], output.inputs["Surface"])
    return material


def emission_material(name, strength, color=(1.0, 1.0, 1.0)):
    return material_with(name, "ShaderNodeEmission", Color=color, Strength=strength)


def diffuse_material(name, color=(0.8, 0.8, 0.8)):
    return material_with(name, "ShaderNodeBsdfDiffuse", Color=color)


def mesh_object(name, vertices, faces, materials=(), material_indices=None, collection=None, **transform):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in vertices], [], [tuple(f) for f in faces])
    for material in materials:
        mesh.materials.append(material)
    if material_indices is not None:
        mesh.polygons.foreach_set("material_index", list(material_indices))
    mesh.update()
    obj = link(bpy.data.objects.new(name, mesh), collection)
    for key, value in transform.items():
        setattr(obj, key, value)
    return obj


def quad(name, center, half_u, half_v, materials=(), collection=None, **transform):
    """An axis-aligned quad in the XY plane at ``center``, counter-clockwise seen from +Z."""
    cx, cy, cz = center
    vertices = [
        (cx - half_u, cy - half_v, cz),
        (cx + half_u, cy - half_v, cz),
        (cx + half_u, cy + half_v, cz),
        (cx - half_u, cy + half_v, cz),
    ]
    return mesh_object(name, vertices, [(0, 1, 2, 3)], materials, collection=collection, **transform)


CUBE_VERTICES = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
# Outward-facing (counter-clockwise seen from outside) quads of the cube above.
CUBE_FACES = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def cube(name, materials=(), collection=None, size=1.0, **transform):
    vertices = [(x * size, y * size, z * size) for x, y, z in CUBE_VERTICES]
    return mesh_object(name, vertices, CUBE_FACES, materials, collection=collection, **transform)


def add_light(name, kind, location=(0.0, 0.0, 0.0), energy=100.0, rotation=(0.0, 0.0, 0.0), **settings):
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    for key, value in settings.items():
        setattr(data, key, value)
    obj = link(bpy.data.objects.new(name, data))
    obj.location = location
    obj.rotation_euler = rotation
    return obj


def lit_test_scene():
    """Camera at the origin looking down -Z at a grey diffuse quad 4 m away, a point light behind the camera."""
    scene = factory_empty_scene()
    add_camera()
    quad("Wall", (0.0, 0.0, -4.0), 4.0, 4.0, [diffuse_material("Grey")])
    add_light("Lamp", "POINT", location=(0.0, 0.0, 1.0), energy=500.0)
    return scene


def geometric_normals(data):
    """Unit geometric normals (from the winding) of the exported triangles."""
    p = data.positions[data.triangles].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)
