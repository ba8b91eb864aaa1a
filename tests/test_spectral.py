"""Dispersion through the add-on: the exported "dispersion" (1/V_d) and the prism scene.

The Rust side (rust/dial/tests/spectral.rs) tests the lazy spectral estimator itself; here:
the value reaches the material dict by both routes (the material's Dial setting
``material.dial.dispersion_abbe`` and, where Blender has it, a node's Dispersion input; Blender
5.0 has none, so that route is also driven through stand-in nodes), and blend_scenes/prism.blend
renders finite through the add-on, its light coloured only when the glass disperses.
"""

import types

import numpy as np
import pytest

from dial.sync import SyncWarnings
from dial.sync import material as material_sync
from dial.sync.material import NodeContext, convert_material, dispersion_from_abbe, material_dict

from helpers import export_through_render, material_with, render_dial


def convert(material):
    warnings = SyncWarnings()
    return convert_material(material, warnings), list(warnings)


# ---------------------------------------------------------------------------
# The Dial property route (the one Blender 5.0 has)


def test_abbe_number_is_exported_as_its_inverse(clean_scene):
    glass = material_with("Flint", "ShaderNodeBsdfGlass", IOR=1.7)
    assert convert(glass)[0]["dispersion"] == 0.0  # the default: no dispersion
    glass.dial.dispersion_abbe = 25.0
    result, warnings = convert(glass)
    assert not warnings
    assert result["dispersion"] == pytest.approx(1.0 / 25.0)
    assert all(layer["ior"] == pytest.approx(1.7) for layer in result["components"][0]["layers"])  # n_d
    assert dispersion_from_abbe(0.0) == 0.0 and dispersion_from_abbe(-3.0) == 0.0
    assert dispersion_from_abbe(float("nan")) == 0.0 and dispersion_from_abbe(float("inf")) == 0.0


def test_materials_that_refract_nowhere_get_no_dispersion(clean_scene):
    # Dispersion would only add colour noise where no index matters.
    for node_type, inputs in (
        ("ShaderNodeBsdfDiffuse", {}),
        ("ShaderNodeBsdfPrincipled", {"Transmission_Weight": 0.0}),
        ("ShaderNodeBsdfTransparent", {}),  # transmits with ior 1: straight through
    ):
        material = material_with("Opaque " + node_type, node_type, **inputs)
        material.dial.dispersion_abbe = 20.0
        assert convert(material)[0]["dispersion"] == 0.0, node_type
    principled = material_with("Principled Glass", "ShaderNodeBsdfPrincipled", Transmission_Weight=1.0, IOR=1.5)
    principled.dial.dispersion_abbe = 40.0
    assert convert(principled)[0]["dispersion"] == pytest.approx(1.0 / 40.0)


def test_prism_scene_exports_its_dispersion(open_blend):
    scene = open_blend("prism")
    data = export_through_render(scene)
    by_name = {m["name"]: m for m in data.materials}
    assert by_name["Dispersive Glass"]["dispersion"] == pytest.approx(1.0 / 20.0)
    assert all(m["dispersion"] == 0.0 for name, m in by_name.items() if name != "Dispersive Glass")


# ---------------------------------------------------------------------------
# The node route: a real Dispersion input where this Blender has one, stand-ins always


def test_blender_dispersion_input_where_it_exists(clean_scene):
    glass = material_with("Glass With Input", "ShaderNodeBsdfGlass", IOR=1.5)
    node = next(n for n in glass.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfGlass")
    socket = node.inputs.get("Dispersion")
    if socket is None:
        pytest.skip("this Blender's Glass BSDF has no Dispersion input (Blender 5.0); see the stand-in tests")
    socket.default_value = 0.05
    glass.dial.dispersion_abbe = 40.0  # the node's own value wins
    assert convert(glass)[0]["dispersion"] == pytest.approx(0.05)


class _Socket:
    def __init__(self, name, value):
        self.name = self.identifier = name
        self.default_value = value
        self.links = []


class _Inputs(dict):
    def __getitem__(self, key):
        return list(self.values())[key] if isinstance(key, int) else dict.__getitem__(self, key)


def fake_node(bl_idname, **inputs):
    """A shader node as the converters see it: named inputs with values, nothing linked."""
    sockets = _Inputs(
        (name.replace("_", " "), _Socket(name.replace("_", " "), value)) for name, value in inputs.items()
    )
    return types.SimpleNamespace(bl_idname=bl_idname, name=bl_idname, bl_label=bl_idname, inputs=sockets, mute=False)


def convert_node(node):
    warnings = SyncWarnings()
    ctx = NodeContext("Stand-in", warnings)
    shader = material_sync.SHADER_CONVERTERS[node.bl_idname](node, (), ctx)
    return material_dict("Stand-in", shader), list(warnings)


def test_dispersion_input_of_glass_principled_and_refraction_stand_ins():
    white = (1.0, 1.0, 1.0, 1.0)
    glass = fake_node("ShaderNodeBsdfGlass", Color=white, Roughness=0.0, IOR=1.6, Dispersion=0.04)
    assert convert_node(glass)[0]["dispersion"] == pytest.approx(0.04)
    refraction = fake_node("ShaderNodeBsdfRefraction", Color=white, Roughness=0.0, IOR=1.6, Dispersion=0.03)
    assert convert_node(refraction)[0]["dispersion"] == pytest.approx(0.03)
    principled = fake_node(
        "ShaderNodeBsdfPrincipled", Base_Color=white, Transmission_Weight=1.0, IOR=1.5, Dispersion=0.02
    )
    result, warnings = convert_node(principled)
    assert result["dispersion"] == pytest.approx(0.02) and not warnings
    # Blender's Principled disperses its transmission only.
    opaque = fake_node("ShaderNodeBsdfPrincipled", Base_Color=white, Transmission_Weight=0.0, IOR=1.5, Dispersion=0.02)
    assert convert_node(opaque)[0]["dispersion"] == 0.0
    # Without the input (Blender 5.0) and with unusable values: none.
    assert convert_node(fake_node("ShaderNodeBsdfGlass", Color=white, IOR=1.6))[0]["dispersion"] == 0.0
    assert convert_node(fake_node("ShaderNodeBsdfGlass", Color=white, IOR=1.6, Dispersion=-1.0))[0]["dispersion"] == 0.0


def test_mixing_two_dispersions_keeps_the_larger_with_a_warning():
    white = (1.0, 1.0, 1.0, 1.0)
    a = fake_node("ShaderNodeBsdfGlass", Color=white, IOR=1.5, Dispersion=0.02)
    b = fake_node("ShaderNodeBsdfGlass", Color=white, IOR=1.7, Dispersion=0.05)
    warnings = SyncWarnings()
    ctx = NodeContext("Mixed", warnings)
    first = material_sync.SHADER_CONVERTERS[a.bl_idname](a, (), ctx)
    second = material_sync.SHADER_CONVERTERS[b.bl_idname](b, (), ctx)
    material_sync._warn_mixed_dispersion(types.SimpleNamespace(name="Mix"), first, second, ctx)
    mixed = first.scaled(0.5).plus(second.scaled(0.5))
    assert material_dict("Mixed", mixed)["dispersion"] == pytest.approx(0.05)
    assert any("dispersion" in message for message in warnings)


# ---------------------------------------------------------------------------
# The prism scene renders through the add-on


W, H, PASSES = 64, 48, 64


def test_prism_renders_finite_and_dispersed(open_blend):
    """The prism through the add-on's real render path. The path tracer finds the spectrum on
    the screen only rarely (about 20 hits at this size and pass count), so the order of the
    colours is tested in rust/dial/tests/spectral.rs (seen through a prism, where it is
    sharp); here: finite, non-negative, and dispersion is what makes the channels differ."""
    scene = open_blend("prism")
    image = render_dial(scene, W, H, PASSES, seed=2, integrator="path")
    assert np.isfinite(image).all() and image.min() >= 0.0
    # The grey world lights all channels alike; light through the prism is coloured.
    assert np.abs(image[..., 0] - image[..., 2]).max() > 1.0, "the spectrum reached the screen"

    # Without dispersion no path takes a wavelength: the channels are identical.
    for material in scene.objects["Prism"].data.materials:
        material.dial.dispersion_abbe = 0.0
        for node in material.node_tree.nodes:
            socket = node.inputs.get("Dispersion") if hasattr(node, "inputs") else None
            if socket is not None:
                socket.default_value = 0.0
    plain = render_dial(scene, W, H, PASSES, seed=2, integrator="path")
    assert np.isfinite(plain).all()
    assert np.array_equal(plain[..., 0], plain[..., 2])
    assert plain.max() > 1.0, "white light reached the screen"
