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
use crate::accel::TriangleVerts;
use crate::texture::program::{solve_edge_gram, uv_at, Program, Reg, ShadingInputs, Value};
use crate::texture::Image;
use glam::{Vec2, Vec3, Vec4};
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
    /// Per UV map, the (u, v) of each triangle's three corners.
    pub uv_maps: Vec<Vec<[[f32; 2]; 3]>>,
    /// Per colour attribute, the linear RGBA of each triangle's three corners.
    pub color_attributes: Vec<Vec<[[f32; 4]; 3]>>,
    /// Per tangent map, each triangle's three corners' tangent (xyz, world space) and
    /// bitangent sign (w), as Blender's MikkTSpace gives them for a UV map.
    pub tangents: Vec<Vec<[[f32; 4]; 3]>>,
    pub images: Vec<Image>,
}

/// A point of a triangle by its barycentric weights of the second and third corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrianglePoint {
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

impl SceneTextures {
    /// `material` as its textures make it at point `at` of triangle `tri`, filtered over
    /// `footprint`; borrowed unchanged for a material without textures.
    pub fn shade<'m>(&self, material: &'m Material, tri: &TriangleVerts, at: TrianglePoint, footprint: Footprint) -> Cow<'m, Material> {
        let Some(textures) = &material.textures else { return Cow::Borrowed(material) };
        let values = self.evaluate(textures, None, tri, at, footprint, None);
        Cow::Owned(textures.resolve(material, &values))
    }

    /// The shading normal a normal map makes of the interpolated one, `ns`, at point `at`
    /// (read at mip level 0); None for a material without one.
    pub fn normal_at(&self, material: &Material, tri: &TriangleVerts, at: TrianglePoint, ns: Vec3) -> Option<Vec3> {
        let textures = material.textures.as_ref()?;
        let reg = textures.normal()?;
        let values = self.evaluate(textures, Some(reg), tri, at, Footprint::default(), Some(ns));
        values.get(reg as usize).and_then(|v| v.v.truncate().try_normalize())
    }

    /// The transparency a texture gives `material` at point `at` (read at mip level 0, as rays
    /// crossing the surface read it); the material's constant without one.
    pub fn transparency_at(&self, material: &Material, tri: &TriangleVerts, at: TrianglePoint) -> f32 {
        let Some((textures, reg)) = material.textures.as_ref().and_then(|t| Some((t, t.transparency()?))) else {
            return material.transparency;
        };
        let values = self.evaluate(textures, Some(reg), tri, at, Footprint::default(), None);
        values.get(reg as usize).map_or(0.0, |v| v.v.x).clamp(0.0, 1.0)
    }

    /// The program's values at point `at` (those up to operation `through`, or all). With the
    /// interpolated normal `ns` (for the shading normal) the tangents and UV gradients normal
    /// maps and Bump read are made too; without it they are left out, and those operations
    /// give the +z axis cheaply, which no material value reads.
    fn evaluate(
        &self,
        textures: &Textures,
        through: Option<Reg>,
        tri: &TriangleVerts,
        at: TrianglePoint,
        footprint: Footprint,
        ns: Option<Vec3>,
    ) -> Vec<Value> {
        let program = &textures.program;
        let uv = self.uv_values(tri, at, footprint);
        let colors = self.attribute_values(at);
        let (tangents, gradients) = match ns {
            Some(_) => (self.tangent_values(at), if program.has_bump() { self.uv_gradients(tri, at) } else { Vec::new() }),
            None => (Vec::new(), Vec::new()),
        };
        let normal = ns.unwrap_or(Vec3::Z);
        let inputs = ShadingInputs { uv: &uv, colors: &colors, tangents: &tangents, normal, uv_gradients: &gradients };
        let count = through.map_or(program.ops().len(), |r| r as usize + 1);
        let mut values = Vec::with_capacity(count);
        program.eval_first(count, &inputs, &self.images, &mut values);
        values
    }

    /// Each UV map's surface gradients (∇u, ∇v) over triangle `at.prim`: the vectors G in
    /// its plane with G · e = the change of u (or v) along each edge e.
    fn uv_gradients(&self, tri: &TriangleVerts, at: TrianglePoint) -> Vec<(Vec3, Vec3)> {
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
            let [c0, c1, c2] = map[at.prim as usize].map(Vec2::from);
            let (d1, d2) = (c1 - c0, c2 - c0);
            (gradient(d1.x, d2.x), gradient(d1.y, d2.y))
        };
        self.uv_maps.iter().map(per_map).collect()
    }

    fn tangent_values(&self, at: TrianglePoint) -> Vec<Vec4> {
        let b0 = 1.0 - at.b1 - at.b2;
        let value = |map: &Vec<[[f32; 4]; 3]>| {
            let [c0, c1, c2] = map[at.prim as usize].map(Vec4::from);
            // The sign is a corner's, not interpolated: MikkTSpace gives a triangle one sign.
            (c0.truncate() * b0 + c1.truncate() * at.b1 + c2.truncate() * at.b2).extend(c0.w)
        };
        self.tangents.iter().map(value).collect()
    }

    fn uv_values(&self, tri: &TriangleVerts, at: TrianglePoint, footprint: Footprint) -> Vec<Value> {
        let edges = (tri.p1 - tri.p0, tri.p2 - tri.p0);
        let corners = |map: &Vec<[[f32; 2]; 3]>| map[at.prim as usize].map(Vec2::from);
        self.uv_maps.iter().map(|map| uv_at(corners(map), at.b1, at.b2, edges, footprint.dpdx, footprint.dpdy)).collect()
    }

    fn attribute_values(&self, at: TrianglePoint) -> Vec<Vec4> {
        let b0 = 1.0 - at.b1 - at.b2;
        let value = |map: &Vec<[[f32; 4]; 3]>| {
            let [c0, c1, c2] = map[at.prim as usize].map(Vec4::from);
            c0 * b0 + c1 * at.b1 + c2 * at.b2
        };
        self.color_attributes.iter().map(value).collect()
    }
}

/// A shading point's extent on its surface per pixel step (from the eye ray's differentials),
/// which texture lookups filter over; zero for points no camera ray found (light paths).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    pub dpdx: Vec3,
    pub dpdy: Vec3,
}
