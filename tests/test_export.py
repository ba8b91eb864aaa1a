"""What the add-on exports (addon/sync): geometry, instances, visibility, modifiers, slots, camera, lights.

Geometry tests read the SceneData of a real render (``export_through_render``: a 4x4,
one-pass render whose sync_depsgraph result is captured), because a render's depsgraph
differs from the viewport's (modifier render levels, hide_render).
"""

import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

from dial.engine import final
from dial.sync import SyncWarnings
from dial.sync.camera import sync_camera
from dial.sync.errors import SyncError
from dial.sync.instances import SceneInstances
from dial.sync.light import sync_lights

import helpers
from helpers import add_camera, cube, diffuse_material, export_through_render, geometric_normals, quad


def _scene_with_camera():
    add_camera(location=(0.0, -10.0, 0.0), rotation=(math.radians(90.0), 0.0, 0.0))
    return bpy.context.scene


def _material_names(data):
    return [data.materials[i]["name"] for i in data.material_ids]


# ---------------------------------------------------------------------------
# Instances


def test_linked_duplicates_export_their_mesh_once_or_twice_flattened(clean_scene):
    scene = _scene_with_camera()
    first = cube("First", [diffuse_material("Grey")])
    second = bpy.data.objects.new("Second", first.data)  # shares the mesh
    scene.collection.objects.link(second)
    second.location = (3.0, 0.0, 0.0)
    geometry = export_through_render(scene).geometry
    # One mesh, the same materials: exported once with both objects' matrices.
    assert geometry.triangle_count == 0 and geometry.object_count == 2
    assert [len(m["transforms"]) for m in geometry.instanced_meshes] == [2]
    flat = export_through_render(scene, instancing=False).geometry
    assert flat.triangle_count == 24 and flat.object_count == 2
    assert len(flat.positions) == 16
    for exported in (geometry, flat):
        xs = helpers.world_corners(exported)[..., 0]
        # Cube of half-size 1 at x = 0 and at x = 3: the two copies are placed by their own matrices.
        assert np.isclose(xs.min(), -1.0) and np.isclose(xs.max(), 4.0)
    # With another material in its slot (linked to the object) the second is another mesh to Dial.
    second.material_slots[0].link = "OBJECT"
    second.material_slots[0].material = diffuse_material("Red", (0.8, 0.1, 0.1, 1.0))
    assert export_through_render(scene).geometry.triangle_count == 24


def test_collection_instances_export_the_mesh_once_with_each_instance_matrix(clean_scene):
    scene = _scene_with_camera()
    source = bpy.data.collections.new("Source")  # not linked to the scene: seen only through instances
    cube("Instanced Cube", [diffuse_material("Grey")], collection=source)
    for i, x in enumerate((-3.0, 3.0)):
        empty = bpy.data.objects.new(f"Instance {i}", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = source
        empty.location = (x, 0.0, 0.0)
        scene.collection.objects.link(empty)
    for instancing in (True, False):
        geometry = export_through_render(scene, instancing=instancing).geometry
        if instancing:
            # One 12-triangle mesh in object space, placed by the two empties' matrices.
            assert geometry.triangle_count == 0 and len(geometry.instanced_meshes) == 1
            mesh = geometry.instanced_meshes[0]
            assert len(mesh["triangles"]) == 12 and mesh["transforms"].shape == (2, 3, 4)
            assert sorted(mesh["transforms"][:, 0, 3]) == [-3.0, 3.0]
        else:
            assert geometry.triangle_count == 24 and not geometry.instanced_meshes
        centroid_x = helpers.world_corners(geometry).mean(axis=1)[:, 0]
        # Each instance's 12 triangles sit around its empty (x = -3 and x = 3), none at the origin.
        assert (np.abs(centroid_x + 3.0) <= 1.0).sum() == 12 and (np.abs(centroid_x - 3.0) <= 1.0).sum() == 12
        corners_x = helpers.world_corners(geometry)[..., 0]
        assert np.isclose(corners_x.min(), -4.0) and np.isclose(corners_x.max(), 4.0)


def test_vertex_instancing_places_one_copy_per_vertex(clean_scene):
    scene = _scene_with_camera()
    points = helpers.mesh_object("Points", [(-3, 0, 0), (0, 3, 0), (3, 0, 0)], [(0, 1, 2)])
    points.instance_type = "VERTS"
    child = cube("Child", [diffuse_material("Grey")], size=0.5)
    child.parent = points
    for instancing in (True, False):
        geometry = export_through_render(scene, instancing=instancing).geometry
        # Three instances of the 12-triangle cube plus the parent's own triangle ("Show
        # Instancer: Render" is on by default); the child itself is not rendered at its own place.
        assert len(helpers.world_corners(geometry)) == 36 + 1
        assert geometry.triangle_count == (1 if instancing else 37)
        corners_x = helpers.world_corners(geometry)[..., 0]
        assert np.isclose(corners_x.min(), -3.5) and np.isclose(corners_x.max(), 3.5)
    points.show_instancer_for_render = False  # the parent's triangle goes, the instances stay
    assert len(helpers.world_corners(export_through_render(scene).geometry)) == 36


def test_geometry_nodes_instances_are_exported(clean_scene):
    scene = _scene_with_camera()
    holder = quad("Holder", (0.0, 0.0, 0.0), 0.1, 0.1, [diffuse_material("Grey")])
    tree = bpy.data.node_groups.new("Instancer", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    output = nodes.new("NodeGroupOutput")
    line = nodes.new("GeometryNodeMeshLine")
    line.inputs["Count"].default_value = 4
    line.inputs["Offset"].default_value = (1.5, 0.0, 0.0)
    box = nodes.new("GeometryNodeMeshCube")  # 1 m cube: 6 quads, 12 triangles
    on_points = nodes.new("GeometryNodeInstanceOnPoints")
    links.new(line.outputs["Mesh"], on_points.inputs["Points"])
    links.new(box.outputs["Mesh"], on_points.inputs["Instance"])
    links.new(on_points.outputs["Instances"], output.inputs["Geometry"])
    modifier = holder.modifiers.new("Instancer", "NODES")
    modifier.node_group = tree
    for instancing in (True, False):
        geometry = export_through_render(scene, instancing=instancing).geometry
        # Four instances of 12 triangles each (the holder's own quad is replaced by the output),
        # exported once when instancing.
        assert len(helpers.world_corners(geometry)) == 48
        assert len(geometry.instanced_meshes) == (1 if instancing else 0)
        xs = helpers.world_corners(geometry)[..., 0]
        assert np.isclose(xs.min(), -0.5) and np.isclose(xs.max(), 3 * 1.5 + 0.5)


def test_particle_instances_are_one_mesh_with_each_particles_matrix(clean_scene):
    scene = _scene_with_camera()
    emitter = quad("Emitter", (0.0, 0.0, 0.0), 2.0, 2.0, [diffuse_material("Grey")])
    pebble = cube("Pebble", [diffuse_material("Stone")], size=0.1, location=(0.0, 0.0, -5.0))
    settings = emitter.modifiers.new("Scatter", "PARTICLE_SYSTEM").particle_system.settings
    settings.type, settings.count = "HAIR", 40
    settings.render_type, settings.instance_object = "OBJECT", pebble
    geometry = export_through_render(scene).geometry
    # The 40 particles' pebbles and the pebble object itself (the same mesh and material).
    assert geometry.triangle_count == 2
    assert [len(m["transforms"]) for m in geometry.instanced_meshes] == [41]
    on_emitter = helpers.world_corners(geometry)[2:].reshape(41, -1, 3)[..., 2].mean(axis=1) > -1.0
    assert on_emitter.sum() == 40


# ---------------------------------------------------------------------------
# Mirroring transforms


@pytest.mark.parametrize("scale", [(-1.0, 1.0, 1.0), (1.0, -2.0, 1.0), (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)])
def test_negative_scale_keeps_normals_outward_and_consistent(clean_scene, scale):
    scene = _scene_with_camera()
    obj = cube("Mirrored", [diffuse_material("Grey")], location=(1.0, 2.0, 3.0), scale=scale)
    obj.data.shade_flat()
    data = export_through_render(scene)
    assert data.geometry.triangle_count == 12
    geometric = geometric_normals(data)
    centre = np.array([1.0, 2.0, 3.0])
    outward = data.positions[data.triangles].mean(axis=1) - centre
    # Winding (geometric normal) points away from the cube's centre for every triangle.
    assert (np.einsum("ij,ij->i", geometric, outward) > 0.0).all()
    # Flat shading: each corner's shading normal equals the geometric normal (float32 rounding).
    shading = data.normals.astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(shading, axis=2), 1.0, atol=1e-5)
    cosines = np.einsum("tij,tj->ti", shading, geometric)
    assert cosines.min() > 0.9999, cosines.min()


def test_a_flat_non_planar_quad_is_shaded_by_each_triangles_normal(clean_scene):
    """Blender's corner normal on a flat face is the polygon's; Cycles shades each triangle of a
    flat face by its own normal, which for a non-planar quad (a twisted one, as many of
    Suzanne's are) is not the polygon's. Dial follows Cycles."""
    scene = _scene_with_camera()
    mesh = bpy.data.meshes.new("Twisted")
    mesh.from_pydata([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.4), (0.0, 1.0, 0.0)], [], [(0, 1, 2, 3)])
    mesh.shade_flat()
    obj = bpy.data.objects.new("Twisted", mesh)
    scene.collection.objects.link(obj)
    data = export_through_render(scene)
    assert data.geometry.triangle_count == 2
    geometric = geometric_normals(data)
    cosines = np.einsum("tij,tj->ti", data.normals.astype(np.float64), geometric)
    assert cosines.min() > 0.9999, cosines
    # The two triangles' normals differ (by 17 degrees here): the test sees the difference.
    assert geometric[0].dot(geometric[1]) < 0.99


def test_smooth_normals_follow_a_mirrored_sphere(clean_scene):
    import bmesh

    scene = _scene_with_camera()
    mesh = bpy.data.meshes.new("Sphere")
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=1.0)
    bm.to_mesh(mesh)
    bm.free()
    mesh.shade_smooth()
    obj = bpy.data.objects.new("Sphere", mesh)
    scene.collection.objects.link(obj)
    obj.scale = (-2.0, 1.0, 1.0)
    data = export_through_render(scene)
    shading = data.normals.astype(np.float64)
    corners = data.positions[data.triangles].astype(np.float64)
    # Normals of the ellipsoid x^2/4 + y^2 + z^2 = 1 at each corner: (x/4, y, z), normalised.
    # A UV sphere's vertex normals (angle-weighted face normals) are within ~1.3 degrees of
    # its radii (cosine 0.99975 at 16x8 segments), so 0.999 (2.6 degrees) is the tolerance;
    # normals transformed by the matrix itself instead of its inverse transpose, (-2x, y, z),
    # are off by up to ~37 degrees.
    exact = corners * np.array([0.25, 1.0, 1.0])
    exact /= np.linalg.norm(exact, axis=2, keepdims=True)
    cosines = np.einsum("tij,tij->ti", shading, exact)
    assert cosines.min() > 0.999, cosines.min()
    # ... and the winding agrees with the shading normals (mirroring reversed the corner order).
    assert (np.einsum("ti,ti->t", geometric_normals(data), shading.mean(axis=1)) > 0.0).all()


# ---------------------------------------------------------------------------
# Visibility


def test_objects_hidden_from_render_and_excluded_collections_are_left_out(clean_scene):
    scene = _scene_with_camera()
    grey = diffuse_material("Grey")
    cube("Visible", [grey])
    hidden = cube("Hidden", [grey], location=(5.0, 0.0, 0.0))
    hidden.hide_render = True
    viewport_hidden = cube("Viewport Hidden", [grey], location=(-5.0, 0.0, 0.0))
    viewport_hidden.hide_set(True)  # hidden in the viewport only: still rendered
    excluded = bpy.data.collections.new("Excluded")
    scene.collection.children.link(excluded)
    cube("In Excluded", [grey], collection=excluded, location=(0.0, 5.0, 0.0))
    scene.view_layers[0].layer_collection.children["Excluded"].exclude = True
    no_render = bpy.data.collections.new("Not Rendered")
    scene.collection.children.link(no_render)
    cube("In Not Rendered", [grey], collection=no_render, location=(0.0, -5.0, 0.0))
    no_render.hide_render = True
    lamp = helpers.add_light("Hidden Lamp", "POINT", (0.0, 0.0, 5.0))
    lamp.hide_render = True
    helpers.add_light("Lamp", "POINT", (0.0, 0.0, 6.0))

    data = export_through_render(scene)
    assert data.geometry.object_count == 2 and data.geometry.triangle_count == 24
    xs = np.round(data.positions[:, 0])
    ys = np.round(data.positions[:, 1])
    # Only "Visible" (x, y in [-1, 1]) and "Viewport Hidden" (x in [-6, -4]) remain.
    assert xs.max() <= 1.0 and xs.min() == -6.0 and np.abs(ys).max() <= 1.0
    assert [light["position"][2] for light in data.lights] == [6.0]
    # The viewport depsgraph (render_scene called from a script) still holds the objects
    # hidden from render; the add-on leaves them out itself.
    viewport = helpers.viewport_export()
    assert np.round(viewport.positions[:, 0]).max() <= 1.0
    assert [light["position"][2] for light in viewport.lights] == [6.0]


def test_modifiers_are_applied_at_render_levels(clean_scene):
    scene = _scene_with_camera()
    obj = cube("Subdivided", [diffuse_material("Grey")])
    modifier = obj.modifiers.new("Subdivision", "SUBSURF")
    modifier.levels = 0  # viewport
    modifier.render_levels = 2
    viewport = helpers.viewport_export()
    assert viewport.geometry.triangle_count == 12
    data = export_through_render(scene)
    # Two Catmull-Clark levels: 6 quads -> 24 -> 96 quads = 192 triangles, pulled inside the cube.
    assert data.geometry.triangle_count == 192
    assert np.abs(data.positions).max() < 1.0


# ---------------------------------------------------------------------------
# Material slots


def test_material_slots_map_to_the_right_materials(clean_scene):
    scene = _scene_with_camera()
    red, blue, gold = (
        diffuse_material("Red", (0.8, 0.1, 0.1)),
        diffuse_material("Blue", (0.1, 0.1, 0.8)),
        diffuse_material("Gold", (0.8, 0.6, 0.1)),
    )
    vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (3, 0, 0), (3, 1, 0), (2, 1, 0)]
    faces = [(0, 1, 2, 3), (4, 5, 6, 7)]  # left quad slot 1 (Blue), right quad slot 0 (Red)
    first = helpers.mesh_object("Two Slots", vertices, faces, [red, blue], material_indices=[1, 0])
    # A second object sharing the mesh, whose slot 0 is linked to the object and holds Gold.
    second = bpy.data.objects.new("Override", first.data)
    scene.collection.objects.link(second)
    second.location = (0.0, 5.0, 0.0)
    second.material_slots[0].link = "OBJECT"
    second.material_slots[0].material = gold
    empty_slot = helpers.mesh_object("No Material", [(0, 0, 3), (1, 0, 3), (1, 1, 3)], [(0, 1, 2)])

    data = export_through_render(scene)
    names = _material_names(data)
    centres = data.positions[data.triangles].mean(axis=1)
    by_place = {}
    for (x, y, z), name in zip(centres, names):
        key = ("override" if y > 4 else "first" if z < 1 else "none", "left" if x < 1.5 else "right")
        by_place.setdefault(key, set()).add(name)
    assert by_place[("first", "left")] == {"Blue"} and by_place[("first", "right")] == {"Red"}
    assert by_place[("override", "left")] == {"Blue"} and by_place[("override", "right")] == {"Gold"}
    assert by_place[("none", "left")] == {"Dial Default"}  # no material: Cycles' default surface
    assert empty_slot.name == "No Material"
    # Each Blender material is converted once, and keeps its colour.
    assert sorted(m["name"] for m in data.materials) == ["Blue", "Dial Default", "Gold", "Red"]
    blue_dict = next(m for m in data.materials if m["name"] == "Blue")
    assert blue_dict["components"][0]["layers"][0]["color"] == pytest.approx((0.1, 0.1, 0.8))


# ---------------------------------------------------------------------------
# Camera


def _camera_dict():
    return sync_camera(bpy.context.evaluated_depsgraph_get(), SyncWarnings())


def test_camera_dof_focus_object_distance_is_along_the_view_axis(clean_scene):
    camera = add_camera(location=(0.0, -10.0, 1.0), rotation=(math.radians(90.0), 0.0, 0.0))  # looks along +Y
    target = bpy.data.objects.new("Focus", None)
    clean_scene.collection.objects.link(target)
    target.location = (3.0, 0.0, 5.0)  # 10 m ahead along +Y, off the axis by (3, 4)
    dof = camera.data.dof
    dof.use_dof = True
    dof.focus_object = target
    dof.focus_distance = 99.0  # ignored when there is a focus object
    dof.aperture_fstop = 2.0
    dof.aperture_blades = 6
    dof.aperture_rotation = math.radians(15.0)
    dof.aperture_ratio = 1.5
    result = _camera_dict()["dof"]
    # The distance to the focus plane, not the Euclidean distance (sqrt(125) = 11.18).
    assert result["focus_distance"] == pytest.approx(10.0, abs=1e-5)
    assert result["fstop"] == pytest.approx(2.0)
    assert result["blades"] == 6
    assert result["rotation"] == pytest.approx(math.radians(15.0))
    assert result["ratio"] == pytest.approx(1.5)

    dof.focus_object = None
    dof.focus_distance = 4.25
    assert _camera_dict()["dof"]["focus_distance"] == pytest.approx(4.25)
    dof.use_dof = False
    assert _camera_dict()["dof"] is None


def test_camera_sensor_fit_shift_and_matrix_reach_the_camera_dict(clean_scene):
    camera = add_camera(location=(1.0, 2.0, 3.0), rotation=(0.0, 0.0, math.radians(90.0)), lens=35.0)
    camera.scale = (2.0, 2.0, 2.0)  # scale is removed from the camera matrix
    data = camera.data
    data.sensor_fit = "VERTICAL"
    data.sensor_width = 30.0
    data.sensor_height = 20.0
    data.shift_x = 0.1
    data.shift_y = -0.25
    data.clip_start = 0.2
    data.clip_end = 50.0
    clean_scene.render.pixel_aspect_x = 2.0
    result = _camera_dict()
    assert result["type"] == "persp"
    assert result["lens"] == pytest.approx(35.0)
    assert result["sensor_fit"] == "VERTICAL"
    assert (result["sensor_width"], result["sensor_height"]) == pytest.approx((30.0, 20.0))
    assert (result["shift_x"], result["shift_y"]) == pytest.approx((0.1, -0.25))
    assert (result["clip_start"], result["clip_end"]) == pytest.approx((0.2, 50.0))
    assert result["pixel_aspect"] == pytest.approx((2.0, 1.0))
    matrix = np.array(result["matrix"]).reshape(4, 4)
    expected = np.array(Matrix.Translation((1.0, 2.0, 3.0)) @ Matrix.Rotation(math.radians(90.0), 4, "Z"))
    np.testing.assert_allclose(matrix, expected, atol=1e-6)  # row-major camera-to-world, unit axes

    data.type = "ORTHO"
    data.ortho_scale = 3.5
    data.dof.use_dof = True
    warnings = SyncWarnings()
    ortho = sync_camera(bpy.context.evaluated_depsgraph_get(), warnings)
    assert ortho["type"] == "ortho" and ortho["ortho_scale"] == pytest.approx(3.5)
    assert ortho["dof"] is None and any("orthographic" in w for w in warnings)


def test_missing_camera_is_a_clear_error(clean_scene):
    with pytest.raises(SyncError, match="has no active camera"):
        _camera_dict()
    # Blender itself refuses to render without a camera; an engine driven otherwise (the
    # fake engine) gets an error report and a black image from render_final, nothing raised.
    clean_scene.render.resolution_x, clean_scene.render.resolution_y = 8, 6
    clean_scene.render.resolution_percentage = 100
    fake = helpers.FakeRenderEngine(stop_after=60.0)
    outcome = final.render_final(fake, bpy.context.evaluated_depsgraph_get()).last
    assert "has no active camera" in outcome.error
    assert [kind for kind, message in fake.reports] == [{"ERROR"}]
    assert outcome.image.shape == (6, 8, 3) and not outcome.image.any()
    written = fake.results[0].combined.writes
    assert len(written) == 1 and not written[0][..., :3].any() and fake.ended


def test_shift_moves_the_picture(clean_scene):
    # Camera shift is applied by the core: an emitter at the view centre moves off centre.
    add_camera()
    helpers.quad("Glow", (0.0, 0.0, -5.0), 0.3, 0.3, [helpers.emission_material("Glow", 3.0)])
    centred = helpers.render_dial(clean_scene, 32, 32, 1, 0)
    bpy.context.scene.camera.data.shift_x = 0.25  # a quarter of the frame width: 8 pixels
    shifted = helpers.render_dial(clean_scene, 32, 32, 1, 0)

    def centre_column(image):
        columns = np.nonzero(image[..., 0].max(axis=0) > 1.0)[0]
        return 0.5 * (columns.min() + columns.max())

    assert centre_column(centred) == pytest.approx(15.5, abs=0.6)
    # Shifting the lens right moves the scene left in the picture by shift x width pixels.
    assert centre_column(shifted) == pytest.approx(15.5 - 8.0, abs=0.6)


# ---------------------------------------------------------------------------
# Lights


def _light_dicts():
    warnings = SyncWarnings()
    instances = SceneInstances(bpy.context.evaluated_depsgraph_get())
    list(instances.meshes())  # reads the lights too
    lights = sync_lights(instances, warnings)
    return {tuple(round(c, 3) for c in light["position"]): light for light in lights}, warnings


def test_light_power_is_colour_times_energy_times_two_to_the_exposure(clean_scene):
    lamp = helpers.add_light("Point", "POINT", (1.0, 2.0, 3.0), energy=100.0, shadow_soft_size=0.25)
    lamp.data.color = (1.0, 0.5, 0.25)
    lamp.data.exposure = 1.0
    sun = helpers.add_light("Sun", "SUN", (0.0, 0.0, 10.0), energy=3.0, angle=math.radians(2.0))
    sun.rotation_euler = (math.radians(90.0), 0.0, 0.0)  # -Z turned to +Y
    lights, warnings = _light_dicts()
    point = lights[(1.0, 2.0, 3.0)]
    assert point["type"] == "point"
    assert point["power"] == pytest.approx((200.0, 100.0, 50.0))
    assert point["radius"] == pytest.approx(0.25)
    assert point["soft_falloff"] is True
    sun_dict = lights[(0.0, 0.0, 10.0)]
    assert sun_dict["type"] == "sun" and sun_dict["power"] == pytest.approx((3.0, 3.0, 3.0))
    assert sun_dict["angle"] == pytest.approx(math.radians(2.0))
    assert sun_dict["direction"] == pytest.approx((0.0, 1.0, 0.0), abs=1e-6)
    assert not list(warnings)


def test_spot_light_size_blend_and_axes(clean_scene):
    spot = helpers.add_light(
        "Spot", "SPOT", (0.0, 0.0, 4.0), energy=50.0, spot_size=math.radians(40.0), spot_blend=0.3, shadow_soft_size=0.1
    )
    spot.rotation_euler = (0.0, math.radians(90.0), 0.0)  # -Z turned to -X
    spot.scale = (2.0, 1.0, 1.0)
    lights, warnings = _light_dicts()
    result = lights[(0.0, 0.0, 4.0)]
    assert result["type"] == "spot"
    assert result["spot_size"] == pytest.approx(math.radians(40.0))
    assert result["spot_blend"] == pytest.approx(0.3)
    assert result["direction"] == pytest.approx((-1.0, 0.0, 0.0), abs=1e-6)
    # Round cones only: the core takes no cone axes, and a stretched cone is reported.
    assert "axis_u" not in result and "scale_u" not in result
    assert any("non-uniformly scaled spot cone (scale 2 x 1)" in w for w in warnings), list(warnings)
    assert result["power"] == pytest.approx((50.0, 50.0, 50.0))  # energy as if the cone did not limit it


@pytest.mark.parametrize(
    "shape, size, size_y, scale, expected",
    [
        ("RECTANGLE", 2.0, 0.5, (3.0, 2.0, 1.0), ("rectangle", 6.0, 1.0)),
        # size_y is ignored for squares and disks; the object's scale makes them rectangles and ellipses.
        ("SQUARE", 1.5, 0.1, (1.0, 2.0, 1.0), ("rectangle", 1.5, 3.0)),
        ("DISK", 1.0, 0.3, (2.0, 2.0, 5.0), ("ellipse", 2.0, 2.0)),
        ("ELLIPSE", 1.0, 0.4, (1.0, 1.0, 1.0), ("ellipse", 1.0, 0.4)),
    ],
)
def test_area_light_shape_and_size_with_object_scale(clean_scene, shape, size, size_y, scale, expected):
    area = helpers.add_light("Area", "AREA", (0.0, 0.0, 2.0), energy=80.0, shape=shape, size=size, size_y=size_y)
    area.scale = scale
    lights, _ = _light_dicts()
    result = lights[(0.0, 0.0, 2.0)]
    assert result["type"] == "area"
    assert (result["shape"], result["size_u"], result["size_v"]) == pytest.approx(expected)
    assert result["axis_u"] == pytest.approx((1.0, 0.0, 0.0)) and result["axis_v"] == pytest.approx((0.0, 1.0, 0.0))
    assert result["direction"] == pytest.approx((0.0, 0.0, -1.0))
    assert result["power"] == pytest.approx((80.0, 80.0, 80.0))  # Normalize on: energy is the total power


def test_area_light_without_normalize_scales_power_by_its_area(clean_scene):
    area = helpers.add_light("Area", "AREA", (0.0, 0.0, 2.0), energy=10.0, shape="RECTANGLE", size=2.0, size_y=0.5)
    area.data.normalize = False
    area.scale = (2.0, 1.0, 1.0)
    lights, _ = _light_dicts()
    # Power per unit area x area (4 m x 0.5 m = 2 m^2), as Cycles does.
    assert lights[(0.0, 0.0, 2.0)]["power"] == pytest.approx((20.0, 20.0, 20.0))


@pytest.mark.parametrize("kind", ["POINT", "SPOT"])
def test_point_and_spot_lights_without_normalize_scale_power_by_their_disc(clean_scene, kind):
    # With Normalize off, Blender's power is per unit emitting area: the disc of the light's
    # radius, pi r^2 (0.25 m: 0.196 m^2), as Cycles does. The sphere's surface (4 pi r^2) would
    # be 4x, no scaling at all 1/0.196x: both fail here.
    lamp = helpers.add_light("Lamp", kind, (0.0, 0.0, 2.0), energy=10.0, shadow_soft_size=0.25)
    lamp.data.normalize = False
    lights, _ = _light_dicts()
    assert lights[(0.0, 0.0, 2.0)]["power"] == pytest.approx((10.0 * math.pi * 0.0625,) * 3)
    lamp.data.normalize = True
    lights, _ = _light_dicts()
    assert lights[(0.0, 0.0, 2.0)]["power"] == pytest.approx((10.0, 10.0, 10.0))


def test_light_direction_follows_rotation(clean_scene):
    lamp = helpers.add_light("Spot", "SPOT", (0.0, 0.0, 0.0), energy=10.0)
    lamp.rotation_mode = "QUATERNION"
    lamp.rotation_quaternion = Vector((1.0, 1.0, 0.0)).to_track_quat("-Z", "Y")  # aim -Z along (1, 1, 0)
    lights, _ = _light_dicts()
    result = lights[(0.0, 0.0, 0.0)]
    assert result["direction"] == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0), abs=1e-6)
