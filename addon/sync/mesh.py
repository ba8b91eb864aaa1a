"""Geometry: every visible mesh-like object instance -> world-space triangles.

All objects are concatenated into flat arrays (see ``Geometry``). Positions are
transformed by the instance's matrix, shading normals by its inverse transpose; under a
mirroring matrix (negative determinant) the corner order is reversed so that the
geometric normal (from the winding) still agrees with the shading normals.

UV maps and attributes are read only where the materials' textures name them
(``SurfaceInputs``): each named map becomes one (T, 3, 2) array over all triangles, each
attribute one (T, 3, 4), at the triangle's corners; a triangle whose mesh lacks the map or
attribute gets zeros there (with a warning when its own material reads it). Name "" is the
mesh's active render UV map, or its default colour attribute. Normal maps read a UV map's
tangents (Blender's MikkTSpace, ``Mesh.calc_tangents``): (T, 3, 4), the tangent in world space
(turned by the instance's matrix) and the bitangent sign (negated under a mirroring matrix).
"""

import itertools

import numpy as np

from .errors import SyncCancelled
from .material import PASS_THROUGH
from .texture import GENERATED, OBJECT, OBJECT_AXES

# A mesh placed this many times or more is exported once, with its instances' matrices.
INSTANCING_MIN_COUNT = 2

# Instances between two questions to should_stop (Esc) during the export.
STOP_CHECK_INTERVAL = 64


class Geometry:
    """Flat, C-contiguous arrays in the layout dial_core.Scene takes."""

    def __init__(
        self,
        positions,
        triangles,
        normals,
        material_ids,
        object_count,
        uv_maps=(),
        attributes=(),
        tangents=(),
        instanced_meshes=(),
    ):
        self.positions = positions  # float32 (V, 3)
        self.triangles = triangles  # uint32 (T, 3)
        self.normals = normals  # float32 (T, 3, 3) per-corner shading normals
        self.material_ids = material_ids  # uint32 (T,)
        self.object_count = object_count
        self.uv_maps = list(uv_maps)  # float32 (T, 3, 2) per SurfaceInputs.uv_names entry
        self.attributes = list(attributes)  # float32 (T, 3, 4) per SurfaceInputs.attribute_names entry
        self.tangents = list(tangents)  # float32 (T, 3, 4) per SurfaceInputs.tangent_names entry
        # dicts of dial_core's instanced_meshes: a mesh in object space and its instances
        self.instanced_meshes = list(instanced_meshes)

    @property
    def triangle_count(self):
        """The world-space triangles' count (instanced meshes' not included)."""
        return len(self.triangles)

    @property
    def instance_count(self):
        return sum(len(mesh["transforms"]) for mesh in self.instanced_meshes)

    @property
    def instanced_triangle_count(self):
        """Triangles the instances place, each instance's counted."""
        return sum(len(mesh["triangles"]) * len(mesh["transforms"]) for mesh in self.instanced_meshes)

    def used_material_ids(self):
        """Indices of the materials some triangle uses, instanced or not."""
        parts = [self.material_ids] + [mesh["material_ids"] for mesh in self.instanced_meshes]
        return set(int(i) for i in np.unique(np.concatenate(parts)))


class _LocalMesh:
    """One evaluated mesh in object space, read once and reused by all its instances."""

    __slots__ = ("positions", "triangles", "normals", "slot_ids", "slot_materials", "uv", "attributes", "tangents")

    def __init__(
        self, positions, triangles, normals, slot_ids, slot_materials, uv=None, attributes=None, tangents=None
    ):
        self.positions = positions  # float64 (V, 3)
        self.triangles = triangles  # int64 (T, 3)
        self.normals = normals  # float64 (T, 3, 3)
        self.slot_ids = slot_ids  # int64 (T,) material slot per triangle
        self.slot_materials = slot_materials  # list of bpy Material or None, one per slot
        self.uv = uv or {}  # UV slot -> float32 (T, 3, 2)
        self.attributes = attributes or {}  # attribute slot -> float32 (T, 3, 4)
        self.tangents = tangents or {}  # tangent slot -> float32 (T, 3, 4), object space


def _read_local_mesh(source, material_table, warnings):
    """Read a placed mesh (sync/instances.py's ObjectMesh or GeometryMesh) and copy what Dial
    needs; None when it has no triangles. Its materials are converted here, so that the UV maps
    and attributes their textures read are known and copied too."""
    try:
        mesh = source.open_mesh()
    except RuntimeError:
        return None
    if mesh is None:
        return None
    try:
        mesh.calc_loop_triangles()
        tri_count = len(mesh.loop_triangles)
        if tri_count == 0 or len(mesh.vertices) == 0:
            return None
        positions = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", positions)
        triangles = np.empty(tri_count * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", triangles)
        corners = np.empty(tri_count * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("loops", corners)
        slot_ids = np.empty(tri_count, dtype=np.int32)
        mesh.loop_triangles.foreach_get("material_index", slot_ids)
        corner_normals = np.empty(len(mesh.loops) * 3, dtype=np.float32)
        mesh.corner_normals.foreach_get("vector", corner_normals)
        smooth = np.empty(tri_count, dtype=bool)
        mesh.loop_triangles.foreach_get("use_smooth", smooth)
        slot_materials = source.slot_materials()
        uv_slots, attribute_slots, tangent_slots = material_table.slots_read(
            [material_table.index_of(m) for m in slot_materials or [None]]
        )
        names = material_table.surface_inputs
        corners = corners.reshape(-1, 3)
        uv = {slot: _read_uv(mesh, names.uv_names[slot], corners) for slot in uv_slots}
        topology = _Topology(mesh, triangles.reshape(-1, 3), corners)
        attributes = {slot: _read_attribute(mesh, names.attribute_names[slot], topology) for slot in attribute_slots}
        tangents = {slot: _read_tangents(mesh, names.tangent_names[slot], corners) for slot in tangent_slots}
    finally:
        source.close_mesh()

    _warn_missing(source, names.uv_names, uv, "UV map", warnings)
    _warn_missing(source, names.attribute_names, attributes, "attribute", warnings)
    _warn_missing(source, names.tangent_names, tangents, "UV map (for a normal map's tangents)", warnings)
    positions = positions.reshape(-1, 3).astype(np.float64)
    triangles = triangles.reshape(-1, 3).astype(np.int64)
    normals = corner_normals.reshape(-1, 3)[corners].astype(np.float64)
    # A flat face is shaded by each triangle's own normal, as Cycles shades it (Blender's corner
    # normal there is the polygon's, which a non-planar quad's triangles do not share): zero
    # normals, which _normalize_normals replaces by the triangle's.
    normals[~smooth] = 0.0
    slot_ids = slot_ids.astype(np.int64)
    uv = {slot: array for slot, array in uv.items() if array is not None}
    attributes = {slot: array for slot, array in attributes.items() if array is not None}
    tangents = {slot: array for slot, array in tangents.items() if array is not None}
    return _LocalMesh(positions, triangles, normals, slot_ids, slot_materials, uv, attributes, tangents)


def _read_tangents(mesh, name, corners):
    """A UV map's MikkTSpace tangents and bitangent signs at the corners, float32 (T, 3, 4);
    None without the map or where Blender cannot compute them (faces of more than 4 sides)."""
    if not name:
        layer = next((layer for layer in mesh.uv_layers if layer.active_render), None)
        name = layer.name if layer is not None else ""
    if not name or mesh.uv_layers.get(name) is None:
        return None
    try:
        mesh.calc_tangents(uvmap=name)
    except RuntimeError:
        return None
    count = len(mesh.loops)
    tangent, sign = np.empty(count * 3, dtype=np.float32), np.empty(count, dtype=np.float32)
    mesh.loops.foreach_get("tangent", tangent)
    mesh.loops.foreach_get("bitangent_sign", sign)
    values = np.concatenate([tangent.reshape(-1, 3), sign[:, None]], axis=1)
    return values[corners]


class _Topology:
    """How a mesh's triangle corners index its point, corner and face domains."""

    def __init__(self, mesh, vertices, corners):
        self.mesh = mesh
        self.vertices = vertices  # (T, 3) point indices
        self.corners = corners  # (T, 3) corner (loop) indices
        self._faces = None

    @property
    def faces(self):
        if self._faces is None:
            faces = np.empty(len(self.mesh.loop_triangles), dtype=np.int32)
            self.mesh.loop_triangles.foreach_get("polygon_index", faces)
            self._faces = np.repeat(faces[:, None], 3, axis=1)
        return self._faces


def _read_uv(mesh, name, corners):
    """A UV map's (u, v) at the triangles' corners, float32 (T, 3, 2); None without it."""
    if name:
        layer = mesh.uv_layers.get(name)
    else:
        layer = next((layer for layer in mesh.uv_layers if layer.active_render), None)
    if layer is None:
        return None
    values = np.empty(len(mesh.loops) * 2, dtype=np.float32)
    layer.uv.foreach_get("vector", values)
    return values.reshape(-1, 2)[corners]


# Attribute data types -> (foreach_get property, components).
ATTRIBUTE_TYPES = {
    "FLOAT_COLOR": ("color", 4),
    "BYTE_COLOR": ("color", 4),
    "FLOAT_VECTOR": ("vector", 3),
    "FLOAT2": ("vector", 2),
    "FLOAT": ("value", 1),
    "INT": ("value", 1),
    "INT8": ("value", 1),
    "BOOLEAN": ("value", 1),
}


def _read_attribute(mesh, name, topology):
    """An attribute as RGBA at the triangles' corners, float32 (T, 3, 4) (colours linear; a
    scalar repeated in RGB; alpha 1 where it has none); None without it. The Texture
    Coordinate node's Generated and Object coordinates are computed (``_texture_space``)."""
    if name in (GENERATED, OBJECT):
        return _texture_space(mesh, name, topology)
    if name in OBJECT_AXES:  # per instance: sync_geometry writes them (_object_axes)
        return np.zeros(topology.vertices.shape + (4,), dtype=np.float32)
    if not name:
        name = mesh.color_attributes.default_color_name
    attribute = mesh.attributes.get(name) if name else None
    if attribute is None or attribute.data_type not in ATTRIBUTE_TYPES:
        return None
    index = {"POINT": topology.vertices, "CORNER": topology.corners}.get(attribute.domain)
    if index is None and attribute.domain == "FACE":
        index = topology.faces
    if index is None:
        return None
    key, width = ATTRIBUTE_TYPES[attribute.data_type]
    values = np.empty(len(attribute.data) * width, dtype=np.float32)
    attribute.data.foreach_get(key, values)
    values = values.reshape(-1, width)
    rgba = np.ones((len(values), 4), dtype=np.float32)
    if width == 1:
        rgba[:, :3] = values
    else:
        rgba[:, :3] = 0.0
        rgba[:, : min(width, 4)] = values[:, :4]
    return rgba[index]


def _texture_space(mesh, name, topology):
    """Object-space positions at the corners (Object), or mapped to 0..1 over the mesh's
    texture space (Generated: (co - location + size) / (2 size), Blender's auto texture space
    being the evaluated mesh's bounds), as RGBA with alpha 1."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    if name == GENERATED:
        location, size = np.array(mesh.texspace_location), np.array(mesh.texspace_size)
        size = np.where(np.abs(size) > 1e-12, size, 1.0)
        co = (co - location + size) / (2.0 * size)
    rgba = np.ones((len(co), 4), dtype=np.float32)
    rgba[:, :3] = co
    return rgba[topology.vertices]


def _warn_missing(obj, names, arrays, what, warnings):
    for slot, array in arrays.items():
        name = names[slot]
        if array is None:
            label = f"{what} '{name}'" if name else f"active render {what}" if what == "UV map" else "colour attribute"
            warnings.add(f"Object '{obj.name}' has no {label} that a texture reads; it reads 0 there")


def _transform(local, matrix):
    """World-space positions, corner order and normals of one instance, and whether its matrix
    mirrors (the corner order is then reversed)."""
    m = np.array(matrix, dtype=np.float64)
    linear, translation = m[:3, :3], m[:3, 3]
    positions = local.positions @ linear.T + translation
    triangles = local.triangles
    normals = local.normals
    normal_matrix, det = _normal_matrix(linear)
    if normal_matrix is not None:
        normals = normals @ normal_matrix.T
    if det < 0.0:
        triangles = triangles[:, ::-1]
        normals = normals[:, ::-1, :]
    return positions, triangles, normals, det < 0.0


def _normal_matrix(linear):
    """(The inverse transpose of a 3 x 3 linear map, None when it is singular; its determinant),
    as the cofactor matrix / det: np.linalg.inv is slow for many small calls."""
    c0, c1, c2 = linear[:, 0], linear[:, 1], linear[:, 2]
    det = float(np.dot(c0, np.cross(c1, c2)))
    if det == 0.0 or not np.isfinite(det):
        return None, det
    return np.column_stack((np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1))) / det, det


def _normalize_normals(normals, positions, triangles):
    """Unit normals; corners whose normal is degenerate get the triangle's geometric normal."""
    length = np.linalg.norm(normals, axis=2, keepdims=True)
    good = np.isfinite(length) & (length > 1e-20)
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = np.where(good, normals / np.where(good, length, 1.0), 0.0)
    if not good.all():
        p = positions[triangles]
        face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        face_length = np.linalg.norm(face, axis=1, keepdims=True)
        face = np.where(face_length > 0.0, face / np.where(face_length > 0.0, face_length, 1.0), [0.0, 0.0, 1.0])
        normals = np.where(good, normals, face[:, None, :])
    return normals


def holdout_objects(view_layer):
    """Names of the objects in collections set to Holdout in the view layer."""
    names = set()

    def visit(layer_collection, holdout):
        if layer_collection.exclude:
            return
        holdout = holdout or layer_collection.holdout
        if holdout:
            names.update(obj.name_full for obj in layer_collection.collection.objects)
        for child in layer_collection.children:
            visit(child, holdout)

    visit(view_layer.layer_collection, False)
    return names


def camera_settings(obj, holdout_names):
    """(holdout, visible to camera rays) of an object instance: Object > Visibility > Holdout or
    a Holdout collection, and Ray Visibility > Camera."""
    original = obj.original
    holdout = bool(getattr(obj, "is_holdout", False)) or original.name_full in holdout_names
    return holdout, bool(getattr(obj, "visible_camera", True))


def sync_geometry(instances, material_table, warnings, should_stop=None, instancing=True):
    """Read all triangles that ``instances`` (sync/instances.py's SceneInstances) place into one
    ``Geometry``.

    A mesh placed ``INSTANCING_MIN_COUNT`` times or more (linked duplicates, collection,
    vertex and face instances, a geometry-nodes scatter: ``_mesh_key``) is exported once, in
    object space, with its instances' matrices (``_instanced_mesh``; an Object-space Normal
    Map's axes then come from each instance's matrix in the core, not from the axis
    attributes); everything else, and every mesh when ``instancing`` is False, becomes
    world-space triangles.

    ``should_stop()`` is asked before each mesh is read and every STOP_CHECK_INTERVAL
    placements; when it answers True, SyncCancelled is raised, so Esc during the export of a
    large scene ends it there.
    """
    cache = {}  # mesh key -> _LocalMesh, or None for an object without triangles
    key_of = {}  # (original's address, evaluated data's address) -> mesh key
    holdout_names = holdout_objects(instances.depsgraph.view_layer)
    placements = []  # (mesh key, source, world matrices) in the depsgraph's order
    counts, first_source = {}, {}
    for count, (source, matrices) in enumerate(instances.meshes()):
        seen = source.identity
        if seen not in key_of:
            key_of[seen] = _mesh_key(source, holdout_names)
        key = key_of[seen]
        if should_stop is not None and (key not in cache or count % STOP_CHECK_INTERVAL == 0) and should_stop():
            raise SyncCancelled()
        if key not in cache:
            try:
                cache[key] = _read_local_mesh(source, material_table, warnings)
            except Exception as error:  # one odd object must not stop the render
                warnings.add(
                    f"Object '{source.name}': could not read its geometry ({type(error).__name__}: {error}); skipped"
                )
                cache[key] = None
        if cache[key] is None:
            continue
        placements.append((key, source, matrices))
        counts[key] = counts.get(key, 0) + (len(matrices) if isinstance(matrices, np.ndarray) else 1)
        first_source.setdefault(key, source)

    slot_table = {}  # mesh key -> the mesh's material slots as global material indices
    instanced = {}  # mesh key -> the instances' matrices
    for key, source in first_source.items():
        local = cache[key]
        holdout, camera_visible = camera_settings(source.settings_object, holdout_names)
        slot_table[key] = np.array(
            [material_table.index_for_object(m, holdout, camera_visible) for m in local.slot_materials or [None]],
            dtype=np.int64,
        )
        if instancing and counts[key] >= INSTANCING_MIN_COUNT:
            instanced[key] = []

    flat = _FlatParts()
    for key, source, matrices in placements:
        if key in instanced:
            instanced[key].append(matrices)
            continue
        for matrix in matrices if isinstance(matrices, np.ndarray) else [matrices]:
            flat.add(source, cache[key], matrix, slot_table[key], material_table, warnings)
    instanced_meshes = []
    for key, matrices in instanced.items():
        mesh = _instanced_mesh(
            first_source[key], cache[key], _stacked(matrices), slot_table[key], material_table, warnings
        )
        if mesh is not None:
            instanced_meshes.append(mesh)
    return flat.geometry(material_table.surface_inputs, instanced_meshes)


def _stacked(matrices):
    """One float64 (N, 3, 4) array of the top rows of the world matrices in ``matrices``: mathutils
    matrices (from the loop) and (n, 4, 4) arrays (from the bulk read)."""
    singles = [m for m in matrices if not isinstance(m, np.ndarray)]
    parts = [m[:, :3, :] for m in matrices if isinstance(m, np.ndarray)]
    if singles:
        rows = itertools.chain.from_iterable(itertools.chain.from_iterable(singles))  # mathutils rows
        parts.insert(0, np.fromiter(rows, dtype=np.float64, count=16 * len(singles)).reshape(-1, 4, 4)[:, :3, :])
    return np.concatenate(parts)


def _mesh_key(source, holdout_names):
    """What makes two placements the same mesh to Dial: the same evaluated mesh (linked
    duplicates without modifiers of their own share it, as do an object's vertex, face,
    collection and geometry-nodes instances) with the same materials in its slots and the same
    holdout and camera visibility. Other object types are converted per object."""
    if source.kind != "MESH" or not source.identity[1]:
        return ("object",) + source.identity
    addresses = tuple(m.as_pointer() if m is not None else 0 for m in source.slot_materials())
    return ("mesh", source.identity[1], addresses, camera_settings(source.settings_object, holdout_names))


class _FlatParts:
    """World-space triangles of the instances exported one by one, gathered into a Geometry."""

    def __init__(self):
        self.pos, self.tri, self.nrm, self.mat = [], [], [], []
        self.uv, self.attributes, self.tangents = [], [], []  # per object: slot -> corner values
        self.vertex_offset = 0
        self.object_count = 0

    def add(self, obj, local, matrix, slot_to_global, material_table, warnings):
        positions, triangles, normals, mirrored = _transform(local, matrix)
        corner_order = slice(None, None, -1) if mirrored else slice(None)
        uv = {slot: values[:, corner_order] for slot, values in local.uv.items()}
        attributes = {slot: values[:, corner_order] for slot, values in local.attributes.items()}
        tangents = {
            slot: _transform_tangents(values[:, corner_order], matrix, mirrored)
            for slot, values in local.tangents.items()
        }
        _object_axes(attributes, material_table.surface_inputs.attribute_names, matrix)
        with np.errstate(over="ignore", invalid="ignore"):
            positions = positions.astype(np.float32).astype(np.float64)  # what dial_core will see
        keep = _drawable_triangles(obj, positions, triangles, warnings)
        if not keep.any():
            return
        positions = np.where(np.isfinite(positions), positions, 0.0)
        triangles, normals, slot_ids = triangles[keep], normals[keep], local.slot_ids[keep]
        uv, attributes, tangents = _select(uv, keep), _select(attributes, keep), _select(tangents, keep)
        normals = _normalize_normals(normals, positions, triangles)

        slot_ids = np.clip(slot_ids, 0, len(slot_to_global) - 1)
        rendered = slot_to_global[slot_ids] != PASS_THROUGH
        if not rendered.all():
            triangles, normals, slot_ids = triangles[rendered], normals[rendered], slot_ids[rendered]
            uv, attributes = _select(uv, rendered), _select(attributes, rendered)
            tangents = _select(tangents, rendered)
            if not len(triangles):
                return

        self.pos.append(positions.astype(np.float32))
        self.tri.append((triangles + self.vertex_offset).astype(np.uint32))
        self.nrm.append(normals.astype(np.float32))
        self.mat.append(slot_to_global[slot_ids].astype(np.uint32))
        self.uv.append(uv)
        self.attributes.append(attributes)
        self.tangents.append(tangents)
        self.vertex_offset += len(positions)
        self.object_count += 1

    def geometry(self, names, instanced_meshes):
        object_count = self.object_count + sum(len(m["transforms"]) for m in instanced_meshes)
        if not self.tri:
            return Geometry(
                np.zeros((0, 3), dtype=np.float32),
                np.zeros((0, 3), dtype=np.uint32),
                np.zeros((0, 3, 3), dtype=np.float32),
                np.zeros((0,), dtype=np.uint32),
                object_count,
                [np.zeros((0, 3, 2), dtype=np.float32) for _ in names.uv_names],
                [np.zeros((0, 3, 4), dtype=np.float32) for _ in names.attribute_names],
                [np.zeros((0, 3, 4), dtype=np.float32) for _ in names.tangent_names],
                instanced_meshes,
            )
        counts = [len(part) for part in self.tri]
        return Geometry(
            np.ascontiguousarray(np.concatenate(self.pos), dtype=np.float32),
            np.ascontiguousarray(np.concatenate(self.tri), dtype=np.uint32),
            np.ascontiguousarray(np.concatenate(self.nrm), dtype=np.float32),
            np.ascontiguousarray(np.concatenate(self.mat), dtype=np.uint32),
            object_count,
            [_gather(self.uv, counts, slot, 2) for slot in range(len(names.uv_names))],
            [_gather(self.attributes, counts, slot, 4) for slot in range(len(names.attribute_names))],
            [_gather(self.tangents, counts, slot, 4) for slot in range(len(names.tangent_names))],
            instanced_meshes,
        )


def _drawable_triangles(obj, positions, triangles, warnings):
    """Mask of the triangles that can be hit: finite corners (the others are reported) and a
    non-zero area."""
    finite_vertex = np.isfinite(positions).all(axis=1)
    keep = finite_vertex[triangles].all(axis=1)
    if not keep.all():
        warnings.add(
            f"Object '{obj.name}': {int((~keep).sum())} triangles with non-finite (NaN/Inf) "
            f"vertex coordinates were skipped"
        )
    p = np.where(finite_vertex[:, None], positions, 0.0)[triangles]
    with np.errstate(over="ignore", invalid="ignore"):
        area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return keep & np.isfinite(area2) & (area2 > 0.0)


def _instanced_mesh(obj, local, transforms, slot_to_global, material_table, warnings):
    """One dict of dial_core's ``instanced_meshes``: the mesh in object space (as float32, the
    triangles that can be hit, the rendered slots') and its instances' matrices (3 x 4 rows,
    float32; non-finite ones reported and left out). None when nothing of it is left."""
    positions = local.positions.astype(np.float32).astype(np.float64)
    keep = _drawable_triangles(obj, positions, local.triangles, warnings)
    slot_ids = np.clip(local.slot_ids, 0, len(slot_to_global) - 1)
    keep &= slot_to_global[slot_ids] != PASS_THROUGH
    finite = np.isfinite(transforms).all(axis=(1, 2))
    if not finite.all():
        warnings.add(f"Object '{obj.name}': {int((~finite).sum())} instances with non-finite matrices were skipped")
        transforms = transforms[finite]
    if not keep.any() or not len(transforms):
        return None
    positions = np.where(np.isfinite(positions), positions, 0.0)
    triangles = local.triangles[keep]
    names = material_table.surface_inputs

    def slots(values, count, width):
        return [
            np.ascontiguousarray(
                values[slot][keep] if slot in values else np.zeros((int(keep.sum()), 3, width)), dtype=np.float32
            )
            for slot in range(count)
        ]

    return {
        "positions": positions.astype(np.float32),
        "triangles": triangles.astype(np.uint32),
        "normals": _normalize_normals(local.normals[keep], positions, triangles).astype(np.float32),
        "material_ids": slot_to_global[slot_ids[keep]].astype(np.uint32),
        "uv_maps": slots(local.uv, len(names.uv_names), 2),
        "color_attributes": slots(local.attributes, len(names.attribute_names), 4),
        "tangents": slots(local.tangents, len(names.tangent_names), 4),
        "transforms": np.ascontiguousarray(transforms, dtype=np.float32),
    }


def _object_axes(attributes, names, matrix):
    """Fills the object-axis slots (an Object-space Normal Map's frame) with the instance's
    normal matrix columns, the world-space image of each object axis for normals."""
    slots = [slot for slot in attributes if names[slot] in OBJECT_AXES]
    if not slots:
        return
    normal_matrix, _det = _normal_matrix(np.array(matrix, dtype=np.float64)[:3, :3])
    if normal_matrix is None:
        normal_matrix = np.zeros((3, 3))
    for slot in slots:
        axis = OBJECT_AXES.index(names[slot])
        values = np.ones(attributes[slot].shape, dtype=np.float32)
        values[..., :3] = normal_matrix[:, axis]
        attributes[slot] = values


def _transform_tangents(values, matrix, mirrored):
    """Object-space tangents and signs -> world space: the tangent by the instance's linear map
    (a tangent is a direction on the surface, not a normal), the sign negated if it mirrors."""
    linear = np.array(matrix, dtype=np.float64)[:3, :3]
    out = values.astype(np.float64)
    out[..., :3] = out[..., :3] @ linear.T
    if mirrored:
        out[..., 3] = -out[..., 3]
    return out.astype(np.float32)


def _select(arrays, mask):
    return {slot: values[mask] for slot, values in arrays.items()}


def _gather(parts, counts, slot, width):
    """One slot's corner values over all objects' triangles, zeros where an object has none."""
    pieces = [part.get(slot) for part in parts]
    pieces = [p if p is not None else np.zeros((n, 3, width), dtype=np.float32) for p, n in zip(pieces, counts)]
    return np.ascontiguousarray(np.concatenate(pieces), dtype=np.float32)
