"""The scene camera -> dial_core camera dict (thin lens, Blender's sensor fit and shift)."""

import numpy as np

from .errors import SyncError


def _orthonormal_camera_matrix(matrix_world):
    """Camera-to-world with the scale removed, as Cycles does (a mirroring scale still mirrors)."""
    m = np.array([list(row) for row in matrix_world], dtype=np.float64)
    for axis in range(3):
        length = np.linalg.norm(m[:3, axis])
        if length > 1e-30:
            m[:3, axis] /= length
    m[3] = (0.0, 0.0, 0.0, 1.0)
    return m


def focus_distance(camera_data, camera_matrix, depsgraph):
    """Focus distance in metres; with a focus object, measured along the camera's view axis."""
    dof = camera_data.dof
    target = dof.focus_object
    if target is None:
        return max(float(dof.focus_distance), 1e-5)
    target_eval = target.evaluated_get(depsgraph)
    target_position = np.array(target_eval.matrix_world.translation, dtype=np.float64)
    subtarget = getattr(dof, "focus_subtarget", "")
    if subtarget and target_eval.type == "ARMATURE" and target_eval.pose is not None:
        bone = target_eval.pose.bones.get(subtarget)
        if bone is not None:
            world = np.array([list(r) for r in target_eval.matrix_world], dtype=np.float64)
            target_position = (world @ np.append(np.array(bone.head, dtype=np.float64), 1.0))[:3]
    view_axis = -camera_matrix[:3, 2]
    return max(abs(float(np.dot(target_position - camera_matrix[:3, 3], view_axis))), 1e-5)


def sync_camera(depsgraph, warnings):
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    camera_object = scene.camera
    if camera_object is None:
        raise SyncError(f"Scene '{scene.name}' has no active camera")
    camera_object = camera_object.evaluated_get(depsgraph)
    if camera_object.type != "CAMERA":
        raise SyncError(f"The active camera '{camera_object.name}' of scene '{scene.name}' is not a camera object")
    cam = camera_object.data
    matrix = _orthonormal_camera_matrix(camera_object.matrix_world)

    if cam.type == "ORTHO":
        camera_type = "ortho"
    else:
        camera_type = "persp"
        if cam.type != "PERSP":
            warnings.add(
                f"Camera '{camera_object.name}': {cam.type} cameras are not supported; rendered as perspective"
            )

    dof = None
    if cam.dof.use_dof and cam.dof.aperture_fstop > 0.0:
        if camera_type == "ortho":
            warnings.add(f"Camera '{camera_object.name}': depth of field is ignored for orthographic cameras")
        else:
            dof = {
                "focus_distance": focus_distance(cam, matrix, depsgraph),
                "fstop": float(cam.dof.aperture_fstop),
                "blades": int(cam.dof.aperture_blades),
                "rotation": float(cam.dof.aperture_rotation),
                "ratio": float(cam.dof.aperture_ratio),
            }

    render = scene.render
    return {
        "type": camera_type,
        "matrix": [float(v) for v in matrix.reshape(-1)],
        "lens": float(cam.lens),
        "sensor_width": float(cam.sensor_width),
        "sensor_height": float(cam.sensor_height),
        "sensor_fit": str(cam.sensor_fit),
        "shift_x": float(cam.shift_x),
        "shift_y": float(cam.shift_y),
        "ortho_scale": float(cam.ortho_scale),
        "clip_start": float(cam.clip_start),
        "clip_end": float(cam.clip_end),
        "pixel_aspect": (float(render.pixel_aspect_x), float(render.pixel_aspect_y)),
        "dof": dof,
    }


def camera_for_view(camera, matrix_world, shift_x):
    """The camera dict of one multiview eye: Blender's per-view model matrix
    (RenderEngine.camera_model_matrix) and horizontal shift (camera_shift_x) in place of the
    camera object's own."""
    matrix = _orthonormal_camera_matrix(matrix_world)
    return dict(camera, matrix=[float(v) for v in matrix.reshape(-1)], shift_x=float(shift_x))
