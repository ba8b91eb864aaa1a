"""One Principled sphere filling the view, under a uniform world and beside a lamp: the scenes
of bench/roughness_sweep.py and tests/test_rough_glass.py.

Kinds: metal (white 0.9, Metallic 1), plastic (blue base colour, Specular IOR Level 0.5),
glass (white, Transmission Weight 1). The lamp is Blender's area light, or (``lamp="mesh"``)
an emissive square of the same place and size, which Cycles can be told to reach by BSDF
sampling alone (``cycles_bsdf_sampling_only``).
"""

import math

import bpy

import helpers

LAMP_LOCATION = (2.0, -2.0, 2.5)
LAMP_ROTATION = (math.radians(45), 0.0, math.radians(45))
# The emissive square's strength: about the area light's radiance (300 W over 1 m²: 300 / π
# W/(m² sr) in Blender's convention, 95; a round figure is enough, both renderers get the same).
MESH_LAMP_STRENGTH = 100.0


def build(kind, roughness, size, lamp="area"):
    helpers.factory_empty_scene()
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=1.0)
    sphere = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    material = bpy.data.materials.new("Sphere")
    material.use_nodes = True
    bsdf = material.node_tree.nodes["Principled BSDF"]
    if kind == "metal":
        bsdf.inputs["Metallic"].default_value = 1.0
        bsdf.inputs["Base Color"].default_value = (0.9, 0.9, 0.9, 1.0)
    elif kind == "glass":
        bsdf.inputs["Transmission Weight"].default_value = 1.0
        bsdf.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    else:
        bsdf.inputs["Base Color"].default_value = (0.2, 0.3, 0.6, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    sphere.data.materials.append(material)
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.5
    scene.world = world
    if lamp == "area":
        light = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
        light.data.energy, light.data.size = 300.0, 1.0
        light.location, light.rotation_euler = LAMP_LOCATION, LAMP_ROTATION
        scene.collection.objects.link(light)
    else:
        add_mesh_lamp(scene)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location, camera.rotation_euler = (0.0, -3.2, 0.0), (math.radians(90), 0, 0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def add_mesh_lamp(scene):
    """A 1 m emissive square where the area light would be, emitting on the side the area
    light does (its local -z)."""
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=LAMP_LOCATION, rotation=LAMP_ROTATION)
    plane = bpy.context.active_object
    plane.name = "Lamp"
    plane.scale = (1.0, 1.0, -1.0)
    material = bpy.data.materials.new("Lamp")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.remove(nodes["Principled BSDF"])
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = MESH_LAMP_STRENGTH
    material.node_tree.links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    plane.data.materials.append(material)
    bpy.context.view_layer.update()


def cycles_bsdf_sampling_only(scene):
    """Cycles without light sampling: emissive meshes and the world reached by BSDF samples
    alone. Its rough glass evaluates refraction for direction pairs that no microfacet joins
    (`bsdf_microfacet_eval` checks no refraction configuration: its own TODO), which only
    light sampling asks for; its BSDF sampling never makes them, so this estimator is the one
    of Cycles' that is consistent with its BSDF (docs/benchmarks.md)."""
    for material in bpy.data.materials:
        material.cycles.emission_sampling = "NONE"
    scene.world.cycles.sampling_method = "NONE"
