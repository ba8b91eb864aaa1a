"""Scenes built from the public models in blend_scenes/corpus/ (SOURCES.md) with Blender's own
importers, plus the camera, lights and world a user would add. Each function starts from
Blender's factory settings, builds one scene into the current file and returns it.

    box_textured      Khronos' BoxTextured (glTF): a 1 m cube with the Cesium logo on Base
                      Color, seen from a corner, lit by a sun and a grey world. Specular IOR
                      Level is set to 0, so that its surface is Lambertian in both Dial and
                      Cycles (the physics both share) and the image shows the texture alone.
    box_textured_hdri the same box lit only by an HDRI bpy ships (forest.exr, Strength 1,
                      turned 60 degrees about z by a Mapping node): the forest is the
                      background, the light and the reflections' colour.
    damaged_helmet    Khronos' DamagedHelmet (glTF), as the importer makes it: a Principled
                      BSDF with Base Color, metal/roughness (Separate Color), Normal Map and
                      Emission Color textures on one UV map, seen from the front, lit only by
                      bpy's courtyard.exr HDRI.
    alpha_cutouts     Khronos' AlphaBlendModeTest (glTF): panels whose Base Color image has an
                      alpha ramp, cut at 0.25, 0.5 and 0.75 (glTF alphaMode MASK, which the
                      importer wires as Alpha = 1 - (alpha < cutoff)), one blended (Alpha from
                      the image) and one opaque, on a textured bed; lit by a low sun from
                      behind the camera's left, so the cut-outs' shadows fall on the bed, and a
                      grey world. Metallic is unlinked and Specular IOR Level set to 0, so
                      every surface is Lambertian in both Dial and Cycles (the bed keeps its
                      Normal Map).
"""

import math
import os

import bpy

CORPUS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def corpus_file(name):
    return os.path.join(CORPUS, name)


def _empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def _camera(scene, location, target, lens=50.0):
    data = bpy.data.cameras.new("Camera")
    data.lens = lens
    camera = bpy.data.objects.new("Camera", data)
    scene.collection.objects.link(camera)
    camera.location = location
    direction = [t - p for t, p in zip(target, location)]
    from mathutils import Vector

    camera.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    return camera


def _world(scene, color, strength):
    world = bpy.data.worlds.new("World")
    scene.world = world
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (*color, 1.0)
    background.inputs["Strength"].default_value = strength
    return world


def _sun(scene, rotation, strength, angle_degrees=2.0):
    data = bpy.data.lights.new("Sun", "SUN")
    data.energy = strength
    data.angle = math.radians(angle_degrees)
    sun = bpy.data.objects.new("Sun", data)
    sun.rotation_euler = rotation
    scene.collection.objects.link(sun)
    return sun


def box_textured():
    scene = _empty_scene()
    bpy.ops.import_scene.gltf(filepath=corpus_file("BoxTextured.glb"))
    for material in bpy.data.materials:
        for node in material.node_tree.nodes:
            if node.bl_idname == "ShaderNodeBsdfPrincipled":
                node.inputs["Specular IOR Level"].default_value = 0.0
    _camera(scene, (2.0, -2.6, 1.7), (0.0, 0.0, 0.0), lens=60.0)
    _world(scene, (0.6, 0.7, 0.8), 0.5)
    _sun(scene, (math.radians(50.0), 0.0, math.radians(30.0)), 2.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def hdri_world(scene, name, rotation_z_degrees, strength=1.0):
    """One of the HDRIs bpy ships (studiolights/world/NAME) as the scene's world: an
    Environment Texture on Generated coordinates through a Mapping node turned about z."""
    world = bpy.data.worlds.new("HDRI")
    scene.world = world
    nodes, links = world.node_tree.nodes, world.node_tree.links
    environment = nodes.new("ShaderNodeTexEnvironment")
    folder = bpy.utils.system_resource("DATAFILES", path="studiolights/world")
    environment.image = bpy.data.images.load(os.path.join(folder, name))
    coords, mapping = nodes.new("ShaderNodeTexCoord"), nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(rotation_z_degrees))
    links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], environment.inputs["Vector"])
    links.new(environment.outputs["Color"], nodes["Background"].inputs["Color"])
    nodes["Background"].inputs["Strength"].default_value = strength
    return world


def box_textured_hdri():
    scene = box_textured()
    for obj in [o for o in scene.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    hdri_world(scene, "forest.exr", 60.0)
    return scene


def damaged_helmet():
    scene = _empty_scene()
    bpy.ops.import_scene.gltf(filepath=corpus_file("DamagedHelmet.glb"))
    _camera(scene, (0.0, -4.2, 0.3), (0.0, 0.0, 0.0), lens=50.0)
    hdri_world(scene, "courtyard.exr", 0.0)
    scene.view_settings.view_transform = "Standard"
    return scene


def alpha_cutouts():
    scene = _empty_scene()
    bpy.ops.import_scene.gltf(filepath=corpus_file("AlphaBlendModeTest.glb"))
    for material in bpy.data.materials:
        tree = material.node_tree
        for node in tree.nodes:
            if node.bl_idname == "ShaderNodeBsdfPrincipled":
                for link in list(node.inputs["Metallic"].links):
                    tree.links.remove(link)
                node.inputs["Metallic"].default_value = 0.0
                node.inputs["Specular IOR Level"].default_value = 0.0
    _camera(scene, (0.75, -5.5, 1.6), (0.75, 0.0, 0.9), lens=35.0)
    _world(scene, (0.5, 0.55, 0.6), 0.6)
    _sun(scene, (math.radians(55.0), 0.0, math.radians(-25.0)), 3.0, angle_degrees=1.0)
    scene.view_settings.view_transform = "Standard"
    return scene


# Width over height where a scene is wider than square (docs' gallery; the tests render 64²).
ASPECT = {"alpha_cutouts": 2.0}

SCENES = {
    "box_textured": box_textured,
    "box_textured_hdri": box_textured_hdri,
    "damaged_helmet": damaged_helmet,
    "alpha_cutouts": alpha_cutouts,
}
