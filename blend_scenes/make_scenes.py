"""Build Dial's sample scenes from Blender's factory settings and save them as .blend files.

    .venv/bin/python blend_scenes/make_scenes.py [--out DIR] [NAME ...]

Every scene: render engine DIAL, camera, Principled / Diffuse / Glass / Emission nodes,
view transform Standard with look None, world black unless stated below.

    cornell_box         red/green/white diffuse box (2 m), emissive ceiling quad, two blocks
    cornell_spheres     the same box with a mirror sphere and a glass sphere (IOR 1.5)
    caustic             glass sphere on a diffuse plane, small emissive quad low to the side
    roughness_spheres   ten metal spheres, kappa 0, 0.1, 0.199, 0.3 ... 0.9 (roughness_from_kappa),
                        front row kappa < 0.5 (as in the paper's Figure 9); world dim grey 0.02
    depth_of_field      85 mm f/1.4, 6 blades: objects 1.2 to 5 m away, focus object the middle
                        sphere (2.5 m); sun, world dim blue-grey, small emitters 10 m back (bokeh)
    lights_room         open-topped room lit by a point, a spot, a sun and an area light
    lamp_in_glass       the Cornell room (no ceiling light) lit only by an emissive sphere inside a
                        thick glass shell (outer radius 0.35 m, inner 0.27 m, IOR 1.5), like the
                        paper's Figure 1: every light path leaves through two refractions
    prism               Newton's experiment: a strip of light shines through a 60 degree glass prism
                        (IOR 1.7, Abbe number 20: material.dial.dispersion_abbe, and Blender's
                        Dispersion input 1/20 where it exists) set in a slot of a black wall; the
                        spectrum falls on a white screen; world dim grey 0.04
    floor_contact       five diffuse spheres and a cube standing on a diffuse floor under an emissive
                        quad, world dim grey 0.05: contact shadows and the light between the
                        objects and the floor, where the clamp of reflected VPLs bites
    closed_room         a closed diffuse room (the camera inside) with a mirror sphere and a glass
                        sphere, lit by a small emissive quad on the ceiling: every wall is lit
                        indirectly, and much light reaches the ceiling through the spheres
    roughness_sweep     two rows of Principled spheres at roughness 0.1, 0.2, 0.3, 0.5, 0.8 on a
                        diffuse floor: grey metal (0.9) at the back, blue plastic in front; an area
                        light and a grey world 0.3 (the Cycles cross-check's rough reflections)
"""

import argparse
import importlib.util
import math
import os
import sys

import bpy  # first: bmesh and mathutils come with it

import bmesh
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def import_dial():
    """The add-on as the package ``dial``: installed (pip install -e .) or straight from addon/."""
    try:
        import dial
    except ImportError:
        spec = importlib.util.spec_from_file_location(
            "dial", os.path.join(REPO, "addon", "__init__.py"),
            submodule_search_locations=[os.path.join(REPO, "addon")],
        )
        dial = importlib.util.module_from_spec(spec)
        sys.modules["dial"] = dial
        spec.loader.exec_module(dial)
    if not dial.is_registered():
        dial.register()
    return dial


# ---------------------------------------------------------------------------
# Building blocks


def new_scene(name, resolution=(256, 256), world_color=(0.0, 0.0, 0.0), world_strength=1.0):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import_dial()
    scene = bpy.context.scene
    scene.name = name
    scene.render.engine = 'DIAL'
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.frame_current = 1

    world = bpy.data.worlds.new(name + " World")
    background = world.node_tree.nodes.get("Background")
    background.inputs["Color"].default_value = (*world_color, 1.0)
    background.inputs["Strength"].default_value = world_strength
    world.color = world_color
    scene.world = world
    return scene


def link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def mesh_object(name, vertices, faces, materials, material_indices=None, smooth=False, **transform):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in vertices], [], faces)
    for material in materials:
        mesh.materials.append(material)
    if material_indices is not None:
        mesh.polygons.foreach_set("material_index", material_indices)
    if smooth:
        mesh.shade_smooth()
    mesh.update()
    obj = link(bpy.data.objects.new(name, mesh))
    _apply_transform(obj, **transform)
    return obj


def bmesh_object(name, build, material, smooth=False, **transform):
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    build(bm)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    if smooth:
        mesh.shade_smooth()
    obj = link(bpy.data.objects.new(name, mesh))
    _apply_transform(obj, **transform)
    return obj


def sphere(name, radius, location, material, segments=64, rings=32):
    def build(bm):
        bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings, radius=radius)

    return bmesh_object(name, build, material, smooth=True, location=location)


def box(name, size, location, material, rotation_z=0.0):
    """An axis-aligned cube of edge 1 scaled to ``size`` by the object (non-uniform scale on purpose)."""

    def build(bm):
        bmesh.ops.create_cube(bm, size=1.0)

    return bmesh_object(
        name, build, material, location=location, rotation=(0.0, 0.0, rotation_z), scale=size
    )


def quad_vertices(center, u, v):
    """Four corners, counter-clockwise about u x v (the face normal)."""
    c, u, v = Vector(center), Vector(u), Vector(v)
    return [c - u - v, c + u - v, c + u + v, c - u + v]


def plane(name, half_size, material, location=(0.0, 0.0, 0.0)):
    vertices = quad_vertices((0, 0, 0), (half_size, 0, 0), (0, half_size, 0))
    return mesh_object(name, vertices, [(0, 1, 2, 3)], [material], location=location)


def aimed_quad(name, half_u, half_v, position, target, material):
    """A quad whose normal (+Z of the object) points from ``position`` to ``target``."""
    vertices = quad_vertices((0, 0, 0), (half_u, 0, 0), (0, half_v, 0))
    obj = mesh_object(name, vertices, [(0, 1, 2, 3)], [material], location=position)
    obj.rotation_mode = 'QUATERNION'
    obj.rotation_quaternion = (Vector(target) - Vector(position)).to_track_quat('Z', 'Y')
    return obj


def _apply_transform(obj, location=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0)):
    obj.location = location
    obj.rotation_euler = rotation
    obj.scale = scale


def aim(obj, target):
    """Point an object's -Z (cameras, lights) at ``target``."""
    direction = Vector(target) - obj.location
    obj.rotation_mode = 'QUATERNION'
    obj.rotation_quaternion = direction.to_track_quat('-Z', 'Y')


def camera(location, target=None, rotation=None, lens=50.0):
    data = bpy.data.cameras.new("Camera")
    data.lens = lens
    data.sensor_fit = 'AUTO'
    data.clip_start = 0.05
    data.clip_end = 200.0
    obj = link(bpy.data.objects.new("Camera", data))
    obj.location = location
    if target is not None:
        aim(obj, target)
    elif rotation is not None:
        obj.rotation_euler = rotation
    bpy.context.scene.camera = obj
    return obj


def light(name, kind, location, energy, color=(1.0, 1.0, 1.0), target=None, rotation=None, **settings):
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    data.color = color
    for key, value in settings.items():
        setattr(data, key, value)
    obj = link(bpy.data.objects.new(name, data))
    obj.location = location
    if target is not None:
        aim(obj, target)
    elif rotation is not None:
        obj.rotation_euler = rotation
    return obj


# Materials ------------------------------------------------------------------


def _material(name):
    material = bpy.data.materials.new(name)
    tree = material.node_tree
    for node in list(tree.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            tree.nodes.remove(node)
    return material, tree, tree.nodes["Material Output"]


def _connect(material, tree, output, node, color):
    node.location = (-300, 300)
    tree.links.new(node.outputs[0], output.inputs["Surface"])
    material.diffuse_color = (*color[:3], 1.0)
    return material


def diffuse(name, color):
    material, tree, output = _material(name)
    node = tree.nodes.new("ShaderNodeBsdfDiffuse")
    node.inputs["Color"].default_value = (*color, 1.0)
    node.inputs["Roughness"].default_value = 0.0
    return _connect(material, tree, output, node, color)


def principled(name, color, roughness=0.5, metallic=0.0, specular_level=0.5, ior=1.5):
    material, tree, output = _material(name)
    node = tree.nodes.new("ShaderNodeBsdfPrincipled")
    node.inputs["Base Color"].default_value = (*color, 1.0)
    node.inputs["Roughness"].default_value = roughness
    node.inputs["Metallic"].default_value = metallic
    node.inputs["Specular IOR Level"].default_value = specular_level
    node.inputs["IOR"].default_value = ior
    material.roughness = roughness
    material.metallic = metallic
    return _connect(material, tree, output, node, color)


def glossy(name, color, roughness=0.0):
    """A Glossy BSDF: reflectance = colour at every angle in Cycles and in Dial (no Fresnel)."""
    material, tree, output = _material(name)
    node = tree.nodes.new("ShaderNodeBsdfGlossy")
    node.inputs["Color"].default_value = (*color, 1.0)
    node.inputs["Roughness"].default_value = roughness
    return _connect(material, tree, output, node, color)


def glass(name, ior=1.5, roughness=0.0, color=(1.0, 1.0, 1.0), abbe=0.0):
    """A Glass BSDF; ``abbe`` > 0 makes it dispersive with that Abbe number: Blender's own
    Dispersion input (1/abbe) where this Blender has one, and Dial's material setting always."""
    material, tree, output = _material(name)
    node = tree.nodes.new("ShaderNodeBsdfGlass")
    node.inputs["Color"].default_value = (*color, 1.0)
    node.inputs["Roughness"].default_value = roughness
    node.inputs["IOR"].default_value = ior
    if abbe > 0.0:
        material.dial.dispersion_abbe = abbe
        socket = node.inputs.get("Dispersion")
        if socket is not None:
            socket.default_value = 1.0 / abbe
    return _connect(material, tree, output, node, color)


def emission(name, strength, color=(1.0, 1.0, 1.0)):
    material, tree, output = _material(name)
    node = tree.nodes.new("ShaderNodeEmission")
    node.inputs["Color"].default_value = (*color, 1.0)
    node.inputs["Strength"].default_value = strength
    return _connect(material, tree, output, node, color)


# ---------------------------------------------------------------------------
# Scenes

CORNELL_WHITE = (0.73, 0.73, 0.73)
CORNELL_RED = (0.63, 0.065, 0.05)
CORNELL_GREEN = (0.14, 0.45, 0.091)


def quads_object(name, quads, materials):
    """One object of quads given as (center, u, v, material slot), each counter-clockwise about u x v."""
    vertices, faces, indices = [], [], []
    for center, u, v, slot in quads:
        start = len(vertices)
        vertices += quad_vertices(center, u, v)
        faces.append((start, start + 1, start + 2, start + 3))
        indices.append(slot)
    return mesh_object(name, vertices, faces, materials, material_indices=indices)


def cornell_shell(light_strength=15.0, ceiling_light=True):
    """The 2 m box (open front, one object with three material slots), ceiling light and camera."""
    white, red, green = diffuse("White", CORNELL_WHITE), diffuse("Red", CORNELL_RED), diffuse("Green", CORNELL_GREEN)
    faces_spec = [
        ((0, 0, 0), (1, 0, 0), (0, 1, 0), 0),  # floor, normal +Z
        ((0, 0, 2), (0, 1, 0), (1, 0, 0), 0),  # ceiling, normal -Z
        ((0, 1, 1), (1, 0, 0), (0, 0, 1), 0),  # back wall, normal -Y
        ((-1, 0, 1), (0, 1, 0), (0, 0, 1), 1),  # left wall (red), normal +X
        ((1, 0, 1), (0, 0, 1), (0, 1, 0), 2),  # right wall (green), normal -X
    ]
    quads_object("Cornell Box", faces_spec, [white, red, green])

    if ceiling_light:
        lamp = emission("Ceiling Light", light_strength)
        vertices = quad_vertices((0, 0, 1.98), (0, 0.3, 0), (0.3, 0, 0))  # normal -Z, 0.6 x 0.6 m
        mesh_object("Ceiling Light", vertices, [(0, 1, 2, 3)], [lamp])

    camera((0.0, -3.6, 1.0), rotation=(math.radians(90.0), 0.0, 0.0), lens=45.0)
    return white


def make_cornell_box():
    scene = new_scene("Cornell Box")
    white = cornell_shell()
    box("Tall Block", (0.6, 0.6, 1.2), (0.35, 0.3, 0.6), white, rotation_z=math.radians(15.0))
    box("Short Block", (0.6, 0.6, 0.6), (-0.35, -0.35, 0.3), white, rotation_z=math.radians(-17.0))
    return scene


def make_cornell_spheres():
    scene = new_scene("Cornell Spheres")
    cornell_shell()
    # A Glossy BSDF rather than a metallic Principled: Cycles tints metals with an F82 Fresnel
    # that Dial does not model, and this scene is a cross-check of the shared physics.
    mirror = glossy("Mirror", (0.9, 0.9, 0.9), roughness=0.0)
    sphere("Mirror Sphere", 0.42, (-0.45, 0.35, 0.42), mirror)
    sphere("Glass Sphere", 0.42, (0.45, -0.3, 0.42), glass("Glass", ior=1.5, roughness=0.0))
    return scene


def make_caustic():
    scene = new_scene("Caustic")
    plane("Ground", 5.0, diffuse("Ground", (0.8, 0.8, 0.8)))
    sphere("Glass Sphere", 0.5, (0.0, 0.0, 0.5), glass("Glass", ior=1.5, roughness=0.0))
    aimed_quad("Small Light", 0.15, 0.15, (-3.0, 0.0, 2.5), (0.0, 0.0, 0.5), emission("Light", 300.0))
    camera((1.2, -3.4, 1.6), target=(0.45, 0.0, 0.25), lens=50.0)
    return scene


def make_lamp_in_glass():
    scene = new_scene("Lamp in Glass")
    white = cornell_shell(ceiling_light=False)
    box("Short Block", (0.5, 0.5, 0.5), (-0.45, -0.3, 0.25), white, rotation_z=math.radians(-17.0))
    center = (0.1, 0.15, 1.15)
    shell = glass("Thick Glass", ior=1.5, roughness=0.0)
    sphere("Glass Shell Outside", 0.35, center, shell)

    def inner(bm):
        # Faces turned inwards: the glass lies outside this sphere, so its front faces the lamp.
        bmesh.ops.create_uvsphere(bm, u_segments=64, v_segments=32, radius=0.27)
        bmesh.ops.reverse_faces(bm, faces=bm.faces)

    bmesh_object("Glass Shell Inside", inner, shell, smooth=True, location=center)
    sphere("Lamp", 0.12, center, emission("Lamp", 60.0), segments=32, rings=16)
    return scene


ROUGHNESS_KAPPAS = (0.0, 0.1, 0.199, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


def make_roughness_spheres():
    scene = new_scene("Roughness Spheres", resolution=(256, 192), world_color=(0.02, 0.02, 0.02))
    plane("Floor", 8.0, diffuse("Floor", (0.5, 0.5, 0.5)))
    for i, kappa in enumerate(ROUGHNESS_KAPPAS):
        row, column = divmod(i, 5)  # front row: kappa 0 .. 0.4
        roughness = import_dial().sync.material.roughness_from_kappa(kappa)
        metal = principled(f"Metal kappa {kappa:g}", (0.95, 0.64, 0.54), roughness=roughness, metallic=1.0)
        sphere(f"Sphere kappa {kappa:g}", 0.4, (-2.0 + column, row * 1.2, 0.4), metal)
    light(
        "Area Light", 'AREA', (0.0, -2.5, 4.0), 200.0, target=(0.0, 0.6, 0.4),
        shape='RECTANGLE', size=3.0, size_y=1.5,
    )
    camera((0.0, -5.0, 2.6), target=(0.0, 0.6, 0.3), lens=40.0)
    return scene


def make_depth_of_field():
    scene = new_scene("Depth of Field", world_color=(0.03, 0.035, 0.05))
    plane("Floor", 20.0, diffuse("Floor", (0.6, 0.6, 0.6)))
    colors = [(0.8, 0.2, 0.15), (0.9, 0.6, 0.1), (0.2, 0.6, 0.25), (0.15, 0.35, 0.8), (0.6, 0.25, 0.7)]
    depths = (1.2, 1.8, 2.5, 3.5, 5.0)  # metres in front of the camera; the middle one is in focus
    camera_y = -2.5
    focus = None
    for i, (color, depth) in enumerate(zip(colors, depths)):
        x, y = -0.15 + 0.1 * i, camera_y + depth
        material = principled(f"Paint {i}", color, roughness=0.4)
        if i % 2 == 0:
            obj = sphere(f"Sphere {i}", 0.12, (x, y, 0.12), material)
        else:
            obj = box(f"Cube {i}", (0.2, 0.2, 0.2), (x, y, 0.1), material, rotation_z=math.radians(30.0))
        if i == 2:
            focus = obj
    glow = emission("Bokeh Light", 60.0, (1.0, 0.85, 0.6))
    for i in range(5):  # ~10 m away: their out-of-focus discs show the hexagonal aperture
        sphere(f"Bokeh {i}", 0.04, (-1.2 + 0.6 * i, 8.0, 0.9 + 0.25 * (i % 2)), glow, segments=16, rings=8)
    light("Sun", 'SUN', (0, 0, 10), 3.0, rotation=(math.radians(45.0), 0.0, math.radians(30.0)), angle=math.radians(1.0))

    cam = camera((0.0, camera_y, 0.45), target=(0.0, 0.0, 0.25), lens=85.0)
    dof = cam.data.dof
    dof.use_dof = True
    dof.focus_object = focus
    dof.aperture_fstop = 1.4
    dof.aperture_blades = 6
    dof.aperture_rotation = 0.0
    dof.aperture_ratio = 1.0
    return scene


def make_lights_room():
    scene = new_scene("Lights Room")
    white = diffuse("Plaster", (0.8, 0.8, 0.8))
    faces_spec = [  # 6 m wide, 8 m deep, 3 m high, open towards the sky
        ((0, -1, 0), (3, 0, 0), (0, 4, 0)),  # floor, normal +Z
        ((0, 3, 1.5), (3, 0, 0), (0, 0, 1.5)),  # back wall, normal -Y
        ((-3, -1, 1.5), (0, 4, 0), (0, 0, 1.5)),  # left wall, normal +X
        ((3, -1, 1.5), (0, 0, 1.5), (0, 4, 0)),  # right wall, normal -X
    ]
    vertices, faces = [], []
    for center, u, v in faces_spec:
        start = len(vertices)
        vertices += quad_vertices(center, u, v)
        faces.append((start, start + 1, start + 2, start + 3))
    mesh_object("Room", vertices, faces, [white])  # no ceiling: the sun shines in from above
    # Diffuse objects: this room is the cross-check of Blender's light units against Cycles,
    # so it keeps to physics both renderers share (Lambertian surfaces).
    box("Pedestal", (0.8, 0.8, 0.8), (0.0, 0.8, 0.4), diffuse("Clay", (0.7, 0.45, 0.3)))
    sphere("Ball", 0.35, (1.6, 0.2, 0.35), diffuse("Blue", (0.2, 0.35, 0.8)))

    light("Point", 'POINT', (-1.8, 0.3, 1.2), 40.0, color=(1.0, 0.85, 0.7), shadow_soft_size=0.1)
    light(
        "Spot", 'SPOT', (1.6, 0.2, 2.8), 200.0, color=(0.75, 0.85, 1.0), target=(1.6, 0.2, 0.0),
        spot_size=math.radians(45.0), spot_blend=0.15, shadow_soft_size=0.05,
    )
    light("Sun", 'SUN', (0, 0, 8), 1.0, rotation=(math.radians(35.0), 0.0, math.radians(-30.0)), angle=math.radians(1.0))
    light(
        # 1.4 m from the back wall: within about 0.4 m of an area light, at grazing angles,
        # Cycles gives a few per cent less than Lambert's closed form, which Dial matches
        # (rust/dial/tests/emitters.rs); the cross-check is about the units, not that.
        "Area", 'AREA', (0.0, 1.6, 2.6), 50.0, color=(1.0, 0.9, 0.8), target=(0.0, 0.0, 0.0),
        shape='RECTANGLE', size=1.2, size_y=0.4,
    )
    camera((0.0, -4.7, 1.7), target=(0.0, 0.5, 0.8), lens=24.0)
    return scene


PRISM_ANGLE = math.radians(60.0)


def prism_profile(center, circumradius, apex_direction):
    """The (x, z) corners of an equilateral triangle, the apex first, towards ``apex_direction`` (radians)."""
    cx, cz = center
    return [
        (cx + circumradius * math.cos(apex_direction + k * 2.0 * math.pi / 3.0),
         cz + circumradius * math.sin(apex_direction + k * 2.0 * math.pi / 3.0))
        for k in range(3)
    ]


def extruded_prism(name, profile, half_length, material):
    """A closed prism: the (x, z) triangle ``profile`` extruded along y by +-half_length, faces outwards."""

    def build(bm):
        front = [bm.verts.new((x, -half_length, z)) for x, z in profile]
        back = [bm.verts.new((x, half_length, z)) for x, z in profile]
        bm.faces.new(front)
        bm.faces.new(back)
        for i in range(3):
            j = (i + 1) % 3
            bm.faces.new((front[i], front[j], back[j], back[i]))
        bmesh.ops.recalc_face_normals(bm, faces=bm.faces[:])

    return bmesh_object(name, build, material)


def make_prism(ior=1.7, abbe=20.0, slit_width=0.14, slit_length=1.4, slot=0.1, strength=300.0,
               beam_out_degrees=-25.0, camera_location=(0.7, -1.1, 1.3), lens=26.0, world=0.04):
    """Newton's experiment; the light travels in the x-z plane and the pieces are long along y.

    A strip of light (``slit_width`` across, 3.2 degrees seen from the prism) shines through a
    ``slot`` (10 cm) in a black wall at x = 0; the slot is filled by an equilateral prism of
    dense-flint-like glass (n_d = 1.7, Abbe number 20, exaggerated) turned for minimum
    deviation, so the beam leaves 25 degrees downwards and meets a white screen at x = 2.2 m,
    spread by about 7 degrees into a band with red on top and blue at the bottom. The strip
    is short (1.4 m at 2.5 m) because light crossing the prism obliquely is bent more (the
    spectrum's "smile"): a long one would smear the colours together. The screen sees the
    light in a small solid angle, so the reference path tracer renders the spectrum as coloured
    speckles (a few hits a pixel in 256 passes); caustic photons are what resolves it. The
    keyword arguments are the knobs the layout was tuned with.
    """
    scene = new_scene("Prism", resolution=(256, 192), world_color=(world, world, world))
    half = 5.0  # half length along y of the prism, wall and screen
    deviation = 2.0 * math.asin(ior * math.sin(PRISM_ANGLE / 2.0)) - PRISM_ANGLE  # minimum deviation
    beam_out = math.radians(beam_out_degrees)
    beam_in = beam_out + deviation  # the beam bends clockwise (downwards) by the deviation
    center = (0.0, 2.0)
    # At minimum deviation the ray inside runs parallel to the base; the apex faces away
    # from the side the beam bends to.
    inside = beam_in - deviation / 2.0
    profile = prism_profile(center, 0.3, inside + math.pi / 2.0)
    extruded_prism("Prism", profile, half, glass("Dispersive Glass", ior=ior, abbe=abbe))

    # The wall in the plane x = 0 through the prism, with a narrow slot (the aperture: a wide
    # beam would stay white in the middle with coloured edges only).
    slot_low, slot_high = center[1] - 0.5 * slot, center[1] + 0.5 * slot
    black = diffuse("Black Wall", (0.02, 0.02, 0.02))
    for label, low, high in (("Wall Below", 0.0, slot_low), ("Wall Above", slot_high, 4.0)):
        mid = 0.5 * (low + high)
        vertices = quad_vertices((center[0], 0.0, mid), (0.0, half, 0.0), (0.0, 0.0, 0.5 * (high - low)))
        mesh_object(label, vertices, [(0, 1, 2, 3)], [black])

    # The strip of light, 2.5 m back along the incoming beam, facing the prism.
    distance = 2.5
    slit_center = (center[0] - distance * math.cos(beam_in), 0.0, center[1] - distance * math.sin(beam_in))
    across = (-math.sin(beam_in) * 0.5 * slit_width, 0.0, math.cos(beam_in) * 0.5 * slit_width)
    vertices = quad_vertices(slit_center, (0.0, 0.5 * slit_length, 0.0), across)
    mesh_object("Slit Light", vertices, [(0, 1, 2, 3)], [emission("Slit Light", strength)])

    screen_x = 2.2
    vertices = quad_vertices((screen_x, 0.0, 1.5), (0.0, 0.0, 1.5), (0.0, half, 0.0))  # normal -X
    mesh_object("Screen", vertices, [(0, 1, 2, 3)], [diffuse("Screen", (0.8, 0.8, 0.8))])
    vertices = quad_vertices((1.1, 0.0, 0.0), (1.1, 0.0, 0.0), (0.0, half, 0.0))
    mesh_object("Floor", vertices, [(0, 1, 2, 3)], [diffuse("Floor", (0.5, 0.5, 0.5))])
    hit_z = center[1] + (screen_x - center[0]) * math.tan(beam_out)
    camera(camera_location, target=(screen_x, 0.0, hit_z), lens=lens)
    return scene


def make_floor_contact():
    scene = new_scene("Floor Contact", resolution=(256, 192), world_color=(0.05, 0.05, 0.05))
    plane("Floor", 6.0, diffuse("Floor", (0.7, 0.7, 0.7)))
    paints = [(0.8, 0.25, 0.2), (0.85, 0.75, 0.3), (0.3, 0.7, 0.35), (0.25, 0.4, 0.8), (0.75, 0.75, 0.75)]
    radii = (0.35, 0.25, 0.45, 0.2, 0.3)
    for i, (color, radius) in enumerate(zip(paints, radii)):
        x = -1.6 + 0.8 * i
        sphere(f"Sphere {i}", radius, (x, 0.3 * (i % 2), radius), diffuse(f"Paint {i}", color))
    box("Cube", (0.5, 0.5, 0.5), (0.4, 1.1, 0.25), diffuse("Cube", (0.6, 0.6, 0.6)), rotation_z=math.radians(25.0))
    aimed_quad("Lamp", 0.4, 0.4, (1.0, -1.5, 3.0), (0.0, 0.3, 0.0), emission("Lamp", 25.0))
    camera((0.0, -4.2, 1.6), target=(0.0, 0.4, 0.25), lens=35.0)
    return scene


def make_closed_room():
    scene = new_scene("Closed Room")
    white, red, green = diffuse("White", CORNELL_WHITE), diffuse("Red", CORNELL_RED), diffuse("Green", CORNELL_GREEN)
    faces_spec = [
        ((0, 0, 0), (1, 0, 0), (0, 2, 0), 0),  # floor, normal +Z
        ((0, 0, 2), (0, 2, 0), (1, 0, 0), 0),  # ceiling, normal -Z
        ((0, 2, 1), (1, 0, 0), (0, 0, 1), 0),  # back wall, normal -Y
        ((0, -2, 1), (0, 0, 1), (1, 0, 0), 0),  # front wall behind the camera, normal +Y
        ((-1, 0, 1), (0, 2, 0), (0, 0, 1), 1),  # left wall (red), normal +X
        ((1, 0, 1), (0, 0, 1), (0, 2, 0), 2),  # right wall (green), normal -X
    ]
    quads_object("Room", faces_spec, [white, red, green])
    lamp = emission("Ceiling Light", 30.0)
    mesh_object("Ceiling Light", quad_vertices((0, 0.8, 1.98), (0, 0.15, 0), (0.15, 0, 0)), [(0, 1, 2, 3)], [lamp])
    mirror = glossy("Mirror", (0.9, 0.9, 0.9), roughness=0.0)
    sphere("Mirror Sphere", 0.4, (-0.45, 0.9, 0.4), mirror)
    sphere("Glass Sphere", 0.4, (0.45, 0.5, 0.4), glass("Glass", ior=1.5, roughness=0.0))
    camera((0.0, -1.9, 1.0), target=(0.0, 0.6, 0.8), lens=24.0)
    return scene


SWEEP_ROUGHNESS = (0.1, 0.2, 0.3, 0.5, 0.8)


def make_roughness_sweep():
    scene = new_scene("Roughness Sweep", resolution=(256, 128), world_color=(0.3, 0.3, 0.3))
    plane("Floor", 6.0, diffuse("Floor", (0.5, 0.5, 0.5)))
    for i, roughness in enumerate(SWEEP_ROUGHNESS):
        x = -2.0 + i
        metal = principled(f"Metal {roughness:g}", (0.9, 0.9, 0.9), roughness=roughness, metallic=1.0)
        sphere(f"Metal {roughness:g}", 0.4, (x, 0.8, 0.4), metal)
        plastic = principled(f"Plastic {roughness:g}", (0.2, 0.3, 0.6), roughness=roughness)
        sphere(f"Plastic {roughness:g}", 0.4, (x, -0.4, 0.4), plastic)
    light(
        "Area Light", 'AREA', (1.5, -2.5, 3.5), 400.0, target=(0.0, 0.2, 0.4),
        shape='RECTANGLE', size=2.0, size_y=1.0,
    )
    camera((0.0, -4.8, 4.6), target=(0.0, 0.2, 0.3), lens=40.0)
    return scene


SCENES = {
    "cornell_box": make_cornell_box,
    "cornell_spheres": make_cornell_spheres,
    "caustic": make_caustic,
    "roughness_spheres": make_roughness_spheres,
    "depth_of_field": make_depth_of_field,
    "lights_room": make_lights_room,
    "prism": make_prism,
    "lamp_in_glass": make_lamp_in_glass,
    "floor_contact": make_floor_contact,
    "closed_room": make_closed_room,
    "roughness_sweep": make_roughness_sweep,
}


def save(path):
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True, relative_remap=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help="scenes to build (default: all): " + ", ".join(SCENES))
    parser.add_argument("--out", default=HERE, help="output directory (default: blend_scenes/)")
    args = parser.parse_args(argv)
    unknown = [name for name in args.names if name not in SCENES]
    if unknown:
        parser.error(f"unknown scene(s) {', '.join(unknown)}; choose from {', '.join(SCENES)}")
    os.makedirs(args.out, exist_ok=True)
    for name in args.names or list(SCENES):
        SCENES[name]()
        path = os.path.join(args.out, name + ".blend")
        save(path)
        print(f"wrote {path} ({os.path.getsize(path) / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
