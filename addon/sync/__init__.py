"""Blender data -> plain arrays and dicts for dial_core, one module per Blender datatype.

``sync_depsgraph(depsgraph)`` reads an evaluated depsgraph once and returns a
``SceneData``; nothing here imports dial_core, so the export can be inspected on its own.
"""

from .camera import camera_for_view, sync_camera
from .errors import SyncCancelled, SyncError
from .features import sync_feature_warnings
from .image import ImageTable
from .instances import SceneInstances
from .light import sync_lights
from .material import MaterialTable, default_material_dict, emits
from .mesh import sync_geometry
from .texture import SurfaceInputs
from .world import sync_world

__all__ = ["SceneData", "camera_for_view", "SyncCancelled", "SyncError", "SyncWarnings", "sync_depsgraph"]


class SyncWarnings:
    """Problems found while reading Blender data, reported by the engine.

    An ordered set: the same message from many objects is reported once.
    """

    def __init__(self):
        self._messages = {}

    def add(self, message):
        self._messages.setdefault(message, None)

    def extend(self, messages):
        for message in messages:
            self.add(message)

    def __iter__(self):
        return iter(self._messages)

    def __len__(self):
        return len(self._messages)

    def __bool__(self):
        return bool(self._messages)


class SceneData:
    """Everything dial_core.Scene takes, plus the warnings found on the way."""

    def __init__(self, geometry, materials, lights, world, camera, warnings, transparent_background=False):
        self.geometry = geometry
        # Film > Transparent: camera rays see no world (alpha 0 there); the world still lights.
        self.transparent_background = transparent_background
        self.materials = materials
        self.lights = lights
        self.world = world
        self.camera = camera
        self.warnings = warnings
        self.images = []  # image dicts the materials' textures look up (sync/image.py)
        self.environment = None  # the world's Environment Texture for dial_core (sync/world.py)
        self.instance_reader = None  # how the instances were read (sync/instances.py)

    @property
    def positions(self):
        return self.geometry.positions

    @property
    def triangles(self):
        return self.geometry.triangles

    @property
    def normals(self):
        return self.geometry.normals

    @property
    def uv_maps(self):
        return self.geometry.uv_maps

    @property
    def color_attributes(self):
        return self.geometry.attributes

    @property
    def material_ids(self):
        return self.geometry.material_ids

    def is_empty_of_light(self):
        emissive = any(emits(self.materials[i]) for i in self.geometry.used_material_ids())
        return not self.lights and self.world is None and self.environment is None and not emissive

    def summary(self):
        geometry = self.geometry
        instanced = (
            f" and {geometry.instanced_triangle_count} in {geometry.instance_count} instances of "
            f"{len(geometry.instanced_meshes)} meshes"
            if geometry.instanced_meshes
            else ""
        )
        return (
            f"{geometry.triangle_count} triangles{instanced} from {geometry.object_count} objects, "
            f"{len(self.materials)} materials, {len(self.lights)} lights, "
            f"world {'black' if self.world is None else tuple(round(c, 4) for c in self.world)}"
            + self._environment_summary()
        )

    def _environment_summary(self):
        if self.environment is None:
            return ""
        if "sky" in self.environment:
            return f", {self.environment['sky']['model'].replace('_', ' ')} sky"
        return f", environment '{self.environment['image']['name']}'"


def sync_depsgraph(depsgraph, should_stop=None, instancing=True, bulk_instances=True):
    """Read the evaluated scene of ``depsgraph``. Raises SyncError when it cannot be rendered,
    SyncCancelled when ``should_stop()`` turns True during the export. ``instancing`` False
    exports every instance as world-space triangles (``sync_geometry``); ``bulk_instances``
    False reads every scene's instances by the loop over object_instances
    (sync/instances.py), to compare the two readers."""
    warnings = SyncWarnings()
    camera = sync_camera(depsgraph, warnings)
    material_table = MaterialTable(warnings, SurfaceInputs(ImageTable(warnings)))
    instances = SceneInstances(depsgraph, bulk=bulk_instances)
    geometry = sync_geometry(instances, material_table, warnings, should_stop, instancing)
    lights = sync_lights(instances, warnings)
    world, environment = sync_world(depsgraph, warnings)
    sync_feature_warnings(depsgraph, instances, warnings)
    materials = material_table.materials
    if not materials:
        materials = [default_material_dict()]  # an empty scene still gets a valid table
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    transparent = bool(scene.render.film_transparent)
    data = SceneData(geometry, materials, lights, world, camera, warnings, transparent)
    data.images = material_table.surface_inputs.images.images
    data.environment = environment
    data.instance_reader = instances.reader
    if data.is_empty_of_light():
        warnings.add("The scene has no lights, no emissive materials and a black world: the image will be black")
    return data
