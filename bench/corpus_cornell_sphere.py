"""A scene this project did not build: ../shared/corpus/CornellBox-Sphere.obj (McGuire's archive,
CC BY 3.0; its walls have Ks 0.5, so Blender's OBJ importer makes them glossy Principled) through
Blender's OBJ importer, with an emissive quad under the ceiling (this copy has no light) and a
camera at the open side. Prints the image means of dial (defaults, 16 seeds of 128 passes),
path (2 × 2048 passes) and Cycles (2 × 1024 samples) at 64²:

    .venv/bin/python bench/corpus_cornell_sphere.py
"""

import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import cycles_reference  # noqa: E402
import helpers  # noqa: E402
from dial.engine.core import import_core  # noqa: E402
from dial.engine.session import build_core_scene  # noqa: E402

CORPUS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "corpus")
core = import_core()
helpers.factory_empty_scene()
bpy.ops.wm.obj_import(filepath=os.path.join(CORPUS, "CornellBox-Sphere.obj"))
scene = bpy.context.scene
objs = [o for o in scene.objects if o.type == "MESH"]
lo = np.min([np.min([o.matrix_world @ v.co for v in o.data.vertices], axis=0) for o in objs], axis=0)
hi = np.max([np.max([o.matrix_world @ v.co for v in o.data.vertices], axis=0) for o in objs], axis=0)
# An emissive quad just under the ceiling, facing down (this copy of the OBJ has no light).
cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
top = hi[2]
s = 0.12 * (hi[0] - lo[0])
mesh = bpy.data.meshes.new("Lamp")
z = top - 0.005 * (hi[2] - lo[2])
mesh.from_pydata(
    [(cx - s, cy - s, z), (cx + s, cy - s, z), (cx + s, cy + s, z), (cx - s, cy + s, z)], [], [(0, 3, 2, 1)]
)
lamp = bpy.data.objects.new("Lamp", mesh)
scene.collection.objects.link(lamp)
mat = bpy.data.materials.new("LampMat")
mat.use_nodes = True
nt = mat.node_tree
em = nt.nodes.new("ShaderNodeEmission")
em.inputs["Strength"].default_value = 40.0
nt.links.new(em.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
mesh.materials.append(mat)
cam_data = bpy.data.cameras.new("Cam")
cam = bpy.data.objects.new("Cam", cam_data)
scene.collection.objects.link(cam)
d = hi - lo
# Blender's importer turns the OBJ's y-up into z-up: the box is open towards -y.
cam.location = (cx, lo[1] - 1.9 * d[0], lo[2] + 0.5 * d[2])
cam.rotation_euler = (math.radians(90), 0, 0)
cam_data.lens = 35
scene.camera = cam
S = 64
scene.render.resolution_x = scene.render.resolution_y = S
scene.render.resolution_percentage = 100
cs = build_core_scene(helpers.export_through_render(scene))
scene.render.resolution_x = scene.render.resolution_y = S


def run(integ, passes, seed, **kw):
    t = time.time()
    ss = core.Session(cs, S, S, integrator=integ, max_passes=passes, seed=seed, max_bounces=12, **kw)
    ss.start()
    ss.wait()
    return ss.image()[..., :3].astype(np.float64), time.time() - t


ref = np.mean([run("path", 2048, 100 + k)[0] for k in range(2)], axis=0)
cyc = np.mean([cycles_reference.render_cycles(scene, 1024, k, 12) for k in range(2)], axis=0)
print("path mean", ref.mean(), "cycles/path", cyc.mean() / ref.mean())
for label, kw in [("new defaults", {})]:
    r = [run("dial", 128, s, **kw) for s in range(16)]
    means = np.array([x[0].mean() / ref.mean() for x in r])
    m = np.mean([x[0] for x in r], axis=0)
    print(
        label,
        "dial/path %.4f +- %.4f (seed spread/sqrt(n))" % (means.mean(), means.std(ddof=1) / 4),
        "dial/cycles",
        m.mean() / cyc.mean(),
        "s",
        np.mean([x[1] for x in r]),
    )
