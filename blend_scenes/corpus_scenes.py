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
    box_textured_sky  the same box on a 100 m grey ground, lit only by Blender's Sky Texture
                      (MODEL: Multiple Scattering, its default, Single Scattering or
                      Preetham): a sun 30 degrees high turned 60 degrees from +Y (with its
                      disc), Background Strength 0.05 (a clear day's sky is about 20 times as
                      bright as the grey world above; Preetham, which has no disc, Strength 1),
                      so the box casts its shadow on the ground towards the lower left.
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
    scattered_boxes   BoxTextured scattered 150 times over an 8 m grey ground by a
                      geometry-nodes tree (Distribute Points on Faces, Object Info as instance,
                      random turns about z and scales 0.2-0.45), the source box in a collection
                      the view layer excludes; Lambertian as box_textured, lit by a sun and a
                      grey world. Dial exports the box once with the 150 matrices.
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


def sky_world(scene, model, sun_elevation_degrees, sun_rotation_degrees, strength=1.0):
    """Blender's Sky Texture of type MODEL (its node's other settings at their defaults) as the
    scene's world. (Blender 5 has no Vector input on the physical skies: the sun's rotation
    turns them.)"""
    world = bpy.data.worlds.new("Sky")
    scene.world = world
    nodes, links = world.node_tree.nodes, world.node_tree.links
    sky = nodes.new("ShaderNodeTexSky")
    sky.sky_type = model
    e, r = math.radians(sun_elevation_degrees), math.radians(sun_rotation_degrees)
    sky.sun_elevation, sky.sun_rotation = e, r
    # The analytic skies take the sun as a vector: the same direction.
    sky.sun_direction = (math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e))
    links.new(sky.outputs["Color"], nodes["Background"].inputs["Color"])
    nodes["Background"].inputs["Strength"].default_value = strength
    return world


def _grey_ground(scene, half_size):
    mesh = bpy.data.meshes.new("Ground")
    h = half_size
    mesh.from_pydata([(-h, -h, 0), (h, -h, 0), (h, h, 0), (-h, h, 0)], [], [(0, 1, 2, 3)])
    ground = bpy.data.objects.new("Ground", mesh)
    scene.collection.objects.link(ground)
    grey = bpy.data.materials.new("Ground")
    principled = grey.node_tree.nodes["Principled BSDF"]
    principled.inputs["Base Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    principled.inputs["Specular IOR Level"].default_value = 0.0
    mesh.materials.append(grey)
    return ground


def box_textured_sky(model="MULTIPLE_SCATTERING"):
    scene = box_textured()
    for obj in [o for o in scene.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    box = next(o for o in scene.objects if o.type == "MESH")
    box.location.z = 0.5  # the 1 m box stands on the ground
    # Wide enough that the camera sees no sky below the horizon beyond it.
    _grey_ground(scene, 50.0)
    _camera(scene, (2.1, -2.8, 1.8), (0.0, 0.0, 0.35), lens=35.0)
    # Preetham has no sun disc and a sky about as bright as the grey world: Strength 1.
    sky_world(scene, model, 30.0, 60.0, strength=1.0 if model == "PREETHAM" else 0.05)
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


def scattered_boxes():
    scene = _empty_scene()
    bpy.ops.import_scene.gltf(filepath=corpus_file("BoxTextured.glb"))
    box = next(o for o in scene.objects if o.type == "MESH")
    for material in bpy.data.materials:
        for node in material.node_tree.nodes:
            if node.bl_idname == "ShaderNodeBsdfPrincipled":
                node.inputs["Specular IOR Level"].default_value = 0.0
    # The imported box is the scatter's source, in a collection the view layer excludes, as
    # a user keeps the originals of a scatter out of the render.
    source = bpy.data.collections.new("Scatter source")
    scene.collection.children.link(source)
    for collection in list(box.users_collection):
        collection.objects.unlink(box)
    source.objects.link(box)
    bpy.context.view_layer.layer_collection.children[source.name].exclude = True
    ground = _grey_ground(scene, 4.0)
    # 150 boxes on the 8 m x 8 m ground, turned at random and scaled 0.2-0.45 (the box is 1 m).
    tree = scatter_tree(150 / 64.0, _object_instance(box), seed=7, scale_range=(0.2, 0.45))
    ground.modifiers.new("Scatter", "NODES").node_group = tree
    _camera(scene, (0.0, -5.0, 3.2), (0.0, -0.2, 0.0), lens=35.0)
    _world(scene, (0.6, 0.7, 0.8), 0.5)
    _sun(scene, (math.radians(40.0), 0.0, math.radians(30.0)), 2.5)
    scene.view_settings.view_transform = "Standard"
    return scene


def scatter_tree(density, instance, seed=0, scale_range=None):
    """Geometry nodes: the mesh kept, and instances of the geometry ``instance(nodes)`` makes
    (an output socket) at random points of it (Distribute Points on Faces, ``density`` per m²).
    With ``scale_range`` (low, high) each is also turned about z at random and scaled within
    it."""
    tree = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    given, output = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    points = nodes.new("GeometryNodeDistributePointsOnFaces")
    points.distribute_method = "RANDOM"
    points.inputs["Density"].default_value = density
    points.inputs["Seed"].default_value = seed
    on_points = nodes.new("GeometryNodeInstanceOnPoints")
    join = nodes.new("GeometryNodeJoinGeometry")
    links.new(given.outputs[0], points.inputs["Mesh"])
    links.new(points.outputs["Points"], on_points.inputs["Points"])
    links.new(instance(nodes), on_points.inputs["Instance"])
    if scale_range is not None:
        angle = nodes.new("FunctionNodeRandomValue")
        angle.data_type = "FLOAT_VECTOR"
        angle.inputs["Max"].default_value = (0.0, 0.0, 2.0 * math.pi)
        angle.inputs["Seed"].default_value = seed + 1
        size = nodes.new("FunctionNodeRandomValue")
        size.data_type = "FLOAT"
        size.inputs["Min"].default_value, size.inputs["Max"].default_value = scale_range
        size.inputs["Seed"].default_value = seed + 2
        links.new(angle.outputs["Value"], on_points.inputs["Rotation"])
        links.new(size.outputs["Value"], on_points.inputs["Scale"])
    links.new(on_points.outputs["Instances"], join.inputs[0])
    links.new(given.outputs[0], join.inputs[0])
    links.new(join.outputs[0], output.inputs[0])
    return tree


def _object_instance(source):
    """An Object Info node's geometry of ``source``, as an instance (scatter_tree's ``instance``)."""

    def make(nodes):
        info = nodes.new("GeometryNodeObjectInfo")
        info.inputs["Object"].default_value = source
        info.inputs["As Instance"].default_value = True
        return info.outputs["Geometry"]

    return make


# Width over height where a scene is wider than square (docs' gallery; the tests render 64²).
ASPECT = {"alpha_cutouts": 2.0}

SCENES = {
    "box_textured": box_textured,
    "box_textured_hdri": box_textured_hdri,
    "box_textured_sky": box_textured_sky,
    "damaged_helmet": damaged_helmet,
    "alpha_cutouts": alpha_cutouts,
    "scattered_boxes": scattered_boxes,
}
