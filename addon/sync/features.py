"""Blender features a scene may use that Dial does not model: each is named once per render
in a warning (object and feature), so that nothing a user set is ignored silently.

Object types Dial cannot turn into triangles (hair curves, point clouds, volume objects,
grease pencil) are skipped by the mesh export and reported here; so are per-object settings
(ray visibility other than the camera's, shadow catcher, light and shadow linking, hair
particles) and render settings (motion blur). Holdout and camera visibility are modelled
(sync/mesh.py, the core's CameraResponse). Material-level features (volumes, displacement, unknown
nodes) are reported by the material export.
"""

# Object types skipped by the mesh export, with the words a user knows them by.
UNRENDERED_TYPES = {
    "CURVES": "hair curves",
    "POINTCLOUD": "point clouds",
    "VOLUME": "volume objects",
    "GPENCIL": "grease pencil",
    "GREASEPENCIL": "grease pencil",
}

# Camera visibility is modelled (camera rays pass the object); these are not.
RAY_VISIBILITY = (
    ("visible_diffuse", "diffuse"),
    ("visible_glossy", "glossy"),
    ("visible_transmission", "transmission"),
    ("visible_shadow", "shadow"),
)


# Objects that are never surfaces, whose ray visibility and holdout mean nothing.
NOT_SURFACES = {"CAMERA", "EMPTY", "ARMATURE", "LATTICE", "SPEAKER", "LIGHT_PROBE"}


def light_visibility_warnings(obj):
    """Dial's lights are invisible to camera rays and seen by every other ray, as Blender's are
    by default; other visibility settings are reported."""
    name = obj.name
    messages = []
    if getattr(obj, "visible_camera", False):
        messages.append(f"Light '{name}': camera visibility is not modelled; the light stays invisible to the camera")
    hidden = [label for attribute, label in RAY_VISIBILITY if not getattr(obj, attribute, True)]
    if hidden:
        messages.append(f"Light '{name}': ray visibility is not modelled; it lights {', '.join(hidden)} rays too")
    return messages


def linking_warnings(obj):
    """Light and shadow linking of an emitter (a light or an emissive object)."""
    linking = getattr(obj, "light_linking", None)
    messages = []
    if linking is not None:
        if getattr(linking, "receiver_collection", None) is not None:
            messages.append(f"Object '{obj.name}': light linking is not modelled; it lights every object")
        if getattr(linking, "blocker_collection", None) is not None:
            messages.append(f"Object '{obj.name}': shadow linking is not modelled; every object casts its shadows")
    return messages


def object_feature_warnings(obj):
    """Warnings for one (original) object's settings that Dial does not model."""
    name = obj.name
    messages = []
    kind = UNRENDERED_TYPES.get(obj.type)
    if kind is not None:
        messages.append(f"Object '{name}': {kind} are not rendered by Dial; skipped")
    if obj.type in NOT_SURFACES:
        return messages
    messages.extend(linking_warnings(obj))
    if obj.type == "LIGHT":
        return messages + light_visibility_warnings(obj)
    hidden = [label for attribute, label in RAY_VISIBILITY if not getattr(obj, attribute, True)]
    if hidden:
        messages.append(
            f"Object '{name}': ray visibility is not modelled; it is visible to {', '.join(hidden)} rays too"
        )
    if getattr(obj, "is_shadow_catcher", False):
        messages.append(f"Object '{name}': shadow catcher is not modelled; rendered as a normal object")
    for system in getattr(obj, "particle_systems", ()):
        settings = system.settings
        if settings.type == "HAIR" and settings.render_type == "PATH":
            messages.append(f"Object '{name}': hair particles ('{system.name}') are not rendered by Dial; skipped")
    return messages


def sync_feature_warnings(depsgraph, instances, warnings):
    """Adds a warning for each unmodelled feature the evaluated scene uses: its render settings,
    and those of each object ``instances`` (sync/instances.py) met."""
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    if scene.render.use_motion_blur:
        warnings.add("Motion blur is not modelled; objects are rendered at the frame's time")
    if getattr(scene.render, "use_freestyle", False):
        warnings.add("Freestyle lines are not drawn by Dial")
    for original in instances.originals.values():
        warnings.extend(object_feature_warnings(original))
