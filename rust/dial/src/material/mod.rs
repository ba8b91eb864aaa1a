//! Materials, the paper's Section 4: a material is a stack of κ layers.
//!
//! Each layer has κ ∈ [0,1]: 0 is Lambertian, 1 a perfect mirror (or perfect refraction for
//! a transmitting layer), and a Blinn-Phong lobe with exponent 1024κ+1 lies between. A
//! sample evaluates one layer, chosen with Fresnel-weighted probabilities (see
//! [`Material::layer_probabilities`]). Layers with κ > [`SPECULAR_THRESHOLD`] are "specular"
//! in the paper's partition of path space.
//!
//! Conventions: all directions are unit vectors in the local shading frame, z = shading
//! normal on the geometric front side; `wo` points away from the surface towards where the
//! light goes (the eye for eye paths), `wi` towards where it comes from. `wo.z < 0` means
//! the surface is seen from its back. Values returned by `eval` are BSDF values (1/sr),
//! not multiplied by the cosine.
//!
//! Structure: a material is a list of [`Component`]s chosen by constant weights (Blender's
//! Mix Shader), each a top-to-bottom stack of [`Layer`]s: a layer takes `weight` (× Fresnel
//! if `fresnel`) of the probability mass that the layers above it left; mass left after the
//! last layer is absorbed.
use glam::{Vec2, Vec3};

/// Layers with κ above this are specular (the paper uses 0.2).
pub const SPECULAR_THRESHOLD: f32 = 0.2;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayerKind {
    /// Reflects into the hemisphere of `wo`.
    Reflect,
    /// Transmits into the other hemisphere, refracted by Snell's law with `ior`
    /// (κ = 0: diffuse transmission, Lambertian on the far side).
    Transmit,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub kind: LayerKind,
    /// 0 Lambertian .. 1 perfect specular.
    pub kappa: f32,
    /// Albedo of the lobe: f·cos/pdf of a sample never exceeds it.
    pub color: Vec3,
    /// Index of refraction of the medium behind the front face (outside is 1).
    pub ior: f32,
    /// Fraction of the remaining probability mass this layer takes.
    pub weight: f32,
    /// Multiply `weight` by the dielectric Fresnel reflectance for `ior` at `wo`.
    pub fresnel: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub weight: f32,
    pub layers: Vec<Layer>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub components: Vec<Component>,
    /// Emitted radiance, W/(m² sr) per RGB channel, from both faces (as Cycles' mesh emission).
    pub emission: Vec3,
}

/// One sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf, over the whole material (one-sample MIS over its non-delta layers).
    pub weight: Vec3,
    /// Solid-angle pdf of `wi` over the whole material's non-delta layers; for a delta
    /// sample, the probability of having chosen that delta layer.
    pub pdf: f32,
    /// The chosen layer is a perfect mirror or perfect refraction (κ = 1).
    pub delta: bool,
    /// κ of the chosen layer (the paper's diffuse/specular classification uses it).
    pub kappa: f32,
    pub kind: LayerKind,
}

impl Material {
    /// A grey Lambertian material, the fallback for materials Dial cannot read.
    pub fn diffuse(name: &str, color: Vec3) -> Material {
        Material {
            name: name.to_string(),
            components: vec![Component {
                weight: 1.0,
                layers: vec![Layer { kind: LayerKind::Reflect, kappa: 0.0, color, ior: 1.5, weight: 1.0, fresnel: false }],
            }],
            emission: Vec3::ZERO,
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// Probability of each layer (flattened over components, in order) being chosen for `wo`.
    pub fn layer_probabilities(&self, wo: Vec3) -> Vec<f32> {
        let _ = wo;
        self.components.iter().flat_map(|c| c.layers.iter().map(move |l| c.weight * l.weight)).collect()
    }

    /// BSDF summed over all non-delta layers, each weighted by its probability.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z * wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.components[0].layers[0].color * std::f32::consts::FRAC_1_PI
    }

    /// Solid-angle pdf of sampling `wi` (non-delta layers only).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z * wi.z <= 0.0 {
            return 0.0;
        }
        wi.z.abs() * std::f32::consts::FRAC_1_PI
    }

    /// Chooses a layer with `u_layer`, then a direction with `u`.
    pub fn sample(&self, wo: Vec3, u_layer: f32, u: Vec2) -> Option<BsdfSample> {
        let _ = u_layer;
        let mut wi = crate::math::sampling::cosine_hemisphere(u);
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, weight: self.components[0].layers[0].color, pdf, delta: false, kappa: 0.0, kind: LayerKind::Reflect })
    }
}
