"""Every object instance of the evaluated depsgraph, read once for the meshes it places, its
lights and the objects whose settings are checked (sync/features.py).

Blender hands instances over through ``depsgraph.object_instances``: one Python item per
instance, about 9 µs each with what the export must ask of it (1 s for a scatter of 100 000).
Geometry-nodes instances can also be read in bulk: ``Object.evaluated_geometry()`` (Blender 4.3
and later) gives the instancer's GeometrySet, whose instances point cloud holds each instance's
4 x 4 transform and the index of what it places (``instance_references()``: a GeometrySet, an
object or a collection), read by one ``foreach_get`` each. ``SceneInstances`` walks those when
every instance of the scene comes from geometry nodes and places only what the walk resolves:

- a GeometrySet's mesh, named and set (holdout, camera visibility) as its instancer, with the
  mesh's own materials, as Blender's object_instances hands it over;
- an object's evaluated mesh (a MESH object; not its own transform: Blender places the object's
  geometry by the instance's transform alone), a light, or an empty;
- a collection without child collections, its objects placed at instance transform x
  translate(-instance offset) x their own matrix_world;
- and, within each of those, their own geometry-nodes instances, to Blender's depth of 8.

Anything else (an object with vertex, face or collection instancing, particles, curve, text,
surface or metaball objects, which Blender presents as separate mesh instances, a collection
with children, older Blender) and the whole scene is read by the loop over object_instances, as
before. Both readers give the same placements up to float rounding and order
(tests/test_instancing.py compares them on each kind of reference).
"""

import numpy as np

# Object types whose evaluated form can be turned into a mesh with to_mesh().
MESH_LIKE_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}

# Object types that have a GeometrySet (evaluated_geometry() refuses the others), so may carry
# geometry-nodes instances.
GEOMETRY_TYPES = {"MESH", "CURVES", "POINTCLOUD", "VOLUME", "GREASEPENCIL"}

# Blender's limit on nested instancing (MAX_DUPLI_RECUR in object_dupli.cc): deeper levels are
# not instanced, so a deeper scene is left to the loop, which applies it.
MAX_INSTANCE_DEPTH = 8

# Readers' names for SceneInstances.reader.
BULK, LOOP = "geometry-nodes bulk read", "object_instances loop"


def slot_materials(obj, mesh):
    """Materials of the object's slots (object-linked slots included), else the mesh's own list."""
    slots = [slot.material for slot in obj.material_slots]
    mesh_materials = list(mesh.materials)
    count = max(len(slots), len(mesh_materials))
    result = []
    for i in range(count):
        material = slots[i] if i < len(slots) else None
        if material is None and i < len(mesh_materials):
            material = mesh_materials[i]
        result.append(material)
    return result


class ObjectMesh:
    """An evaluated object's own geometry, through to_mesh()."""

    __slots__ = ("obj", "name", "kind", "data", "identity")

    def __init__(self, obj, address=None):
        self.obj = obj
        self.name = obj.name
        self.kind = obj.type
        self.data = obj.data
        original = address if address is not None else obj.original.as_pointer()
        self.identity = (original, self.data.as_pointer() if self.data is not None else 0)

    @property
    def settings_object(self):
        """The object whose holdout and camera visibility apply."""
        return self.obj

    def slot_materials(self):
        return slot_materials(self.obj, self.data)

    def open_mesh(self):
        return self.obj.to_mesh()

    def close_mesh(self):
        self.obj.to_mesh_clear()


class GeometryMesh:
    """The mesh of a GeometrySet that a geometry-nodes instancer places."""

    __slots__ = ("geometry", "instancer", "name", "kind", "data", "identity")

    def __init__(self, geometry, instancer):
        self.geometry = geometry  # owns the mesh: kept alive while the mesh is read
        self.instancer = instancer
        self.name = instancer.name
        self.kind = "MESH"
        self.data = geometry.mesh
        self.identity = (instancer.original.as_pointer(), self.data.as_pointer())

    @property
    def settings_object(self):
        return self.instancer

    def slot_materials(self):
        return list(self.data.materials)

    def open_mesh(self):
        return self.data

    def close_mesh(self):
        pass


class _NotBulk(Exception):
    """The scene has instances the bulk walk does not resolve: read it by the loop."""


class SceneInstances:
    """The depsgraph's instances. ``meshes()`` yields (ObjectMesh or GeometryMesh, matrices) per
    placement, matrices being one mathutils Matrix (the loop) or a float64 (N, 4, 4) array of
    world matrices (the bulk read); a source must be read while it is yielded, since the loop's
    temporary objects are reused. ``lights`` ((object name, evaluated Light, world matrix
    rows)) and ``originals`` (address -> original object, for feature warnings) are complete
    once ``meshes()`` has been iterated to its end."""

    def __init__(self, depsgraph, bulk=True):
        self.depsgraph = depsgraph
        self.lights = []
        self.originals = {}
        self._hidden = {}  # original's address -> hide_render
        self._bulk = bulk
        self.reader = None

    def meshes(self):
        placements = self._bulk_placements() if self._bulk else None
        if placements is None:
            self.reader = LOOP
            self.lights, self.originals = [], {}
            yield from self._loop_placements()
            return
        self.reader = BULK
        yield from placements

    def _is_hidden(self, obj, instanced=False):
        """Whether the object is hidden from renders (Object > Visibility > Renders), and its
        original's address. An instance of a hidden object is not hidden: Blender (and Cycles)
        render what geometry nodes place, and a scatter's source is often hidden."""
        original = obj.original
        address = original.as_pointer()
        hidden = self._hidden.get(address)
        if hidden is None:
            hidden = self._hidden[address] = bool(getattr(original, "hide_render", False))
        hidden = hidden and not instanced
        if not hidden:
            self.originals[address] = original
        return hidden, address

    # The loop over object_instances.

    def _loop_placements(self):
        depsgraph = self.depsgraph
        presented = set()
        if any(o.type in MESH_LIKE_TYPES and o.type != "MESH" for o in depsgraph.objects):
            for inst in depsgraph.object_instances:
                if inst.is_instance and inst.object.type == "MESH" and inst.parent is not None:
                    if inst.parent.type in MESH_LIKE_TYPES and inst.parent.type != "MESH":
                        presented.add(inst.parent.original.name_full)
        for inst in depsgraph.object_instances:
            obj = inst.object
            hidden, address = self._is_hidden(obj, inst.is_instance)
            if hidden or not inst.show_self:
                continue
            kind = obj.type
            if kind == "LIGHT":
                # The item and its temporary object are reused: copy what the light export needs.
                self.lights.append((obj.name, obj.data, [list(row) for row in inst.matrix_world]))
                continue
            if kind not in MESH_LIKE_TYPES:
                continue
            if kind != "MESH" and not inst.is_instance and obj.original.name_full in presented:
                continue
            yield ObjectMesh(obj, address), inst.matrix_world.copy()

    # The bulk walk over geometry-nodes instances.

    def _bulk_placements(self):
        """All placements, or None when the loop must read the scene."""
        objects = list(self.depsgraph.objects)
        # Every evaluated object, not only the rendered ones: an instancer that does not render
        # itself (Show Instancer: Render off) is not among depsgraph.objects.
        evaluated = (i for i in self.depsgraph.ids if i.id_type == "OBJECT")
        if not all(_bulk_readable(obj) for obj in evaluated):
            return None
        placements = []
        try:
            for obj in objects:
                self._place_object(obj, np.array(obj.matrix_world, dtype=np.float64)[None], placements, 0, False)
        except _NotBulk:
            return None
        return placements

    def _place_object(self, obj, matrices, placements, depth, instanced):
        """``obj``'s own geometry or light at ``matrices``, and its geometry-nodes instances."""
        hidden, address = self._is_hidden(obj, instanced)
        kind = obj.type
        if not hidden and kind == "MESH":
            placements.append((ObjectMesh(obj, address), matrices))
        elif not hidden and kind == "LIGHT":
            self.lights.extend((obj.name, obj.data, m.tolist()) for m in matrices)
        if kind in GEOMETRY_TYPES:
            self._place_instances(obj.evaluated_geometry(), obj, matrices, placements, depth + 1, hidden)

    def _place_instances(self, geometry, instancer, parents, placements, depth, instancer_hidden):
        cloud = geometry.instances_pointcloud()
        if cloud is None or not len(cloud.points):
            return
        if depth > MAX_INSTANCE_DEPTH:
            raise _NotBulk()
        count = len(cloud.points)
        transforms = np.empty(count * 16, dtype=np.float32)
        cloud.attributes["instance_transform"].data.foreach_get("value", transforms)
        transforms = transforms.reshape(-1, 4, 4).transpose(0, 2, 1).astype(np.float64)  # column-major
        references = np.empty(count, dtype=np.int32)
        cloud.attributes[".reference_index"].data.foreach_get("value", references)
        for index, reference in enumerate(geometry.instance_references()):
            local = transforms[references == index]
            if not len(local):
                continue
            matrices = (parents[:, None] @ local[None]).reshape(-1, 4, 4)
            if isinstance(reference, type(geometry)):  # a GeometrySet
                if reference.mesh is not None and not instancer_hidden:
                    placements.append((GeometryMesh(reference, instancer), matrices))
                self._place_instances(reference, instancer, matrices, placements, depth + 1, instancer_hidden)
            elif hasattr(reference, "instance_offset"):  # a Collection
                self._place_collection(reference, matrices, placements, depth)
            else:
                if not _bulk_readable(reference):
                    raise _NotBulk()
                self._place_object(reference, matrices, placements, depth, True)

    def _place_collection(self, collection, matrices, placements, depth):
        if len(collection.children):
            raise _NotBulk()
        offset = np.identity(4)
        offset[:3, 3] = -np.array(collection.instance_offset, dtype=np.float64)
        for obj in collection.objects:
            if not _bulk_readable(obj):
                raise _NotBulk()
            if getattr(obj.original, "hide_render", False):
                continue  # Blender leaves a collection's hidden objects out of its instances
            own = offset @ np.array(obj.matrix_world, dtype=np.float64)
            self._place_object(obj, matrices @ own, placements, depth, True)


def _bulk_readable(obj):
    """Whether all of ``obj``'s instances and its own geometry can be read by the bulk walk."""
    if not hasattr(obj, "evaluated_geometry"):
        return False
    if obj.is_instancer or getattr(obj, "instance_type", "NONE") != "NONE":  # vertex, face, collection
        return False
    if len(getattr(obj, "particle_systems", ())):
        return False
    return not (obj.type in MESH_LIKE_TYPES and obj.type != "MESH")
