"""Dial's panels, and which of Blender's built-in panels are shown when Dial is the engine."""

import bpy
from bpy.types import Panel

from . import settings_table
from .properties import TECHNIQUE_INTEGRATORS, TECHNIQUE_PASSES

ENGINE = "DIAL"

# Built-in panels that list 'BLENDER_RENDER' but that Dial replaces or cannot use.
EXCLUDED_PANELS = {
    "DATA_PT_light",  # only draws the type: DIAL_LIGHT_PT_light draws what Dial reads
    "DATA_PT_spot",  # DIAL_LIGHT_PT_beam_shape
    "NODE_DATA_PT_light",
    "DATA_PT_preview",  # Dial renders no previews
    "MATERIAL_PT_preview",
    "OBJECT_PT_shading",  # holds only light and shadow linking, which Dial does not read (warned)
    "MATERIAL_PT_freestyle_line",  # Dial draws no Freestyle lines (warned)
}

# Built-in panels without 'BLENDER_RENDER' that Dial uses anyway (skipped if absent).
EXTRA_PANELS = (
    "DATA_PT_camera_dof",
    "DATA_PT_camera_dof_aperture",
    "EEVEE_MATERIAL_PT_context_material",  # the material slot list
)


class DialPanel:
    """Dial's Properties-editor panels: shown when Dial is the engine."""

    COMPAT_ENGINES = {ENGINE}
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    # The settings_table panel this panel is (its rows' ``panel``), and the rows' properties its
    # draw() lays out itself; it draws the panel's other rows (a new setting) after them.
    SETTINGS_PANEL = None
    LAID_OUT = ()

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


def draw_other_settings(layout, dial, panel):
    """The settings-table rows of ``panel`` (a DialPanel class) that its draw() does not lay out."""
    for row in settings_table.property_rows():
        if row.panel == panel.SETTINGS_PANEL and row.attr not in panel.LAID_OUT:
            layout.prop(dial, row.attr)


class RENDER_PT_dial_sampling(DialPanel, Panel):
    bl_label = "Sampling"
    bl_context = "render"
    SETTINGS_PANEL = "sampling"
    LAID_OUT = ("passes", "time_limit", "noise_target", "seed")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        dial = context.scene.dial

        layout.prop(dial, "integrator")
        col = layout.column(align=True)
        col.prop(dial, "passes", text="Passes")
        col.prop(dial, "time_limit")
        col.prop(dial, "noise_target")
        layout.prop(dial, "seed")
        draw_other_settings(layout, dial, RENDER_PT_dial_sampling)


class RENDER_PT_dial_light_paths(DialPanel, Panel):
    bl_label = "Light Paths"
    bl_context = "render"
    bl_parent_id = "RENDER_PT_dial_sampling"
    bl_options = {"DEFAULT_CLOSED"}
    SETTINGS_PANEL = "light_paths"
    LAID_OUT = ("max_bounces",)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(context.scene.dial, "max_bounces")
        draw_other_settings(layout, context.scene.dial, RENDER_PT_dial_light_paths)


class RENDER_PT_dial_light_transport(DialPanel, Panel):
    """Settings of the dial integrator (the paper's progressive renderer)."""

    bl_label = "Light Transport"
    bl_context = "render"
    SETTINGS_PANEL = "light_transport"
    LAID_OUT = (
        "vpl_paths",
        "vpl_sets",
        "culling",
        "clamp_distance",
        "bias_compensation",
        "photons_per_pixel",
        "projection_maps",
        "indirect_caustic_depth",
    )

    @classmethod
    def poll(cls, context):
        # Auto renders with these settings whenever it chooses Dial.
        return super().poll(context) and context.scene.dial.integrator in ("dial", "auto")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        dial = context.scene.dial

        col = layout.column()
        col.prop(dial, "vpl_paths")
        col.prop(dial, "vpl_sets")
        col.prop(dial, "culling")

        col = layout.column()
        col.prop(dial, "clamp_distance")
        col.prop(dial, "bias_compensation")

        col = layout.column(heading="Caustics")
        col.prop(dial, "photons_per_pixel")
        sub = col.column()
        sub.active = dial.photons_per_pixel > 0
        sub.prop(dial, "projection_maps")
        sub.prop(dial, "indirect_caustic_depth")
        layout.prop(dial, "specular_threshold")
        draw_other_settings(layout, dial, RENDER_PT_dial_light_transport)


class RENDER_PT_dial_film(DialPanel, Panel):
    """Film > Transparent, as Cycles shows it: alpha from the camera rays' coverage."""

    bl_label = "Film"
    bl_context = "render"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(context.scene.render, "film_transparent", text="Transparent")


class DIAL_OBJECT_PT_ray_visibility(DialPanel, Panel):
    """Object > Visibility > Ray Visibility: the camera's, which Dial reads (Blender's Visibility
    panel draws ray visibility only for EEVEE and Cycles)."""

    bl_label = "Ray Visibility"
    bl_context = "object"
    bl_parent_id = "OBJECT_PT_visibility"

    GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "META", "FONT"}

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.object is not None and context.object.type in cls.GEOMETRY_TYPES

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.object, "visible_camera", text="Camera", toggle=False)


class VIEWLAYER_PT_dial_passes(DialPanel, Panel):
    bl_label = "Passes"
    bl_context = "view_layer"
    SETTINGS_PANEL = "passes"
    LAID_OUT = ("technique_passes",)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        dial = context.scene.dial
        col = layout.column(heading="Dial")
        col.active = dial.integrator in TECHNIQUE_INTEGRATORS
        col.prop(dial, "technique_passes")
        if dial.integrator not in TECHNIQUE_INTEGRATORS:
            col.label(text="Only with the Dial or Auto integrator")
        elif dial.technique_passes:
            for _name, pass_name, _what in TECHNIQUE_PASSES:
                col.label(text=pass_name)
        draw_other_settings(layout, dial, VIEWLAYER_PT_dial_passes)


class DIAL_LIGHT_PT_light(DialPanel, Panel):
    bl_label = "Light"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return context.light is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        light = context.light

        layout.row().prop(light, "type", expand=True)
        layout.use_property_split = True

        col = layout.column()
        if hasattr(light, "use_temperature"):
            row = col.row(align=True, heading="Temperature")
            row.prop(light, "use_temperature", text="")
            sub = row.row()
            sub.active = light.use_temperature
            sub.prop(light, "temperature", text="")
            col.prop(light, "color", text="Tint" if light.use_temperature else "Color")
        else:
            col.prop(light, "color")

        layout.separator()
        col = layout.column()
        col.prop(light, "energy")
        if hasattr(light, "exposure"):
            col.prop(light, "exposure")
        if hasattr(light, "normalize"):
            col.prop(light, "normalize")

        layout.separator()
        col = layout.column()
        if light.type in {"POINT", "SPOT"}:
            col.prop(light, "use_soft_falloff")
            col.prop(light, "shadow_soft_size", text="Radius")
        elif light.type == "SUN":
            col.prop(light, "angle")
        elif light.type == "AREA":
            col.prop(light, "shape")
            sub = col.column(align=True)
            if light.shape in {"SQUARE", "DISK"}:
                sub.prop(light, "size")
            else:
                sub.prop(light, "size", text="Size X")
                sub.prop(light, "size_y", text="Y")


class DIAL_LIGHT_PT_beam_shape(DialPanel, Panel):
    bl_label = "Beam Shape"
    bl_context = "data"
    bl_parent_id = "DIAL_LIGHT_PT_light"

    @classmethod
    def poll(cls, context):
        return context.light is not None and context.light.type in {"SPOT", "AREA"} and super().poll(context)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        light = context.light
        col = layout.column()
        if light.type == "SPOT":
            col.prop(light, "spot_size", text="Angle")
            col.prop(light, "spot_blend", text="Blend", slider=True)
            col.prop(light, "show_cone")
        else:
            col.prop(light, "spread")


def draw_node_surface(layout, id_data, input_name="Surface"):
    """Cycles-style: the node tree behind the active output's Surface input, as a property list."""
    tree = id_data.node_tree
    if tree is None:
        return False
    output = tree.get_output_node("CYCLES")
    if output is None:
        layout.label(text="No output node")
        return True
    socket = output.inputs.get(input_name)
    if socket is None:
        layout.label(text="Incompatible output node")
        return True
    layout.template_node_view(tree, output, socket)
    return True


class DIAL_MATERIAL_PT_surface(DialPanel, Panel):
    bl_label = "Surface"
    bl_context = "material"

    @classmethod
    def poll(cls, context):
        return context.material is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        material = context.material
        if not draw_node_surface(layout, material):
            layout.prop(material, "use_nodes", icon="NODETREE")
            layout.use_property_split = True
            layout.prop(material, "diffuse_color", text="Color")


class DIAL_MATERIAL_PT_settings(DialPanel, Panel):
    bl_label = "Dial"
    bl_context = "material"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return context.material is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.material.dial, "dispersion_abbe")


class DIAL_WORLD_PT_surface(DialPanel, Panel):
    bl_label = "Surface"
    bl_context = "world"

    @classmethod
    def poll(cls, context):
        return context.world is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        world = context.world
        if not draw_node_surface(layout, world):
            layout.use_property_split = True
            layout.prop(world, "color")


classes = (
    RENDER_PT_dial_sampling,
    RENDER_PT_dial_light_paths,
    RENDER_PT_dial_light_transport,
    RENDER_PT_dial_film,
    DIAL_OBJECT_PT_ray_visibility,
    VIEWLAYER_PT_dial_passes,
    DIAL_LIGHT_PT_light,
    DIAL_LIGHT_PT_beam_shape,
    DIAL_MATERIAL_PT_surface,
    DIAL_MATERIAL_PT_settings,
    DIAL_WORLD_PT_surface,
)


def compatible_builtin_panels():
    """Blender's panels Dial appears in: those for 'BLENDER_RENDER', minus replacements, plus extras."""
    panels = []
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is None or panel.__name__ in EXCLUDED_PANELS:
            continue
        if "BLENDER_RENDER" in engines or panel.__name__ in EXTRA_PANELS:
            panels.append(panel)
    return panels


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for panel in compatible_builtin_panels():
        panel.COMPAT_ENGINES.add(ENGINE)


def unregister():
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is not None and panel not in classes:
            engines.discard(ENGINE)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
