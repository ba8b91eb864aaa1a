//! Materials, the paper's Section 4: a material is a stack of κ layers.
//!
//! Each layer has κ ∈ [0,1]: 0 is Lambertian, 1 a perfect mirror (or perfect refraction for
//! a transmitting layer), and a GGX microfacet lobe of width α(κ) lies between (`ggx`; the
//! paper uses Blinn-Phong of exponent 1024κ + 1 and allows any lobe with such a κ). A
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
//!
//! Lobes (`layer` picks one from kind and κ):
//! - reflect κ = 0: Lambertian, f = colour/π, in the hemisphere of `wo` on either side
//!   (`lambert`); transmit κ = 0: the same lobe on the far side (translucency);
//! - 0 < κ < 1: GGX visible normals, reflected (`ggx`, with the light of multiple
//!   scattering given back by albedo scaling at `wo` as in Cycles' Multiscatter GGX,
//!   `ggx_energy`) or refracted with the Walter et al. Jacobian (`glossy_transmission`);
//! - κ = 1: the delta mirror and Snell refraction (`specular`).
//!
//! Transmission uses η = ior entering from the front and 1/ior leaving from the back, and
//! so does Fresnel (`fresnel`). A material's `eval`/`pdf` are the layer-probability
//! weighted sums over its non-delta layers, and `sample` is one-sample MIS (balance
//! heuristic) over them. Unusable parameters (NaN, ior ≤ 0, κ outside [0, 1], negative
//! weights) are clamped or make a layer inert; no query returns NaN or infinity.
use glam::{Vec2, Vec3};

pub mod cutout;
mod fresnel;
pub mod ggx;
pub mod ggx_energy;
mod glossy_transmission;
mod lambert;
mod layer;
mod rough_dielectric;
mod specular;
pub mod textured;

#[cfg(test)]
mod chi2;
#[cfg(test)]
mod tests;

pub use fresnel::{fresnel_dielectric, relative_eta, MAX_IOR};
pub use layer::LayerSample;
use layer::{ReflectLobe, Stacked};
pub use specular::{mirror, refract};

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
    /// Dispersion as Blender's convention has it, the inverse Abbe number 1/V_d (0: none);
    /// the layers' `ior` is the index at the d line (587.6 nm). See `crate::spectral`.
    pub dispersion: f32,
    /// Layers with κ above this are specular in the paper's partition (Scene::build sets
    /// every material's to the scene's setting; the paper's is 0.2).
    pub specular_threshold: f32,
    /// How camera rays see the material (Blender's holdout and camera visibility).
    pub camera: CameraResponse,
    /// The share of the surface light crosses unchanged, as a cut-out (Principled Alpha below
    /// 1, a white Transparent BSDF mixed in), in [0, 1]. The components and the emission are
    /// the rest of the surface's, so their weights add up to at most 1 − transparency; rays
    /// pass the transparent share by [`cutout`], not by a layer.
    pub transparency: f32,
    /// Inputs driven by textures (`textured`); None for a material of constants. The values
    /// above are the fallback and what a textured input starts from.
    pub textures: Option<std::sync::Arc<textured::Textures>>,
}

/// The widest glossy lobe the add-on's roughness mapping gives (κ 0 would be Lambertian).
pub const WIDEST_GLOSSY_KAPPA: f32 = 1e-6;

/// Dial's κ for a Blender roughness r: the GGX lobe of Blender's width α = r²
/// (`ggx::kappa`), kept at [`WIDEST_GLOSSY_KAPPA`] or more; the add-on's mapping of constant
/// roughness (addon/sync/material.py `kappa_from_roughness`) for textured ones.
pub fn kappa_from_roughness(roughness: f32) -> f32 {
    let r = if roughness.is_finite() { roughness.clamp(0.0, 1.0) } else { 0.5 };
    ggx::kappa(r * r).max(WIDEST_GLOSSY_KAPPA)
}

/// The index whose normal-incidence Fresnel reflectance is Blender's F0 for `ior` scaled by
/// 2 × `level` (Principled's Specular IOR Level; add-on `specular_ior`).
pub fn specular_ior(level: f32, ior: f32) -> f32 {
    let n = if ior.is_finite() { ior.max(1e-3) } else { 1.5 };
    let f0 = ((n - 1.0) / (n + 1.0)).powi(2);
    let level = if level.is_finite() { level } else { 0.5 };
    let root = (2.0 * level * f0).clamp(0.0, 0.99).sqrt();
    (1.0 + root) / (1.0 - root)
}

/// What a camera ray (or a ray that has only crossed straight-through surfaces since the
/// camera) makes of a surface; every other ray sees the material as it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraResponse {
    /// The share of the surface that is a holdout (Holdout shader, object or collection): it
    /// shows nothing and makes that share of the pixel transparent (alpha), in [0, 1].
    pub holdout: f32,
    /// False: camera rays pass through the surface as if it were not there (Blender's Ray
    /// Visibility > Camera); it still reflects, casts shadows and emits for every other ray.
    pub visible: bool,
}

impl Default for CameraResponse {
    fn default() -> CameraResponse {
        CameraResponse { holdout: 0.0, visible: true }
    }
}

/// Which layers a query sees: the paper's integrator handles diffuse layers
/// (κ ≤ [`SPECULAR_THRESHOLD`]) and specular ones (κ above it) by different techniques.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LayerFilter {
    #[default]
    All,
    Diffuse,
    Specular,
}

impl LayerFilter {
    /// Whether the filter takes `layer`, for layers above `threshold` being specular.
    pub fn accepts(self, layer: &Layer, threshold: f32) -> bool {
        match self {
            LayerFilter::All => true,
            LayerFilter::Diffuse => !layer.is_specular_at(threshold),
            LayerFilter::Specular => layer.is_specular_at(threshold),
        }
    }
}

/// One sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf, over the whole material (one-sample MIS over its non-delta layers;
    /// over the filter's layers for [`Material::sample_filtered`]). For a delta sample, the
    /// chosen layer's colour (its probability cancels).
    pub weight: Vec3,
    /// Solid-angle pdf of `wi` over the whole material's non-delta layers (the filter's, for
    /// [`Material::sample_filtered`]), including the layer choice, so it integrates to at
    /// most 1; for a delta sample, the probability of having chosen that delta layer.
    pub pdf: f32,
    /// The chosen layer is a perfect mirror or perfect refraction (κ = 1).
    pub delta: bool,
    /// κ of the chosen layer (the paper's diffuse/specular classification uses it).
    pub kappa: f32,
    /// Whether `wi` is on `wo`'s side (`Reflect`) or across the surface (`Transmit`): the
    /// chosen layer's kind, except that a perfectly refracting layer reports `Reflect` when
    /// total internal reflection sent its sample to the mirror direction.
    pub kind: LayerKind,
}

/// A material's BSDF at a fixed `wo` ([`Material::at_wo`]).
#[derive(Clone, Copy, Debug)]
pub struct BsdfAtWo {
    /// The layers with a share at `wo`, each with its probability, in the material's order.
    layers: [Option<(layer::LayerAtWo, f32)>; BsdfAtWo::CAPACITY],
}

impl BsdfAtWo {
    /// Layers it holds: a Principled BSDF maps onto at most six (material.py in the add-on).
    pub const CAPACITY: usize = 6;

    /// `Material::eval_pdf_filtered(wo, wi, filter)` for the `wo` and filter it was made for.
    #[inline]
    pub fn eval_pdf(&self, wi: Vec3) -> (Vec3, f32) {
        mix(self.layers.iter().flatten().map(|&(at, p)| (p, at.eval_pdf(wi))))
    }

    pub fn eval(&self, wi: Vec3) -> Vec3 {
        self.eval_pdf(wi).0
    }

    /// The BSDF as one GGX reflection lobe and a Lambertian part, when that is what it is (a
    /// glossy paint, a rough metal): the form gathering evaluates across a run's vertices
    /// in arrays. None for any other mix (transmission, two glossy lobes, none).
    pub fn glossy_form(&self) -> Option<GlossyForm> {
        let mut form = GlossyForm { alpha: 0.0, glossy: Vec3::ZERO, lambertian: Vec3::ZERO, side: 0.0 };
        for &(at, p) in self.layers.iter().flatten() {
            let (lobe, albedo, side) = at.reflect_lobe()?;
            form.side = side;
            match lobe {
                ReflectLobe::Lambertian => form.lambertian += p * albedo * std::f32::consts::FRAC_1_PI,
                ReflectLobe::Glossy { alpha } if form.alpha == 0.0 => (form.alpha, form.glossy) = (alpha, p * albedo),
                ReflectLobe::Glossy { .. } => return None,
            }
        }
        (form.alpha > 0.0).then_some(form)
    }
}

/// Σ p × (f, pdf) over layers' (p, (f, pdf)) in order; zeros where the sum is not finite.
#[inline]
fn mix(layers: impl Iterator<Item = (f32, (Vec3, f32))>) -> (Vec3, f32) {
    let (mut f, mut pdf) = (Vec3::ZERO, 0.0);
    for (p, (layer_f, layer_pdf)) in layers {
        f += p * layer_f;
        pdf += p * layer_pdf;
    }
    if f.is_finite() && pdf.is_finite() {
        (f, pdf)
    } else {
        (Vec3::ZERO, 0.0)
    }
}

/// [`BsdfAtWo::glossy_form`]: f(wi) = `glossy` × the GGX lobe f_ss of width `alpha` at
/// (wo, wi) + `lambertian`, for `wi` on `wo`'s side (`side`: the sign of wo's z), else 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlossyForm {
    pub alpha: f32,
    /// Share × colour of the glossy layer, with its energy compensation at `wo`.
    pub glossy: Vec3,
    /// Σ share × colour / π of the Lambertian layers.
    pub lambertian: Vec3,
    pub side: f32,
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
            dispersion: 0.0,
            specular_threshold: SPECULAR_THRESHOLD,
            camera: CameraResponse::default(),
            transparency: 0.0,
            textures: None,
        }
    }

    /// Whether `layer` is specular in this material's partition (κ above its threshold).
    pub fn is_specular_layer(&self, layer: &Layer) -> bool {
        layer.is_specular_at(self.specular_threshold)
    }

    /// Some layer is diffuse (VPLs are stored and photons deposited on such materials).
    pub fn has_diffuse_layer(&self) -> bool {
        self.layers().any(|l| !self.is_specular_layer(l))
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// Some layer transmits. Opaque materials are two-sided for reflection, but seen from
    /// the back their Fresnel layers use 1/ior (as for the inside of glass); a renderer
    /// may prefer to flip the shading frame of opaque materials to their front instead.
    pub fn is_transmissive(&self) -> bool {
        self.layers().any(|l| l.kind == LayerKind::Transmit)
    }

    /// All layers, flattened over components in order (the order of
    /// [`Material::layer_probabilities`]).
    pub fn layers(&self) -> impl Iterator<Item = &Layer> + '_ {
        self.components.iter().flat_map(|c| c.layers.iter())
    }

    /// Probability of each layer (flattened over components, in order) being chosen for `wo`.
    ///
    /// Component weights are normalised if they sum to more than 1 (a smaller sum absorbs
    /// the rest); within a component, each layer takes its [`Layer::selection_fraction`]
    /// of the mass the layers above it left. Degenerate `wo` gives all zeros.
    pub fn layer_probabilities(&self, wo: Vec3) -> Vec<f32> {
        self.weighted_layers(wo).map(|(_, p)| p).collect()
    }

    /// Total probability of choosing a layer that `filter` accepts. To sample only within
    /// the filter (no `None` for the other layers' mass), pass `u_layer × mass` to
    /// [`Material::sample_filtered`], then divide the returned pdf by the mass and
    /// multiply the returned weight by it.
    pub fn layer_mass(&self, wo: Vec3, filter: LayerFilter) -> f32 {
        self.weighted_layers(wo).filter(|(l, _)| filter.accepts(l, self.specular_threshold)).map(|(_, p)| p).sum()
    }

    /// Layers with their probabilities for `wo`, without allocating.
    fn weighted_layers(&self, wo: Vec3) -> impl Iterator<Item = (&Layer, f32)> + '_ {
        self.stacked_layers(wo).map(|(l, p)| (l.layer, p))
    }

    /// [`Material::weighted_layers`] with the layer above each in its stack. Over a rough
    /// dielectric's surface (`layer::Stacked`) the reflecting layer keeps its probability
    /// only for the share the refracting layer's weight leaves, and the refracting layer,
    /// the dielectric lobe, takes the rest.
    fn stacked_layers(&self, wo: Vec3) -> impl Iterator<Item = (Stacked<'_>, f32)> + '_ {
        let usable = |w: f32| if w.is_finite() && w > 0.0 { w } else { 0.0 };
        let total: f32 = self.components.iter().map(|c| usable(c.weight)).sum();
        let valid = wo.is_finite() && wo.z != 0.0 && total.is_finite() && total > 0.0;
        let scale = if valid { 1.0 / total.max(1.0) } else { 0.0 };
        self.components.iter().flat_map(move |c| {
            let mut left = usable(c.weight) * scale;
            let mut moved = 0.0;
            c.layers.iter().enumerate().map(move |(i, l)| {
                let p = if left > 0.0 { left * l.selection_fraction(wo) } else { 0.0 };
                left = (left - p).max(0.0);
                let mut share = p + std::mem::take(&mut moved);
                if let Some(below) = c.layers.get(i + 1).filter(|below| l.is_dielectric_over(below)) {
                    moved = p * below.selection_fraction(wo);
                    share -= moved;
                }
                let above = i.checked_sub(1).map(|j| &c.layers[j]);
                (Stacked { layer: l, above }, share.max(0.0))
            })
        })
    }

    /// BSDF summed over all non-delta layers, each weighted by its probability.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.eval_pdf_filtered(wo, wi, LayerFilter::All).0
    }

    /// Solid-angle pdf of sampling `wi` (non-delta layers only).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf_filtered(wo, wi, LayerFilter::All).1
    }

    /// The diffuse-filter BSDF when it depends on no direction (Lambertian and translucent
    /// diffuse layers, no Fresnel-weighted layer anywhere): [light arriving on the side of
    /// `wo`, light arriving from the other side]. Gathering evaluates it once per vertex or
    /// VPL instead of once per pair.
    pub fn constant_diffuse(&self) -> Option<[Vec3; 2]> {
        let layers = || self.components.iter().flat_map(|c| c.layers.iter());
        let varies = layers().any(|l| {
            let diffuse = LayerFilter::Diffuse.accepts(l, self.specular_threshold) && !l.is_delta();
            l.weight > 0.0 && (l.fresnel || (diffuse && l.clamped_kappa() > 0.0))
        });
        if varies {
            return None;
        }
        let up = Vec3::Z;
        Some([self.eval_filtered(up, up, LayerFilter::Diffuse), self.eval_filtered(up, -up, LayerFilter::Diffuse)])
    }

    /// [`Material::constant_diffuse`] relative to the shading normal instead of to a fixed
    /// direction whose local z is `fixed_z`: [light from the normal's side, from below]; both
    /// zero when the fixed direction grazes (no response then).
    pub fn constant_diffuse_by_side(constant: [Vec3; 2], fixed_z: f32) -> [Vec3; 2] {
        let [same, other] = constant;
        if fixed_z > 0.0 {
            [same, other]
        } else if fixed_z < 0.0 {
            [other, same]
        } else {
            [Vec3::ZERO; 2]
        }
    }

    /// [`Material::eval`] restricted to the layers `filter` accepts.
    pub fn eval_filtered(&self, wo: Vec3, wi: Vec3, filter: LayerFilter) -> Vec3 {
        self.eval_pdf_filtered(wo, wi, filter).0
    }

    /// [`Material::pdf`] restricted to the layers `filter` accepts: the density of
    /// [`Material::sample_filtered`] with the same filter.
    pub fn pdf_filtered(&self, wo: Vec3, wi: Vec3, filter: LayerFilter) -> f32 {
        self.eval_pdf_filtered(wo, wi, filter).1
    }

    /// BSDF and pdf in one pass over the layers (what next-event estimation needs).
    pub fn eval_pdf_filtered(&self, wo: Vec3, wi: Vec3, filter: LayerFilter) -> (Vec3, f32) {
        mix(self.evaluated_layers(wo, filter).map(|(stacked, p)| (p, stacked.eval_pdf(wo, wi))))
    }

    /// [`Material::eval_pdf_filtered`], from `at` (this material's `at_wo(wo, filter)`) when
    /// given: the same value to the bit.
    pub fn eval_pdf_filtered_at(&self, wo: Vec3, wi: Vec3, filter: LayerFilter, at: Option<&BsdfAtWo>) -> (Vec3, f32) {
        match at {
            Some(at) => at.eval_pdf(wi),
            None => self.eval_pdf_filtered(wo, wi, filter),
        }
    }

    /// The layers a filtered evaluation at `wo` sums, with their probabilities: those `filter`
    /// accepts that have a share there and are not deltas.
    fn evaluated_layers(&self, wo: Vec3, filter: LayerFilter) -> impl Iterator<Item = (Stacked<'_>, f32)> + '_ {
        self.stacked_layers(wo)
            .filter(move |&(stacked, p)| p > 0.0 && filter.accepts(stacked.layer, self.specular_threshold) && !stacked.layer.is_delta())
    }

    /// The layers `filter` accepts at a fixed `wo` (an eye vertex's), their probabilities and
    /// lobes worked out once: [`BsdfAtWo::eval`] is then `eval_filtered(wo, wi, filter)`, the
    /// same to the bit, without the Fresnel weights and lobe choices per `wi`. None when more
    /// than [`BsdfAtWo::CAPACITY`] layers take part.
    pub fn at_wo(&self, wo: Vec3, filter: LayerFilter) -> Option<BsdfAtWo> {
        let mut out = BsdfAtWo { layers: [None; BsdfAtWo::CAPACITY] };
        let mut slots = out.layers.iter_mut();
        for (stacked, p) in self.evaluated_layers(wo, filter) {
            if let Some(at) = stacked.at(wo) {
                *slots.next()? = Some((at, p));
            }
        }
        Some(out)
    }

    /// Chooses a layer with `u_layer`, then a direction with `u`.
    pub fn sample(&self, wo: Vec3, u_layer: f32, u: Vec2) -> Option<BsdfSample> {
        self.sample_filtered(wo, u_layer, u, LayerFilter::All)
    }

    /// [`Material::sample`] among the layers `filter` accepts: layer j is chosen with its
    /// probability P_j(wo) and the mass of the other layers (and the absorbed mass) gives
    /// `None`, so the sample stays unbiased for the filtered part of the BSDF. Non-delta
    /// samples are weighted by the one-sample MIS (balance heuristic) over the filter's
    /// non-delta layers.
    pub fn sample_filtered(&self, wo: Vec3, u_layer: f32, u: Vec2, filter: LayerFilter) -> Option<BsdfSample> {
        self.sample_filtered_at(wo, u_layer, u, filter, None)
    }

    /// [`Material::sample_filtered`], the sampled direction's MIS sum over the layers taken from
    /// `at` (this material's `at_wo(wo, filter)`) when given: the same sample to the bit, with
    /// the layers' lobes at `wo` not worked out again.
    pub fn sample_filtered_at(&self, wo: Vec3, u_layer: f32, u: Vec2, filter: LayerFilter, at: Option<&BsdfAtWo>) -> Option<BsdfSample> {
        let mut cumulative = 0.0;
        let (stacked, p) = self.stacked_layers(wo).filter(|(l, _)| filter.accepts(l.layer, self.specular_threshold)).find(|&(_, p)| {
            cumulative += p;
            p > 0.0 && u_layer < cumulative
        })?;
        // Where u_layer fell within the chosen layer's share is uniform again.
        let u_choice = ((u_layer - (cumulative - p)) / p).clamp(0.0, 1.0 - f32::EPSILON);
        let chosen = stacked.sample(wo, u, u_choice)?;
        let kappa = stacked.layer.clamped_kappa();
        // The side wi ended on, which differs from the layer's kind only when perfect
        // refraction falls back to the mirror direction under total internal reflection.
        let kind = if chosen.wi.z * wo.z > 0.0 { LayerKind::Reflect } else { LayerKind::Transmit };
        if chosen.delta {
            return Some(BsdfSample { wi: chosen.wi, weight: chosen.weight, pdf: p, delta: true, kappa, kind });
        }
        let (f, pdf) = self.eval_pdf_filtered_at(wo, chosen.wi, filter, at);
        if pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        let weight = f * chosen.wi.z.abs() / pdf;
        if !weight.is_finite() || weight.min_element() < 0.0 {
            return None;
        }
        Some(BsdfSample { wi: chosen.wi, weight, pdf, delta: false, kappa, kind })
    }
}
