//! Textured material inputs: which of a material's values a texture program drives, and the
//! material those values make at a shading point.
//!
//! A material with textured inputs keeps its constant values as the fallback (and as what
//! the scene's summaries, such as whether a layer can be specular, start from); at a shading
//! point [`Textures::resolve`] evaluates the program once and writes each bound result into a
//! copy of the material, held to the range the input takes (a colour is an albedo in [0, 1],
//! weights non-negative, an index of refraction positive). Roughness and Specular IOR Level
//! are mapped to κ and an index as the add-on maps constant ones. A textured emission makes
//! its triangles emitters whose power is the texture's mean over each (`crate::emitter`);
//! the radiance at a sampled point is read from the texture there.
//!
//! [`SceneTextures`] holds what programs read (UV maps, colour attributes, images) and
//! [`SceneTextures::shade`] resolves a material at a point of a triangle.
use super::{kappa_from_roughness, specular_ior, Material, MAX_IOR};
use crate::accel::{inverse_at_unit_scale, TriangleVerts};
use crate::texture::program::{solve_edge_gram, uv_at, Program, Reg, ShadingInputs, Value};
use crate::texture::Image;
use glam::{Mat3, Vec2, Vec3, Vec4};
use std::borrow::Cow;

/// A value of the material a texture result can drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// A component's weight (x): Metallic's split into metal and dielectric, a Mix Shader's factor.
    ComponentWeight {
        component: u16,
    },
    LayerColor {
        component: u16,
        layer: u16,
    },
    /// κ from a Blender roughness (x), by [`kappa_from_roughness`].
    LayerRoughness {
        component: u16,
        layer: u16,
    },
    LayerWeight {
        component: u16,
        layer: u16,
    },
    LayerIor {
        component: u16,
        layer: u16,
    },
    /// A Principled specular layer's index from its Specular IOR Level (x) and the node's IOR,
    /// by [`specular_ior`].
    LayerSpecularLevel {
        component: u16,
        layer: u16,
        ior: f32,
    },
    /// The emitted radiance (RGB, W/(m² sr)): Emission Color × Strength.
    Emission,
    /// The shading normal (a unit world-space vector, a Normal Map's result): not a value of
    /// the material, read where the hit's surface point is made (`SceneTextures::normal_at`).
    Normal,
    /// The share of the surface light crosses unchanged (x, held to [0, 1]; `super::cutout`).
    Transparency,
}

/// A material's texture program and the inputs its results drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Textures {
    pub program: Program,
    pub bindings: Vec<(Input, Reg)>,
}

impl Textures {
    /// Checks that every binding names an operation of the program and a value `material` has.
    pub fn validate(&self, material: &Material) -> Result<(), String> {
        let ops = self.program.ops().len();
        for &(input, reg) in &self.bindings {
            if reg as usize >= ops {
                return Err(format!("{input:?} is bound to operation {reg}, but the program has {ops}"));
            }
            let (component, layer) = match input {
                Input::Emission | Input::Normal | Input::Transparency => continue,
                Input::ComponentWeight { component } => (component, None),
                Input::LayerColor { component, layer }
                | Input::LayerRoughness { component, layer }
                | Input::LayerWeight { component, layer }
                | Input::LayerIor { component, layer }
                | Input::LayerSpecularLevel { component, layer, .. } => (component, Some(layer)),
            };
            let Some(c) = material.components.get(component as usize) else {
                return Err(format!("{input:?}: the material has {} components", material.components.len()));
            };
            if layer.is_some_and(|l| l as usize >= c.layers.len()) {
                return Err(format!("{input:?}: component {component} has {} layers", c.layers.len()));
            }
        }
        Ok(())
    }

    /// The operation whose result is the shading normal, if a normal map drives it.
    pub fn normal(&self) -> Option<Reg> {
        self.bindings.iter().find(|(input, _)| *input == Input::Normal).map(|(_, reg)| *reg)
    }

    /// The operation whose result is the transparency, if a texture drives it.
    pub fn transparency(&self) -> Option<Reg> {
        self.bindings.iter().find(|(input, _)| *input == Input::Transparency).map(|(_, reg)| *reg)
    }

    /// Whether the emitted radiance varies over the surface.
    pub fn emission_varies(&self) -> bool {
        self.bindings.iter().any(|(input, _)| *input == Input::Emission)
    }

    /// `material` with a constant program's results written in once (and no textures left),
    /// so that a graph of constants costs nothing per shading point; None for a program that
    /// varies over the surface.
    pub fn fold_constant(&self, material: &Material) -> Option<Material> {
        if !self.program.is_constant() {
            return None;
        }
        let mut scratch = Vec::with_capacity(self.program.ops().len());
        let values = self.program.eval(&ShadingInputs::default(), &[], &mut scratch);
        Some(self.resolve(material, values))
    }

    /// `material` with the bound inputs set from the program's `values` at a shading point.
    pub fn resolve(&self, material: &Material, values: &[Value]) -> Material {
        let mut out = material.clone();
        out.textures = None;
        for &(input, reg) in &self.bindings {
            let v = values.get(reg as usize).map_or(Vec3::ZERO, |v| v.v.truncate());
            apply(&mut out, input, v);
        }
        out
    }
}

fn apply(m: &mut Material, input: Input, v: Vec3) {
    let x = v.x;
    fn layer(m: &mut Material, component: u16, layer: u16) -> &mut super::Layer {
        &mut m.components[component as usize].layers[layer as usize]
    }
    match input {
        Input::Emission => m.emission = v.max(Vec3::ZERO),
        Input::Normal => {}
        Input::Transparency => m.transparency = x.clamp(0.0, 1.0),
        Input::ComponentWeight { component } => m.components[component as usize].weight = x.max(0.0),
        Input::LayerColor { component, layer: l } => layer(m, component, l).color = v.clamp(Vec3::ZERO, Vec3::ONE),
        Input::LayerRoughness { component, layer: l } => layer(m, component, l).kappa = kappa_from_roughness(x),
        Input::LayerWeight { component, layer: l } => layer(m, component, l).weight = x.max(0.0),
        Input::LayerIor { component, layer: l } => layer(m, component, l).ior = x.clamp(1.0 / MAX_IOR, MAX_IOR),
        Input::LayerSpecularLevel { component, layer: l, ior } => layer(m, component, l).ior = specular_ior(x, ior),
    }
}

/// Texture coordinates, colour attributes and images, which materials' texture programs name
/// by index (`crate::texture::program`).
#[derive(Clone, Debug, Default)]
pub struct SceneTextures {
    /// The corner data of the scene's own (world-space) triangles; each instanced mesh has
    /// its own, with as many maps of each kind (`crate::scene::InstancedMeshDesc`).
    pub attributes: MeshAttributes,
    pub images: Vec<Image>,
}

/// Per-corner data of a mesh's triangles that texture programs read, by slot.
#[derive(Clone, Debug, Default)]
pub struct MeshAttributes {
    /// Per UV map, the (u, v) of each triangle's three corners.
    pub uv_maps: Vec<Vec<[[f32; 2]; 3]>>,
    /// Per colour attribute, the linear RGBA of each triangle's three corners.
    pub color_attributes: Vec<Vec<[[f32; 4]; 3]>>,
    /// Per tangent map, each triangle's three corners' tangent (xyz, in the mesh's space:
    /// world space for the scene's own triangles, object space for an instanced mesh) and
    /// bitangent sign (w), as Blender's MikkTSpace gives them for a UV map.
    pub tangents: Vec<Vec<[[f32; 4]; 3]>>,
}

impl MeshAttributes {
    /// Checks each map's length against the mesh's `triangles` and its values' finiteness.
    pub fn validate(&self, triangles: usize) -> Result<(), String> {
        fn check<const N: usize>(maps: &[Vec<[[f32; N]; 3]>], what: &str, triangles: usize) -> Result<(), String> {
            for (k, map) in maps.iter().enumerate() {
                if map.len() != triangles {
                    return Err(format!("{what} {k} has {} triangles' corners for {triangles} triangles", map.len()));
                }
                if let Some(i) = map.iter().position(|c| !c.iter().flatten().all(|x| x.is_finite())) {
                    return Err(format!("{what} {k}: triangle {i}'s values are not finite"));
                }
            }
            Ok(())
        }
        check(&self.uv_maps, "UV map", triangles)?;
        check(&self.tangents, "tangent map", triangles)?;
        check(&self.color_attributes, "colour attribute", triangles)
    }

    /// Whether the mesh has as many maps of each kind as `other` (slots are the scene's).
    pub fn same_slots(&self, other: &MeshAttributes) -> bool {
        self.uv_maps.len() == other.uv_maps.len()
            && self.tangents.len() == other.tangents.len()
            && self.color_attributes.len() == other.color_attributes.len()
    }
}

/// Where a point's per-corner data lives: its mesh's attributes and the triangle's index
/// there, and for an instanced mesh the map of its object-space tangents to world space.
#[derive(Clone, Copy, Debug)]
pub struct CornerData<'a> {
    pub attributes: &'a MeshAttributes,
    pub local: u32,
    /// The instance's linear map and whether it mirrors (the bitangent sign then flips).
    pub to_world: Option<(Mat3, bool)>,
}

/// A point of a triangle by its barycentric weights of the second and third corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrianglePoint {
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

impl SceneTextures {
    /// `material` as its textures make it at point `at` of triangle `tri` (world space, its
    /// corner data `corners`), filtered over `footprint`; borrowed unchanged for a material
    /// without textures.
    pub fn shade<'m>(
        &self,
        material: &'m Material,
        tri: &TriangleVerts,
        corners: CornerData,
        at: TrianglePoint,
        footprint: Footprint,
    ) -> Cow<'m, Material> {
        let Some(textures) = &material.textures else { return Cow::Borrowed(material) };
        let values = self.evaluate(textures, None, tri, corners, at, footprint, None);
        Cow::Owned(textures.resolve(material, &values))
    }

    /// The shading normal a normal map makes of the interpolated one, `ns`, at point `at`
    /// (read at mip level 0); None for a material without one.
    pub fn normal_at(&self, material: &Material, tri: &TriangleVerts, corners: CornerData, at: TrianglePoint, ns: Vec3) -> Option<Vec3> {
        let textures = material.textures.as_ref()?;
        let reg = textures.normal()?;
        let values = self.evaluate(textures, Some(reg), tri, corners, at, Footprint::default(), Some(ns));
        values.get(reg as usize).and_then(|v| v.v.truncate().try_normalize())
    }

    /// The transparency a texture gives `material` at point `at` (read at mip level 0, as rays
    /// crossing the surface read it); the material's constant without one.
    pub fn transparency_at(&self, material: &Material, tri: &TriangleVerts, corners: CornerData, at: TrianglePoint) -> f32 {
        let Some((textures, reg)) = material.textures.as_ref().and_then(|t| Some((t, t.transparency()?))) else {
            return material.transparency;
        };
        let values = self.evaluate(textures, Some(reg), tri, corners, at, Footprint::default(), None);
        values.get(reg as usize).map_or(0.0, |v| v.v.x).clamp(0.0, 1.0)
    }

    /// The program's values at point `at` (those up to operation `through`, or all). With the
    /// interpolated normal `ns` (for the shading normal) the tangents and UV gradients normal
    /// maps and Bump read are made too; without it they are left out, and those operations
    /// give the +z axis cheaply, which no material value reads.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &self,
        textures: &Textures,
        through: Option<Reg>,
        tri: &TriangleVerts,
        corners: CornerData,
        at: TrianglePoint,
        footprint: Footprint,
        ns: Option<Vec3>,
    ) -> Vec<Value> {
        let program = &textures.program;
        let uv = uv_values(corners, tri, at, footprint);
        let colors = attribute_values(corners, at);
        let (tangents, gradients) = match ns {
            Some(_) => (tangent_values(corners, at), if program.has_bump() { uv_gradients(corners, tri) } else { Vec::new() }),
            None => (Vec::new(), Vec::new()),
        };
        let normal = ns.unwrap_or(Vec3::Z);
        // Where object-space normals go: the inverse transpose, up to a positive factor.
        let object_axes = corners.to_world.map(|(linear, _)| inverse_at_unit_scale(linear).0.transpose());
        let inputs = ShadingInputs { uv: &uv, colors: &colors, tangents: &tangents, normal, uv_gradients: &gradients, object_axes };
        let count = through.map_or(program.ops().len(), |r| r as usize + 1);
        let mut values = Vec::with_capacity(count);
        program.eval_first(count, &inputs, &self.images, &mut values);
        values
    }
}

/// Each UV map's surface gradients (∇u, ∇v) over the triangle: the vectors G in its plane
/// with G · e = the change of u (or v) along each edge e.
fn uv_gradients(corners: CornerData, tri: &TriangleVerts) -> Vec<(Vec3, Vec3)> {
    let (e1, e2) = (tri.p1 - tri.p0, tri.p2 - tri.p0);
    let gradient = |d1: f32, d2: f32| {
        // G = α e1 + β e2 with G · e1 = d1 and G · e2 = d2.
        let Some((alpha, beta)) = solve_edge_gram(e1, e2, d1, d2) else { return Vec3::ZERO };
        let g = e1 * alpha + e2 * beta;
        if g.is_finite() {
            g
        } else {
            Vec3::ZERO
        }
    };
    let per_map = |map: &Vec<[[f32; 2]; 3]>| {
        let [c0, c1, c2] = map[corners.local as usize].map(Vec2::from);
        let (d1, d2) = (c1 - c0, c2 - c0);
        (gradient(d1.x, d2.x), gradient(d1.y, d2.y))
    };
    corners.attributes.uv_maps.iter().map(per_map).collect()
}

/// Each tangent map's world-space tangent and bitangent sign at the point.
fn tangent_values(corners: CornerData, at: TrianglePoint) -> Vec<Vec4> {
    let b0 = 1.0 - at.b1 - at.b2;
    let value = |map: &Vec<[[f32; 4]; 3]>| {
        let [c0, c1, c2] = map[corners.local as usize].map(Vec4::from);
        let tangent = c0.truncate() * b0 + c1.truncate() * at.b1 + c2.truncate() * at.b2;
        // The sign is a corner's, not interpolated: MikkTSpace gives a triangle one sign.
        match corners.to_world {
            None => tangent.extend(c0.w),
            Some((linear, mirrored)) => (linear * tangent).extend(if mirrored { -c0.w } else { c0.w }),
        }
    };
    corners.attributes.tangents.iter().map(value).collect()
}

fn uv_values(corners: CornerData, tri: &TriangleVerts, at: TrianglePoint, footprint: Footprint) -> Vec<Value> {
    let edges = (tri.p1 - tri.p0, tri.p2 - tri.p0);
    let local = corners.local as usize;
    let corner_uv = |map: &Vec<[[f32; 2]; 3]>| map[local].map(Vec2::from);
    corners.attributes.uv_maps.iter().map(|map| uv_at(corner_uv(map), at.b1, at.b2, edges, footprint.dpdx, footprint.dpdy)).collect()
}

fn attribute_values(corners: CornerData, at: TrianglePoint) -> Vec<Vec4> {
    let value = |map: &Vec<[[f32; 4]; 3]>| {
        let [c0, c1, c2] = map[corners.local as usize].map(Vec4::from);
        crate::math::interpolate_corners(c0, c1, c2, at.b1, at.b2)
    };
    corners.attributes.color_attributes.iter().map(value).collect()
}

/// A shading point's extent on its surface per pixel step (from the eye ray's differentials),
/// which texture lookups filter over; zero for points no camera ray found (light paths).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    pub dpdx: Vec3,
    pub dpdy: Vec3,
}
