//! Textured material inputs: which of a material's values a texture program drives, and the
//! material those values make at a shading point.
//!
//! A material with textured inputs keeps its constant values as the fallback (and as what
//! the scene's summaries, such as whether a layer can be specular, start from); at a shading
//! point [`Textures::resolve`] evaluates the program once and writes each bound result into a
//! copy of the material, held to the range the input takes (a colour is an albedo in [0, 1],
//! weights non-negative, an index of refraction positive). Roughness and Specular IOR Level
//! are mapped to κ and an index as the add-on maps constant ones. Emission is not among
//! the inputs: the emitters' light distribution is built from constant emission.
use super::{kappa_from_roughness, specular_ior, Material, MAX_IOR};
use crate::texture::program::{Program, Reg, Value};
use glam::Vec3;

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
        Input::ComponentWeight { component } => m.components[component as usize].weight = x.max(0.0),
        Input::LayerColor { component, layer: l } => layer(m, component, l).color = v.clamp(Vec3::ZERO, Vec3::ONE),
        Input::LayerRoughness { component, layer: l } => layer(m, component, l).kappa = kappa_from_roughness(x),
        Input::LayerWeight { component, layer: l } => layer(m, component, l).weight = x.max(0.0),
        Input::LayerIor { component, layer: l } => layer(m, component, l).ior = x.clamp(1.0 / MAX_IOR, MAX_IOR),
        Input::LayerSpecularLevel { component, layer: l, ior } => layer(m, component, l).ior = specular_ior(x, ior),
    }
}
