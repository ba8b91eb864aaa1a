"""Instancing (addon/sync/mesh.py exports a mesh once with its instances' matrices; the core
keeps them in a two-level BVH): what the export sends, renders of the instanced export against
the flattened one (every instance as world-space triangles, as before), and against Cycles.

The scene: one normal-mapped, image-textured quad and one textured cube in a source collection,
placed by collection-instance empties as built, turned, scaled unevenly and mirrored; and
linked duplicates of a third mesh. So tangents, UVs and shading normals cross instance
transforms, and a mirroring one reverses the winding."""

import math

import bpy
import numpy as np
import pytest

import corpus_scenes
import cycles_reference
import helpers
from dial import sync
from test_textures import checker, object_normal_map_scene, striped_normal_map_material, textured_material, uv_quad

SIZE = 48
SEEDS = (21, 22, 23, 24)


def instanced_scene():
    scene = helpers.factory_empty_scene()
    source = bpy.data.collections.new("Source")  # seen only through its instances
    tile = uv_quad("Tile", (0.0, 0.0, 0.0), striped_normal_map_material())
    scene.collection.objects.unlink(tile)
    source.objects.link(tile)
    painted, _, _ = textured_material("Painted", checker(), inputs="Color", bsdf="ShaderNodeBsdfDiffuse")
    box = helpers.cube("Box", [painted], collection=source, size=0.35, location=(0.0, 0.0, 0.35))
    box.data.uv_layers.new(name="UVMap")  # Blender's cube UVs: each face spans part of the checker
    placements = [
        ((-2.2, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
        ((0.0, 0.0, 0.0), (0.0, 0.0, math.radians(90.0)), (1.0, 0.7, 1.0)),
        ((2.2, 0.0, 0.0), (0.0, 0.0, 0.0), (-1.0, 1.0, 1.0)),  # mirrored
    ]
    for i, (location, rotation, scale) in enumerate(placements):
        empty = bpy.data.objects.new(f"Placement {i}", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = source
        empty.location, empty.rotation_euler, empty.scale = location, rotation, scale
        scene.collection.objects.link(empty)
    grey = helpers.diffuse_material("Grey", (0.6, 0.6, 0.6, 1.0))
    first = helpers.cube("Peg", [grey], size=0.15, location=(-1.1, 1.2, 0.15))
    for k in range(1, 3):
        duplicate = bpy.data.objects.new(f"Peg {k}", first.data)  # a linked duplicate (Alt+D)
        duplicate.location = (-1.1 + 1.1 * k, 1.2, 0.15)
        duplicate.rotation_euler.z = 0.4 * k
        scene.collection.objects.link(duplicate)
    # A floor under everything, its own mesh (world-space triangles): the instances' shadows fall on it.
    helpers.quad("Floor", (0.0, 0.0, -0.01), 4.0, 3.0, [helpers.diffuse_material("Floor", (0.5, 0.5, 0.5, 1.0))])
    sun = helpers.add_light("Sun", "SUN", energy=3.0, rotation=(0.0, math.radians(60.0), 0.0))
    sun.data.angle = math.radians(1.0)
    helpers.add_camera((0.0, -3.2, 3.6), rotation=(math.radians(42.0), 0.0, 0.0), lens=26.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def render(scene, integrator, passes, seed, instancing=True):
    """helpers.render_dial with the add-on's export told whether to keep instances."""
    original = sync.sync_depsgraph
    sync.sync_depsgraph = lambda depsgraph, should_stop=None: original(depsgraph, should_stop, instancing)
    try:
        return helpers.render_dial(scene, SIZE, SIZE, passes, seed, integrator, 4)
    finally:
        sync.sync_depsgraph = original


def assert_same_up_to_rounding(a, b):
    """Instanced and flattened renders agree: points met in object space and in world space
    differ in their last bits, so most pixels are equal to float rounding (1e-4 relative),
    and a path that leaves from a point a bit away can turn elsewhere. Those pixels (under a
    tenth) are two independent samples of one estimate: their differences d sum to within
    four of their standard deviation, about sqrt(sum d^2) (tests/instancing.rs in the core)."""
    d = (a - b).sum(axis=2).ravel().astype(np.float64)
    diverged = np.abs(a - b).max(axis=2).ravel() > 1e-4 * np.maximum(a.max(axis=2).ravel(), 1.0)
    assert a.mean() > 0.05
    assert diverged.sum() < 0.1 * diverged.size, f"{int(diverged.sum())} pixels differ"
    d = d[diverged]
    assert abs(d.sum()) <= 4.0 * max(math.sqrt(float((d * d).sum())), 1e-12), (d.sum(), len(d))


def test_each_source_mesh_is_exported_once_with_its_placements(clean_scene):
    scene = instanced_scene()
    geometry = helpers.export_through_render(scene).geometry
    assert geometry.triangle_count == 2  # the floor
    meshes = {len(m["triangles"]): m for m in geometry.instanced_meshes}
    assert sorted(meshes) == [2, 12, 12] or sorted(meshes) == [2, 12]
    tile = meshes[2]
    assert tile["transforms"].shape == (3, 3, 4)
    # The tile's tangents stay in object space (the core turns them): along +x, sign +1.
    np.testing.assert_allclose(tile["tangents"][0][..., :3], np.tile([1.0, 0.0, 0.0], (2, 3, 1)), atol=1e-6)
    assert {round(float(np.linalg.det(m[:, :3])), 3) for m in tile["transforms"]} == {1.0, 0.7, -1.0}
    # The cube and the linked duplicates of the peg (one mesh, its own material): 3 placements each.
    assert sum(len(m["transforms"]) for m in geometry.instanced_meshes) == 9
    flat = helpers.export_through_render(scene, instancing=False).geometry
    assert not flat.instanced_meshes and flat.triangle_count == 2 + 3 * 2 + 3 * 12 + 3 * 12
    # The same world-space triangles, whatever their order and corner order (a mirroring
    # placement's flattened corners are reversed).
    np.testing.assert_allclose(triangle_set(geometry), triangle_set(flat), atol=1e-5)


def triangle_set(geometry):
    """Every world-space triangle as its corners in lexicographic order, the rows sorted."""
    corners = np.round(helpers.world_corners(geometry), 4)
    rows = [sorted(map(tuple, triangle)) for triangle in corners]
    return np.array(sorted(tuple(np.ravel(r)) for r in rows))


@pytest.mark.parametrize("integrator", ["path", "dial"])
def test_the_instanced_export_renders_as_the_flattened_one(clean_scene, integrator):
    scene = instanced_scene()
    a = render(scene, integrator, 8, 3, instancing=True)
    assert_same_up_to_rounding(a, render(scene, integrator, 8, 3, instancing=False))


def test_instances_agree_with_cycles(clean_scene):
    scene = instanced_scene()
    dial_runs = [render(scene, "path", 64, seed) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    # As tests/test_textures.py's normal map against Cycles: Cycles darkens diffuse light on a
    # normal-mapped surface by the shadowing term G1 of the map's tilt (30 degrees, the sun at
    # 60), which Dial does not model: up to 1/G1 - 1 brighter there, and 1 % for 8-bit texels.
    g1 = 2.0 / (1.0 + math.sqrt(1.0 + math.tan(math.radians(60.0)) ** 2 * math.tan(math.radians(30.0)) ** 2 / 8.0))
    cycles_reference.assert_runs_agree("instances, path", dial_runs, cycles_runs, SIZE, 1.0 / g1 - 1.0 + 0.01)


def test_emitting_instances_stay_instances_and_light_as_their_flattened_copies(clean_scene):
    """Three placements of a small emissive panel (the only light) over a grey floor: exported
    once, each placed triangle an emitter in the core, and the image the flattened export's
    (assert_same_up_to_rounding)."""
    scene = helpers.factory_empty_scene()
    source = bpy.data.collections.new("Lamps")
    helpers.quad("Panel", (0.0, 0.0, 0.0), 0.3, 0.3, [helpers.emission_material("Glow", 8.0)], collection=source)
    for i, x in enumerate((-1.5, 0.0, 1.5)):
        empty = bpy.data.objects.new(f"Lamp {i}", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = source
        empty.location, empty.rotation_euler = (x, 0.0, 1.2), (math.pi, 0.0, 0.4 * i)  # facing down
        scene.collection.objects.link(empty)
    helpers.quad("Floor", (0.0, 0.0, 0.0), 3.0, 2.0, [helpers.diffuse_material("Floor", (0.6, 0.6, 0.6, 1.0))])
    helpers.add_camera((0.0, -3.5, 2.5), rotation=(math.radians(55.0), 0.0, 0.0), lens=28.0)
    geometry = helpers.export_through_render(scene).geometry
    assert [len(m["transforms"]) for m in geometry.instanced_meshes] == [3]
    assert_same_up_to_rounding(
        render(scene, "path", 8, 5, instancing=True), render(scene, "path", 8, 5, instancing=False)
    )


def test_an_object_space_normal_map_turns_with_each_instance(clean_scene):
    """tests/test_textures.py's plane with an Object-space Normal Map (checked against Cycles
    there, one object) and a linked duplicate turned and mirrored: exported once, the map's
    axes from each instance's matrix in the core; the image is the flattened export's, whose
    axes the add-on fills per object."""
    scene = object_normal_map_scene()
    plane = scene.objects["Plane"]
    twin = bpy.data.objects.new("Twin", plane.data)
    scene.collection.objects.link(twin)
    twin.location, twin.rotation_euler, twin.scale = (0.9, 0.3, -0.2), (0.0, math.radians(25.0), 1.0), (-0.5, 0.6, 1.0)
    plane.location.x = -0.9
    geometry = helpers.export_through_render(scene).geometry
    assert [len(m["transforms"]) for m in geometry.instanced_meshes] == [2]
    a = render(scene, "path", 16, 7, instancing=True)
    assert_same_up_to_rounding(a, render(scene, "path", 16, 7, instancing=False))
    # The gate sees the axes: the instances given the identity's axes (the map read as if in
    # world space) move the image by far more.
    assert np.abs(a - render_world_space_axes(scene)).max() > 0.05


def render_world_space_axes(scene):
    """The scene with its normal map set to World space: the axes every instance would have
    if the core ignored the instances' matrices."""
    normal_map = bpy.data.materials["Mapped"].node_tree.nodes["Normal Map"]
    normal_map.space = "WORLD"
    try:
        return render(scene, "path", 16, 7, instancing=True)
    finally:
        normal_map.space = "OBJECT"


def test_a_non_finite_vertex_of_an_instanced_mesh_is_dropped_with_a_warning(clean_scene):
    scene = helpers.lit_test_scene()
    first = helpers.cube("Cracked", [helpers.diffuse_material("Grey")], size=0.3)
    first.data.vertices[0].co = (float("nan"), 0.0, 0.0)
    second = bpy.data.objects.new("Cracked twin", first.data)
    second.location = (0.8, 0.0, 0.0)
    scene.collection.objects.link(second)
    data = helpers.export_through_render(scene)
    (mesh,) = [m for m in data.geometry.instanced_meshes if len(m["transforms"]) == 2]
    assert np.isfinite(mesh["positions"]).all() and len(mesh["triangles"]) < 12
    assert any("non-finite" in w for w in data.warnings), list(data.warnings)
    image = helpers.render_dial(scene, 16, 16, 2, 1)
    assert np.isfinite(image).all()


# ---------------------------------------------------------------------------
# Geometry-nodes instances read in bulk (sync/instances.py) against the loop over
# object_instances, on each kind of reference the bulk walk resolves.


def geometry_nodes_scene(kind):
    """A 4 m ground scattering ~20 instances (turned, scaled) of what ``kind`` names, lit by a sun:

    - "geometry": an icosphere given a material by Set Material (a GeometrySet's mesh), the
      same tree also on a second, mirrored ground;
    - "object": a textured cube (UVs read) through Object Info, the cube itself also rendered;
    - "collection": a collection (excluded from the view layer, with an instance offset) of a
      cube, a point light and a cube hidden from renders;
    - "nested": a row of three icospheres (instances of instances), and an object that
      scatters cubes of its own through Object Info;
    - "hidden": a cube hidden from renders through Object Info (its instances are rendered, as
      Cycles renders them).
    """
    scene = helpers.factory_empty_scene()
    ground = helpers.quad("Ground", (0.0, 0.0, 0.0), 2.0, 2.0, [helpers.diffuse_material("Ground", (0.5, 0.5, 0.5))])
    red = helpers.diffuse_material("Red", (0.8, 0.1, 0.1))
    if kind == "geometry":
        instance = _set_material(_icosphere, helpers.diffuse_material("Blue", (0.1, 0.1, 0.8)))
    elif kind in ("object", "hidden"):
        painted, _, _ = textured_material("Painted", checker(), inputs="Color", bsdf="ShaderNodeBsdfDiffuse")
        cube = helpers.cube("Source", [painted], size=0.1, location=(0.0, 0.0, 1.0))
        cube.data.uv_layers.new(name="UVMap")
        cube.hide_render = kind == "hidden"
        instance = corpus_scenes._object_instance(cube)
    elif kind == "collection":
        kit = bpy.data.collections.new("Kit")
        scene.collection.children.link(kit)
        helpers.cube("Kit cube", [red], collection=kit, size=0.1, location=(0.3, 0.0, 0.1))
        hidden = helpers.cube("Kit spare", [red], collection=kit, size=0.1, location=(0.5, 0.0, 0.1))
        hidden.hide_render = True
        lamp = bpy.data.objects.new("Kit lamp", bpy.data.lights.new("Kit lamp", "POINT"))
        lamp.data.energy, lamp.location = 2.0, (0.3, 0.0, 0.4)
        kit.objects.link(lamp)
        kit.instance_offset = (0.3, 0.0, 0.0)
        bpy.context.view_layer.layer_collection.children[kit.name].exclude = True
        instance = _collection_instance(kit)
    else:
        instance = _row_of(_icosphere)
        scatterer = helpers.quad("Scatterer", (0.0, 0.0, 0.02), 0.3, 0.3, [red], location=(0.0, 3.0, 0.0))
        pebble = helpers.cube("Pebble", [red], size=0.05, location=(0.0, 0.0, 2.0))
        inner = corpus_scenes.scatter_tree(8.0, corpus_scenes._object_instance(pebble), seed=3)
        scatterer.modifiers.new("Scatter", "NODES").node_group = inner
        ground.modifiers.new("Pebbles", "NODES").node_group = corpus_scenes.scatter_tree(
            0.5, corpus_scenes._object_instance(scatterer), seed=4
        )
    tree = corpus_scenes.scatter_tree(20 / 16.0, instance, seed=1, scale_range=(0.5, 1.5))
    ground.modifiers.new("Scatter", "NODES").node_group = tree
    if kind == "geometry":
        mirrored = helpers.quad("Mirrored", (0.0, 0.0, 0.0), 1.0, 1.0, [red], location=(5.0, 0.0, 0.0))
        mirrored.scale.x = -1.0
        mirrored.modifiers.new("Scatter", "NODES").node_group = tree
    sun = helpers.add_light("Sun", "SUN", energy=3.0, rotation=(0.0, math.radians(40.0), 0.0))
    sun.data.angle = math.radians(1.0)
    helpers.add_camera((0.0, -5.0, 4.0), rotation=(math.radians(50.0), 0.0, 0.0), lens=30.0)
    return scene


def _icosphere(nodes):
    sphere = nodes.new("GeometryNodeMeshIcoSphere")
    sphere.inputs["Radius"].default_value = 0.08
    return sphere.outputs["Mesh"]


def _set_material(make, material):
    def made(nodes):
        node = nodes.new("GeometryNodeSetMaterial")
        node.inputs["Material"].default_value = material
        nodes.id_data.links.new(make(nodes), node.inputs["Geometry"])
        return node.outputs["Geometry"]

    return made


def _collection_instance(collection):
    def made(nodes):
        info = nodes.new("GeometryNodeCollectionInfo")
        info.inputs["Collection"].default_value = collection
        return info.outputs[0]

    return made


def _row_of(make):
    """Instances of ``make``'s geometry on three points along x: a GeometrySet of instances."""

    def made(nodes):
        line = nodes.new("GeometryNodeMeshLine")
        line.inputs["Count"].default_value = 3
        line.inputs["Offset"].default_value = (0.2, 0.0, 0.0)
        on_points = nodes.new("GeometryNodeInstanceOnPoints")
        nodes.id_data.links.new(line.outputs[0], on_points.inputs["Points"])
        nodes.id_data.links.new(make(nodes), on_points.inputs["Instance"])
        return on_points.outputs["Instances"]

    return made


def placed_triangles(data):
    """Every exported triangle, whatever the triangles' and corners' order, as a feature row (its
    centroid, the mean square of its corners' coordinates, its sorted edge lengths: continuous
    in the corners, so float rounding moves it by as little), and its material's name."""
    geometry = data.geometry
    corners = helpers.world_corners(geometry)
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)
    features = np.concatenate([corners.mean(axis=1), (corners**2).mean(axis=1), np.sort(edges, axis=1)], axis=1)
    ids = [geometry.material_ids] + [
        np.tile(m["material_ids"], len(m["transforms"])) for m in geometry.instanced_meshes
    ]
    return features, np.array([data.materials[i]["name"] for i in np.concatenate(ids)])


def assert_same_triangles(a, b):
    """The two exports place the same triangles with the same materials: each of ``a``'s has
    one of ``b``'s within float rounding (1e-5 m on coordinates of a few metres), one to one."""
    (fa, na), (fb, nb) = placed_triangles(a), placed_triangles(b)
    assert len(fa) == len(fb) and len(fa) > 0
    nearest, distance = np.empty(len(fa), dtype=np.int64), np.empty(len(fa))
    for start in range(0, len(fa), 512):
        d = np.abs(fa[start : start + 512, None, :] - fb[None, :, :]).max(axis=2)
        nearest[start : start + 512] = d.argmin(axis=1)
        distance[start : start + 512] = d.min(axis=1)
    assert distance.max() < 1e-5, distance.max()
    assert len(np.unique(nearest)) == len(fa)
    assert (na == nb[nearest]).all()


def light_set(data):
    return sorted((tuple(np.round(light["position"], 4)), tuple(np.round(light["power"], 4))) for light in data.lights)


@pytest.mark.parametrize("kind", ["geometry", "object", "collection", "nested", "hidden"])
def test_geometry_nodes_instances_read_in_bulk_export_what_the_loop_does(clean_scene, kind):
    scene = geometry_nodes_scene(kind)
    bulk = helpers.export_through_render(scene)
    loop = helpers.export_through_render(scene, bulk_instances=False)
    assert bulk.instance_reader == sync.instances.BULK and loop.instance_reader == sync.instances.LOOP
    assert bulk.geometry.instance_count == loop.geometry.instance_count
    assert bulk.geometry.instance_count >= 15
    assert_same_triangles(bulk, loop)
    assert light_set(bulk) == light_set(loop)
    assert set(bulk.warnings) == set(loop.warnings)
    if kind == "object":  # the cube's UVs cross the bulk read as they cross the loop
        uv = [np.concatenate([m["uv_maps"][0] for m in data.geometry.instanced_meshes]) for data in (bulk, loop)]
        np.testing.assert_array_equal(np.sort(uv[0].ravel()), np.sort(uv[1].ravel()))


def test_instancing_the_bulk_read_does_not_resolve_is_read_by_the_loop(clean_scene):
    """Collection-instance empties (instanced_scene) are not geometry-nodes instances."""
    data = helpers.export_through_render(instanced_scene())
    assert data.instance_reader == sync.instances.LOOP
    assert sum(len(m["transforms"]) for m in data.geometry.instanced_meshes) == 9


@pytest.mark.parametrize("kind", ["hidden", "collection"])
def test_geometry_nodes_instances_agree_with_cycles(clean_scene, kind):
    """What the bulk read places is what Cycles renders: the instances of a source hidden from
    renders (Cycles renders them; before, the export dropped them), and a collection's instanced
    cube and point light without its hidden cube."""
    scene = geometry_nodes_scene(kind)
    assert helpers.export_through_render(scene).instance_reader == sync.instances.BULK
    dial_runs = [render(scene, "path", 64, seed) for seed in SEEDS]
    cycles_runs = [cycles_reference.render_cycles(scene, 64, seed, 4) for seed in SEEDS]
    cycles_reference.assert_runs_agree(f"geometry-nodes instances ({kind}), path", dial_runs, cycles_runs, SIZE)
