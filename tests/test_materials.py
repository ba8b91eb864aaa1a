"""The material converter table of addon/sync/material.py (its module docstring) on real Blender nodes."""

import bpy
import pytest

from dial.sync import SyncWarnings
from dial.sync.material import convert_material, kappa_from_roughness, roughness_from_kappa, specular_ior

from helpers import material_with


def convert(material):
    warnings = SyncWarnings()
    return convert_material(material, warnings), list(warnings)


def layer_summary(component):
    return [(layer["kind"], layer["fresnel"]) for layer in component["layers"]]


def test_kappa_from_roughness_matches_the_documented_points():
    # Docstring: roughness 0 mirror (1), 0.1 -> 0.96, 0.2 -> 0.60, 0.3 -> 0.23, 0.314 the
    # diffuse class's edge (0.2), 0.5 -> 0.035, 1 the widest lobe (kappa 1e-6: 0 would be Lambertian); in between the GGX
    # width of the core is roughness^2.
    assert kappa_from_roughness(0.0) == 1.0
    assert kappa_from_roughness(0.1) == pytest.approx(0.96, abs=0.005)
    assert kappa_from_roughness(0.2) == pytest.approx(0.60, abs=0.005)
    assert 0.225 < kappa_from_roughness(0.3) < 0.235 and kappa_from_roughness(0.314) < 0.2 < kappa_from_roughness(0.313)
    assert kappa_from_roughness(0.5) == pytest.approx(0.035, abs=0.001)
    assert kappa_from_roughness(0.9) > 1e-6 and kappa_from_roughness(1.0) == 1e-6
    for kappa in (1e-6, 0.1, 0.3, 0.6, 1.0):
        assert kappa_from_roughness(roughness_from_kappa(kappa)) == pytest.approx(kappa, abs=1e-9)


def test_principled_metallic_is_one_metal_component():
    material = material_with(
        "Metal", "ShaderNodeBsdfPrincipled", Base_Color=(0.9, 0.6, 0.5), Metallic=1.0, Roughness=0.3
    )
    result, warnings = convert(material)
    assert not warnings
    assert len(result["components"]) == 1
    metal = result["components"][0]
    assert metal["weight"] == pytest.approx(1.0)
    assert layer_summary(metal) == [("reflect", False)]
    layer = metal["layers"][0]
    assert layer["kappa"] == pytest.approx(kappa_from_roughness(0.3))
    assert layer["color"] == pytest.approx((0.9, 0.6, 0.5))
    assert result["emission"] == (0.0, 0.0, 0.0)


def test_principled_half_metallic_splits_into_metal_and_dielectric():
    material = material_with("Half", "ShaderNodeBsdfPrincipled", Metallic=0.25, Roughness=0.5)
    result, _ = convert(material)
    weights = [c["weight"] for c in result["components"]]
    assert weights == pytest.approx([0.25, 0.75])
    # Dielectric: specular (Fresnel, IOR 1.5 at Specular IOR Level 0.5 = unchanged) over diffuse.
    dielectric = result["components"][1]
    assert layer_summary(dielectric) == [("reflect", True), ("reflect", False)]
    assert dielectric["layers"][0]["ior"] == pytest.approx(1.5)
    assert dielectric["layers"][1]["kappa"] == 0.0


def test_principled_transmission_adds_a_transmit_layer_above_the_diffuse_one():
    material = material_with(
        "Clear",
        "ShaderNodeBsdfPrincipled",
        Base_Color=(1.0, 1.0, 1.0),
        Transmission_Weight=1.0,
        Roughness=0.0,
        IOR=1.45,
    )
    result, _ = convert(material)
    assert len(result["components"]) == 1
    layers = result["components"][0]["layers"]
    assert [(layer["kind"], layer["fresnel"]) for layer in layers] == [
        ("reflect", True),
        ("transmit", False),
        ("reflect", False),
    ]
    specular, transmit, diffuse = layers
    assert specular["kappa"] == 1.0 and transmit["kappa"] == 1.0  # roughness 0: perfect mirror and refraction
    assert specular["ior"] == pytest.approx(specular_ior(1.45, 0.5)) == pytest.approx(1.45)
    assert transmit["ior"] == pytest.approx(1.45) and transmit["weight"] == pytest.approx(1.0)
    assert diffuse["kappa"] == 0.0


def test_principled_coat_is_a_fresnel_layer_on_top():
    material = material_with("Coated", "ShaderNodeBsdfPrincipled", Coat_Weight=0.6, Coat_Roughness=0.3, Coat_IOR=1.6)
    result, _ = convert(material)
    layers = result["components"][0]["layers"]
    coat = layers[0]
    assert (coat["kind"], coat["fresnel"]) == ("reflect", True)
    assert coat["weight"] == pytest.approx(0.6)
    assert coat["ior"] == pytest.approx(1.6)
    assert coat["kappa"] == pytest.approx(kappa_from_roughness(0.3))
    assert coat["color"] == (1.0, 1.0, 1.0)
    assert [layer["kind"] for layer in layers] == ["reflect", "reflect", "reflect"]  # coat, specular, diffuse


def test_principled_specular_level_changes_the_specular_ior_and_zero_removes_it():
    result, _ = convert(material_with("Strong", "ShaderNodeBsdfPrincipled", Specular_IOR_Level=1.0, IOR=1.5))
    # F0 = 0.04 doubled to 0.08: n = (1 + sqrt(0.08)) / (1 - sqrt(0.08)) = 1.789.
    assert result["components"][0]["layers"][0]["ior"] == pytest.approx(1.789, abs=1e-3)
    result, _ = convert(material_with("Matte", "ShaderNodeBsdfPrincipled", Specular_IOR_Level=0.0))
    assert layer_summary(result["components"][0]) == [("reflect", False)]


def test_principled_emission_is_colour_times_strength():
    result, _ = convert(
        material_with("Glow", "ShaderNodeBsdfPrincipled", Emission_Color=(1.0, 0.5, 0.0), Emission_Strength=4.0)
    )
    assert result["emission"] == pytest.approx((4.0, 2.0, 0.0))


@pytest.mark.parametrize(
    "node_type, inputs, expected_layers",
    [
        ("ShaderNodeBsdfDiffuse", {"Color": (0.2, 0.4, 0.6)}, [("reflect", 0.0, False)]),
        ("ShaderNodeBsdfGlossy", {"Color": (0.9, 0.9, 0.9), "Roughness": 0.0}, [("reflect", 1.0, False)]),
        (
            "ShaderNodeBsdfGlass",
            {"Color": (1.0, 1.0, 1.0), "Roughness": 0.0, "IOR": 1.33},
            [("reflect", 1.0, True), ("transmit", 1.0, False)],
        ),
        (
            "ShaderNodeBsdfRefraction",
            {"Color": (1.0, 1.0, 1.0), "Roughness": 0.5, "IOR": 1.7},
            [("transmit", kappa_from_roughness(0.5), False)],
        ),
        ("ShaderNodeBsdfTranslucent", {"Color": (0.5, 0.5, 0.5)}, [("transmit", 0.0, False)]),
        # A coloured Transparent BSDF tints what crosses it: a straight-through layer (a grey
        # one is a cut-out, test_a_grey_transparent_bsdf_is_a_cut_out).
        ("ShaderNodeBsdfTransparent", {"Color": (1.0, 0.5, 0.2)}, [("transmit", 1.0, False)]),
    ],
)
def test_single_bsdf_nodes_convert_as_the_table_says(node_type, inputs, expected_layers):
    material = material_with("M", node_type, **{k.replace(" ", "_"): v for k, v in inputs.items()})
    result, warnings = convert(material)
    assert not warnings
    assert len(result["components"]) == 1 and result["components"][0]["weight"] == pytest.approx(1.0)
    layers = result["components"][0]["layers"]
    assert [(layer["kind"], layer["fresnel"]) for layer in layers] == [(k, f) for k, _kappa, f in expected_layers]
    assert [layer["kappa"] for layer in layers] == pytest.approx([kappa for _k, kappa, _f in expected_layers])
    for layer in layers:
        assert layer["color"] == pytest.approx(inputs["Color"])
        if "IOR" in inputs:
            assert layer["ior"] == pytest.approx(inputs["IOR"])
    if node_type in ("ShaderNodeBsdfTranslucent", "ShaderNodeBsdfTransparent"):
        assert layers[0]["ior"] == 1.0  # straight through, no refraction
    assert result["emission"] == (0.0, 0.0, 0.0)


def test_emission_node_has_no_layers_and_its_radiance():
    result, _ = convert(material_with("Lamp", "ShaderNodeEmission", Color=(1.0, 0.8, 0.5), Strength=10.0))
    assert result["components"] == []
    assert result["emission"] == pytest.approx((10.0, 8.0, 5.0))


def _mix_material(fac):
    material = bpy.data.materials.new("Mix")
    tree = material.node_tree
    for node in list(tree.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            tree.nodes.remove(node)
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = fac
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    glow = tree.nodes.new("ShaderNodeEmission")
    glow.inputs["Strength"].default_value = 6.0
    tree.links.new(diffuse.outputs[0], mix.inputs[1])
    tree.links.new(glow.outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return material


def test_mix_shader_weights_components_and_emission_by_fac():
    result, warnings = convert(_mix_material(0.25))
    assert not warnings
    # (1 - Fac) of the diffuse; the emission shader has no layers, only Fac x its radiance.
    assert [c["weight"] for c in result["components"]] == pytest.approx([0.75])
    assert layer_summary(result["components"][0]) == [("reflect", False)]
    assert result["emission"] == pytest.approx((1.5, 1.5, 1.5))


def test_a_grey_transparent_bsdf_is_a_cut_out():
    result, warnings = convert(material_with("Clear", "ShaderNodeBsdfTransparent", Color=(0.6, 0.6, 0.6)))
    assert not warnings
    # 0.6 of the surface lets rays through; the rest of it absorbs (no components).
    assert result["components"] == [] and result["transparency"] == pytest.approx(0.6)
    opaque, _ = convert(material_with("Matte", "ShaderNodeBsdfDiffuse"))
    assert "transparency" not in opaque


def test_principled_alpha_scales_the_surface_and_makes_the_rest_transparent():
    inputs = {"Alpha": 0.3, "Emission_Color": (1.0, 1.0, 1.0), "Emission_Strength": 2.0}
    result, warnings = convert(material_with("Veil", "ShaderNodeBsdfPrincipled", **inputs))
    assert not warnings
    assert [c["weight"] for c in result["components"]] == pytest.approx([0.3])
    assert result["emission"] == pytest.approx((0.6, 0.6, 0.6))
    assert result["transparency"] == pytest.approx(0.7)


def test_a_mix_with_a_transparent_bsdf_is_a_cut_out_of_its_factor():
    material = bpy.data.materials.new("Leaf")
    tree = material.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.25
    tree.links.new(tree.nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[1])
    tree.links.new(tree.nodes.new("ShaderNodeBsdfDiffuse").outputs[0], mix.inputs[2])
    tree.links.new(mix.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    result, warnings = convert(material)
    assert not warnings
    assert [c["weight"] for c in result["components"]] == pytest.approx([0.25])
    assert result["transparency"] == pytest.approx(0.75)
    # Added to a Diffuse BSDF, the transparency counts in the Add Shader's total (2: halved).
    add = tree.nodes.new("ShaderNodeAddShader")
    tree.links.new(tree.nodes["Transparent BSDF"].outputs[0], add.inputs[0])
    tree.links.new(tree.nodes["Diffuse BSDF"].outputs[0], add.inputs[1])
    tree.links.new(add.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    result, warnings = convert(material)
    assert [c["weight"] for c in result["components"]] == pytest.approx([0.5])
    assert result["transparency"] == pytest.approx(0.5)


def test_add_shader_over_one_is_rescaled_with_a_warning():
    material = bpy.data.materials.new("Add")
    tree = material.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    add = tree.nodes.new("ShaderNodeAddShader")
    tree.links.new(tree.nodes.new("ShaderNodeBsdfDiffuse").outputs[0], add.inputs[0])
    tree.links.new(tree.nodes.new("ShaderNodeBsdfGlossy").outputs[0], add.inputs[1])
    tree.links.new(add.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    result, warnings = convert(material)
    assert [c["weight"] for c in result["components"]] == pytest.approx([0.5, 0.5])
    assert any("Add Shader" in w for w in warnings)


def test_unsupported_node_becomes_grey_diffuse_with_a_warning():
    result, warnings = convert(material_with("Cartoon", "ShaderNodeBsdfToon"))
    layers = result["components"][0]["layers"]
    assert [(layer["kind"], layer["kappa"]) for layer in layers] == [("reflect", 0.0)]
    assert layers[0]["color"] == pytest.approx((0.8, 0.8, 0.8))
    assert warnings == [
        "Material 'Cartoon': Dial cannot render the Toon BSDF node 'Toon BSDF'; using a grey diffuse surface instead"
    ]


def test_value_rgb_and_reroute_nodes_are_followed():
    material = bpy.data.materials.new("Driven")
    tree = material.node_tree
    principled = tree.nodes["Principled BSDF"]
    rgb = tree.nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (0.1, 0.2, 0.3, 1.0)
    value = tree.nodes.new("ShaderNodeValue")
    value.outputs[0].default_value = 1.0
    reroute = tree.nodes.new("NodeReroute")
    tree.links.new(rgb.outputs[0], reroute.inputs[0])
    tree.links.new(reroute.outputs[0], principled.inputs["Base Color"])
    tree.links.new(value.outputs[0], principled.inputs["Metallic"])
    result, warnings = convert(material)
    assert not warnings
    assert [c["weight"] for c in result["components"]] == pytest.approx([1.0])
    assert result["components"][0]["layers"][0]["color"] == pytest.approx((0.1, 0.2, 0.3))


def test_texture_driven_input_falls_back_to_the_socket_value_with_a_warning():
    material = bpy.data.materials.new("Textured")
    tree = material.node_tree
    principled = tree.nodes["Principled BSDF"]
    principled.inputs["Base Color"].default_value = (0.3, 0.6, 0.9, 1.0)
    noise = tree.nodes.new("ShaderNodeTexNoise")
    tree.links.new(noise.outputs["Color"], principled.inputs["Base Color"])
    result, warnings = convert(material)
    diffuse = result["components"][0]["layers"][-1]
    assert diffuse["color"] == pytest.approx((0.3, 0.6, 0.9))
    assert len(warnings) == 1
    assert "'Base Color'" in warnings[0] and "Noise Texture" in warnings[0] and "Textured" in warnings[0]


@pytest.mark.parametrize(
    "node_type, inputs",
    [
        ("ShaderNodeBsdfAnisotropic", {}),  # Blender 4.0+ Glossy BSDF
        ("ShaderNodeBsdfMetallic", {}),
        ("ShaderNodeBsdfGlass", {}),
        ("ShaderNodeBsdfRefraction", {}),
        ("ShaderNodeBsdfPrincipled", {"Metallic": 1.0}),
        ("ShaderNodeBsdfPrincipled", {"Transmission Weight": 1.0}),
    ],
)
@pytest.mark.parametrize(
    "roughness, kappa", [(0.3, (1 - 0.3**4) / (1 + 410 * 0.3**4)), (0.45, (1 - 0.45**4) / (1 + 410 * 0.45**4))]
)
def test_every_rough_converter_maps_roughness_by_the_documented_convention(
    dial_addon, node_type, inputs, roughness, kappa
):
    # The docstring's convention, worked out here rather than by the function under test:
    # GGX alpha = roughness^2 = sqrt((1 - kappa) / (410 kappa + 1)), so kappa = (1 - r^4) /
    # (1 + 410 r^4) (0.30 -> 0.2296, 0.45 -> 0.0556). At roughness 0 every convention gives kappa 1, so the node-table tests
    # could not tell roughness from roughness^2 or from alpha; here each converter's rough layers must.
    material = material_with("Rough", node_type, Roughness=roughness, **inputs)
    converted, _ = convert(material)
    rough = [
        layer["kappa"]
        for component in converted["components"]
        for layer in component["layers"]
        if layer["kappa"] not in (0.0,)  # the Principled dielectric's diffuse base
    ]
    assert rough, converted
    assert rough == pytest.approx([kappa] * len(rough), rel=1e-4), (node_type, rough)
