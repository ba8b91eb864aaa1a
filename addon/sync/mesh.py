"""Geometry: every visible mesh-like object instance -> world-space triangles.

All objects are concatenated into flat arrays (see ``Geometry``). Positions are
transformed by the instance's matrix, shading normals by its inverse transpose; under a
mirroring matrix (negative determinant) the corner order is reversed so that the
geometric normal (from the winding) still agrees with the shading normals.
"""

import numpy as np

from .errors import SyncCancelled
from .material import PASS_THROUGH

# Object types whose evaluated form can be turned into a mesh with to_mesh().
MESH_LIKE_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}


class Geometry:
    """Flat, C-contiguous arrays in the layout dial_core.Scene takes."""

    def __init__(self, positions, triangles, normals, material_ids, object_count):
        self.positions = positions  # float32 (V, 3)
        self.triangles = triangles  # uint32 (T, 3)
        self.normals = normals  # float32 (T, 3, 3) per-corner shading normals
        self.material_ids = material_ids  # uint32 (T,)
        self.object_count = object_count

    @property
    def triangle_count(self):
        return len(self.triangles)


class _LocalMesh:
    """One evaluated mesh in object space, read once and reused by all its instances."""

    __slots__ = ("positions", "triangles", "normals", "slot_ids", "slot_materials")

    def __init__(self, positions, triangles, normals, slot_ids, slot_materials):
        self.positions = positions  # float64 (V, 3)
        self.triangles = triangles  # int64 (T, 3)
        self.normals = normals  # float64 (T, 3, 3)
        self.slot_ids = slot_ids  # int64 (T,) material slot per triangle
        self.slot_materials = slot_materials  # list of bpy Material or None, one per slot


def _slot_materials(obj, mesh):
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


def _read_local_mesh(obj):
    """Evaluate ``obj`` to a mesh and copy what Dial needs; None when it has no triangles."""
    try:
        mesh = obj.to_mesh()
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
        slot_materials = _slot_materials(obj, mesh)
    finally:
        obj.to_mesh_clear()

    positions = positions.reshape(-1, 3).astype(np.float64)
    triangles = triangles.reshape(-1, 3).astype(np.int64)
    normals = corner_normals.reshape(-1, 3)[corners.reshape(-1, 3)].astype(np.float64)
    slot_ids = slot_ids.astype(np.int64)
    return _LocalMesh(positions, triangles, normals, slot_ids, slot_materials)


def _transform(local, matrix):
    """World-space positions, corner order and normals of one instance."""
    m = np.array(matrix, dtype=np.float64)
    linear, translation = m[:3, :3], m[:3, 3]
    positions = local.positions @ linear.T + translation
    triangles = local.triangles
    normals = local.normals
    c0, c1, c2 = linear[:, 0], linear[:, 1], linear[:, 2]
    det = float(np.dot(c0, np.cross(c1, c2)))
    if det != 0.0 and np.isfinite(det):
        # inverse transpose = cofactor matrix / det (np.linalg.inv is slow for many small calls)
        normal_matrix = np.column_stack((np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1))) / det
        normals = normals @ normal_matrix.T
    if det < 0.0:
        triangles = triangles[:, ::-1]
        normals = normals[:, ::-1, :]
    return positions, triangles, normals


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


def _iter_mesh_instances(depsgraph):
    """(object, world matrix) for each visible mesh-like object instance in the depsgraph.

    Blender presents the evaluated mesh of curve, text, surface and metaball objects as a
    separate MESH instance whose parent is that object (all of them in 5.0; in 4.x surfaces
    and metaballs were their own geometry). Such objects are converted with to_mesh() only
    when no MESH instance stands for them, so nothing is exported twice.
    """
    presented = set()
    for inst in depsgraph.object_instances:
        if inst.is_instance and inst.object.type == "MESH" and inst.parent is not None:
            if inst.parent.type in MESH_LIKE_TYPES and inst.parent.type != "MESH":
                presented.add(inst.parent.original.name_full)

    for inst in depsgraph.object_instances:
        if not inst.show_self:
            continue
        obj = inst.object
        if obj.type not in MESH_LIKE_TYPES:
            continue
        if obj.type != "MESH" and not inst.is_instance and obj.original.name_full in presented:
            continue
        if getattr(obj.original, "hide_render", False):
            continue
        matrix = [list(row) for row in inst.matrix_world]  # the instance item is reused: copy now
        yield obj, matrix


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


def sync_geometry(depsgraph, material_table, warnings, should_stop=None):
    """Read all triangles of the depsgraph into one ``Geometry``.

    ``should_stop()`` is asked before each object; when it answers True, SyncCancelled is
    raised, so Esc during the export of a large scene ends it there.
    """
    cache = {}
    holdout_names = holdout_objects(depsgraph.view_layer)
    pos_parts, tri_parts, nrm_parts, mat_parts = [], [], [], []
    vertex_offset = 0
    object_count = 0

    for obj, matrix in _iter_mesh_instances(depsgraph):
        if should_stop is not None and should_stop():
            raise SyncCancelled()
        data = obj.data
        key = (obj.as_pointer(), data.as_pointer() if data is not None else 0)
        if key not in cache:
            try:
                cache[key] = _read_local_mesh(obj)
            except Exception as error:  # one odd object must not stop the render
                warnings.add(
                    f"Object '{obj.name}': could not read its geometry ({type(error).__name__}: {error}); skipped"
                )
                cache[key] = None
        local = cache[key]
        if local is None:
            continue

        positions, triangles, normals = _transform(local, matrix)
        with np.errstate(over="ignore", invalid="ignore"):
            positions = positions.astype(np.float32).astype(np.float64)  # what dial_core will see

        finite_vertex = np.isfinite(positions).all(axis=1)
        keep = finite_vertex[triangles].all(axis=1)
        if not keep.all():
            warnings.add(
                f"Object '{obj.name}': {int((~keep).sum())} triangles with non-finite (NaN/Inf) "
                f"vertex coordinates were skipped"
            )
            positions = np.where(finite_vertex[:, None], positions, 0.0)
        p = positions[triangles]
        area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        keep &= np.isfinite(area2) & (area2 > 0.0)  # zero-area triangles can never be hit
        if not keep.any():
            continue
        triangles, normals, slot_ids = triangles[keep], normals[keep], local.slot_ids[keep]
        normals = _normalize_normals(normals, positions, triangles)

        slot_materials = local.slot_materials or [None]
        holdout, camera_visible = camera_settings(obj, holdout_names)
        slot_to_global = np.array(
            [material_table.index_for_object(m, holdout, camera_visible) for m in slot_materials], dtype=np.int64
        )
        slot_ids = np.clip(slot_ids, 0, len(slot_to_global) - 1)
        rendered = slot_to_global[slot_ids] != PASS_THROUGH
        if not rendered.all():
            triangles, normals, slot_ids = triangles[rendered], normals[rendered], slot_ids[rendered]
            if not len(triangles):
                continue

        pos_parts.append(positions.astype(np.float32))
        tri_parts.append((triangles + vertex_offset).astype(np.uint32))
        nrm_parts.append(normals.astype(np.float32))
        mat_parts.append(slot_to_global[slot_ids].astype(np.uint32))
        vertex_offset += len(positions)
        object_count += 1

    if not tri_parts:
        return Geometry(
            np.zeros((0, 3), dtype=np.float32),
            np.zeros((0, 3), dtype=np.uint32),
            np.zeros((0, 3, 3), dtype=np.float32),
            np.zeros((0,), dtype=np.uint32),
            0,
        )
    return Geometry(
        np.ascontiguousarray(np.concatenate(pos_parts), dtype=np.float32),
        np.ascontiguousarray(np.concatenate(tri_parts), dtype=np.uint32),
        np.ascontiguousarray(np.concatenate(nrm_parts), dtype=np.float32),
        np.ascontiguousarray(np.concatenate(mat_parts), dtype=np.uint32),
        object_count,
    )
