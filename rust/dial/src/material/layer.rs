//! One layer on its own: its sanitised parameters, the lobe they select, and the layer's
//! BSDF, pdf and sampling, which [`Material`](super::Material) mixes.
//!
//! The lobes are written for `wo` on the +z side. A layer mirrors both directions through
//! the tangent plane when `wo.z < 0`: that makes reflection two-sided (as in Blender) and
//! puts the back side's relative index 1/ior into the transmitting lobes.
use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_average, fresnel_dielectric, relative_eta, MAX_IOR};
use super::{ggx, ggx_energy, glossy_transmission, lambert, rough_dielectric, specular, Layer, LayerKind};

/// Closer to 1 than this, rough refraction has no usable half vector (every microfacet
/// passes light straight through, so the lobe is a delta), and a transmitting layer is
/// treated as perfect refraction whatever its κ.
const INDEX_MATCHED: f32 = 1e-3;

/// One direction sampled from a single layer.
#[derive(Clone, Copy, Debug)]
pub struct LayerSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf: the layer colour for the Lambertian and delta lobes; for a GGX
    /// lobe the colour × G2 / G1 (≤ 1, less where single scattering loses light), reflection
    /// also × its energy compensation at `wo` (`ggx_energy`), so its mean is the colour.
    pub weight: Vec3,
    /// Solid-angle pdf of the layer's sampler; 1 (a discrete choice) for a delta lobe.
    pub pdf: f32,
    pub delta: bool,
}

/// The shape of a layer's lobe, for `wo` on the +z side.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Lobe {
    Diffuse,
    Translucent,
    Glossy {
        alpha: f32,
    },
    GlossyTransmission {
        alpha: f32,
        eta: f32,
    },
    /// A Fresnel layer over rough refraction, as one lobe (`rough_dielectric`).
    Dielectric {
        alpha: f32,
        eta: f32,
    },
    Mirror,
    Refraction {
        eta: f32,
    },
}

impl Lobe {
    fn is_delta(self) -> bool {
        matches!(self, Lobe::Mirror | Lobe::Refraction { .. })
    }

    /// BSDF per unit colour and pdf; both directions on the lobe's side convention.
    fn eval_pdf(self, wo: Vec3, wi: Vec3) -> (f32, f32) {
        match self {
            Lobe::Diffuse => lambert::eval_pdf(wi.z),
            Lobe::Translucent => lambert::eval_pdf(-wi.z),
            Lobe::Glossy { alpha } => ggx::reflection_eval_pdf(wo, wi, alpha),
            Lobe::GlossyTransmission { alpha, eta } => glossy_transmission::eval_pdf(wo, wi, alpha, eta),
            Lobe::Dielectric { alpha, eta } => rough_dielectric::eval_pdf(wo, wi, alpha, eta),
            Lobe::Mirror | Lobe::Refraction { .. } => (0.0, 0.0),
        }
    }

    /// A direction for `u`; `u_choice` (uniform in [0, 1)) picks between reflection and
    /// refraction for the dielectric lobe.
    fn sample(self, wo: Vec3, u: Vec2, u_choice: f32) -> Option<Vec3> {
        match self {
            Lobe::Diffuse => lambert::sample(u),
            Lobe::Translucent => lambert::sample(u).map(|w| Vec3::new(w.x, w.y, -w.z)),
            Lobe::Glossy { alpha } => ggx::sample_reflection(wo, u, alpha),
            Lobe::GlossyTransmission { alpha, eta } => glossy_transmission::sample(wo, u, alpha, eta),
            Lobe::Dielectric { alpha, eta } => rough_dielectric::sample(wo, u, u_choice, alpha, eta),
            Lobe::Mirror => Some(specular::mirror(wo)),
            // Total internal reflection keeps the energy in the mirror direction; with a
            // Fresnel-weighted reflect layer above, this layer rarely gets mass there.
            Lobe::Refraction { eta } => Some(specular::refract(wo, Vec3::Z, eta).unwrap_or_else(|| specular::mirror(wo))),
        }
    }
}

/// A layer at a fixed `wo` ([`Layer::at`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct LayerAtWo {
    lobe: Lobe,
    /// The layer's colour, for a GGX lobe with its energy compensation at `wo`; for the
    /// dielectric lobe, the colour of its refraction.
    albedo: Vec3,
    /// The colour of the dielectric lobe's reflection (the reflecting layer's); `albedo`
    /// for every other lobe.
    reflect_albedo: Vec3,
    side: f32,
    /// `wo` on the lobe's side convention.
    wo: Vec3,
}

/// A reflecting lobe of a layer at a fixed `wo`, as gathering's arrays evaluate it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum ReflectLobe {
    /// f = colour / π on `wo`'s side.
    Lambertian,
    /// GGX of this width (`ggx`).
    Glossy { alpha: f32 },
}

impl LayerAtWo {
    /// The lobe if it reflects (Lambertian or glossy), with its colour and the side of `wo`
    /// (±1, the sign of its z).
    pub(super) fn reflect_lobe(&self) -> Option<(ReflectLobe, Vec3, f32)> {
        let lobe = match self.lobe {
            Lobe::Diffuse => ReflectLobe::Lambertian,
            Lobe::Glossy { alpha } => ReflectLobe::Glossy { alpha },
            _ => return None,
        };
        Some((lobe, self.albedo, self.side))
    }

    /// [`Layer::eval_pdf`] at this `wo`.
    #[inline]
    pub(super) fn eval_pdf(&self, wi: Vec3) -> (Vec3, f32) {
        const NONE: (Vec3, f32) = (Vec3::ZERO, 0.0);
        if !wi.is_finite() || wi.z == 0.0 {
            return NONE;
        }
        let local = orient(wi, self.side);
        let (f, pdf) = self.lobe.eval_pdf(self.wo, local);
        let f = if local.z > 0.0 { self.reflect_albedo } else { self.albedo } * f;
        if f.is_finite() && pdf.is_finite() {
            (f, pdf)
        } else {
            NONE
        }
    }
}

/// The side `wo` is on (±1), or `None` for directions no lobe can handle.
#[inline]
fn side(wo: Vec3) -> Option<f32> {
    (wo.is_finite() && wo.z != 0.0).then(|| wo.z.signum())
}

/// Mirrors `v` through the tangent plane when `side` is −1 (an involution).
#[inline]
fn orient(v: Vec3, side: f32) -> Vec3 {
    Vec3::new(v.x, v.y, v.z * side)
}

#[inline]
fn unit_interval(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

impl Layer {
    /// κ clamped to [0, 1] (NaN counts as 0): the value every lobe decision uses.
    pub fn clamped_kappa(&self) -> f32 {
        unit_interval(self.kappa)
    }

    /// The colour with negative and non-finite channels replaced by 0.
    pub fn albedo(&self) -> Vec3 {
        let clean = |c: f32| if c.is_finite() && c > 0.0 { c } else { 0.0 };
        Vec3::new(clean(self.color.x), clean(self.color.y), clean(self.color.z))
    }

    /// κ above `threshold` (the scene's, `Material::specular_threshold`): the paper's
    /// "specular" part of path space for that threshold.
    pub fn is_specular_at(&self, threshold: f32) -> bool {
        self.clamped_kappa() > threshold
    }

    /// A perfect mirror or perfect refraction, which `eval`/`pdf` cannot see.
    pub fn is_delta(&self) -> bool {
        self.lobe(false).is_some_and(Lobe::is_delta)
    }

    /// The index of refraction if it is usable (finite, > 0), clamped to a sane range.
    fn usable_ior(&self) -> Option<f32> {
        (self.ior > 0.0 && self.ior.is_finite()).then(|| self.ior.clamp(1.0 / MAX_IOR, MAX_IOR))
    }

    /// `None` marks an inert layer: one whose lobe needs an unusable index of refraction.
    fn lobe(&self, back: bool) -> Option<Lobe> {
        let kappa = self.clamped_kappa();
        let alpha = ggx::alpha(kappa);
        match self.kind {
            LayerKind::Reflect if kappa <= 0.0 => Some(Lobe::Diffuse),
            LayerKind::Reflect if kappa >= 1.0 => Some(Lobe::Mirror),
            LayerKind::Reflect => Some(Lobe::Glossy { alpha }),
            LayerKind::Transmit if kappa <= 0.0 => Some(Lobe::Translucent),
            LayerKind::Transmit => {
                let ior = self.usable_ior()?;
                let eta = if back { 1.0 / ior } else { ior };
                if kappa >= 1.0 || (ior - 1.0).abs() < INDEX_MATCHED {
                    Some(Lobe::Refraction { eta })
                } else {
                    Some(Lobe::GlossyTransmission { alpha, eta })
                }
            }
        }
    }

    /// Fraction of the mass left by the layers above that this layer takes at `wo`:
    /// `weight` (clamped to [0, 1]) × Fresnel if `fresnel`. Inert layers take none and
    /// leave it to the layers below.
    pub fn selection_fraction(&self, wo: Vec3) -> f32 {
        let weight = unit_interval(self.weight);
        if weight == 0.0 || self.lobe(false).is_none() {
            return 0.0;
        }
        if !self.fresnel {
            return weight;
        }
        match self.usable_ior() {
            Some(ior) => weight * fresnel_dielectric(wo.z.abs(), relative_eta(ior, wo.z)),
            None => 0.0,
        }
    }

    /// This layer's BSDF alone (1/sr, not multiplied by cos, not by the layer's probability).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.eval_pdf(wo, wi).0
    }

    /// Solid-angle pdf of [`Layer::sample`]; 0 for delta lobes.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf(wo, wi).1
    }

    /// [`Layer::eval`] and [`Layer::pdf`] at once (they share the half vector).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        self.alone().eval_pdf(wo, wi)
    }

    /// The layer alone in its stack.
    fn alone(&self) -> Stacked<'_> {
        Stacked { layer: self, above: None }
    }

    /// Whether this layer and `below`, the next in its stack, are a rough dielectric's
    /// surface: Fresnel-weighted glossy reflection right over rough refraction (see
    /// [`Stacked`]).
    pub(super) fn is_dielectric_over(&self, below: &Layer) -> bool {
        self.kind == LayerKind::Reflect
            && self.fresnel
            && !below.fresnel
            && matches!(self.lobe(false), Some(Lobe::Glossy { .. }))
            && matches!(below.lobe(false), Some(Lobe::GlossyTransmission { .. }))
    }

    /// What light bouncing between this layer's microfacets keeps per bounce, seen from
    /// `side`: the colour, or for a Fresnel-weighted layer the Fresnel average of its index.
    fn microfacet_reflectance(&self, side: f32) -> Vec3 {
        if !self.fresnel {
            return self.albedo();
        }
        Vec3::splat(self.usable_ior().map_or(0.0, |ior| fresnel_average(relative_eta(ior, side))))
    }

    /// A direction from this layer's lobe; `None` when the sample is lost (below the
    /// horizon, total internal reflection of a rough refraction) or the input degenerate.
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<LayerSample> {
        self.alone().sample(wo, u, 0.5)
    }
}

/// A layer in its component's stack, with the layer above it. A Fresnel-weighted glossy
/// layer right over rough refraction (Glass BSDF, Principled transmission) is the surface of
/// a rough dielectric, and for the refracting layer's weight the two are one
/// `rough_dielectric` lobe, which reflects by the microfacets' Fresnel: the material moves
/// that share of the reflecting layer's probability to the refracting layer
/// (`Material::stacked_layers`), and the refracting layer, seeing the reflecting one above
/// it, takes the dielectric lobe, with the reflecting layer's colour for its reflection.
#[derive(Clone, Copy, Debug)]
pub(super) struct Stacked<'a> {
    pub layer: &'a Layer,
    pub above: Option<&'a Layer>,
}

impl Stacked<'_> {
    /// [`Layer::eval_pdf`] in the stack.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        self.at(wo).map_or((Vec3::ZERO, 0.0), |at| at.eval_pdf(wi))
    }

    /// The layer for one `wo`, to evaluate for many `wi`: its lobe on `wo`'s side and its
    /// colour, decided once. None where it has no response (degenerate `wo`, inert layer).
    pub fn at(&self, wo: Vec3) -> Option<LayerAtWo> {
        let layer = self.layer;
        let s = side(wo)?;
        let mut lobe = layer.lobe(s < 0.0)?;
        let wo = orient(wo, s);
        let mut reflect_albedo = None;
        let albedo = match lobe {
            Lobe::Glossy { alpha } => layer.albedo() * ggx_energy::compensation(layer.microfacet_reflectance(s), wo.z, alpha),
            Lobe::GlossyTransmission { alpha, eta } => match self.above.filter(|above| above.is_dielectric_over(layer)) {
                Some(above) => {
                    lobe = Lobe::Dielectric { alpha, eta };
                    let compensation = ggx_energy::dielectric_compensation(wo.z, alpha, eta);
                    reflect_albedo = Some(above.albedo() * compensation);
                    layer.albedo() * compensation
                }
                None => layer.albedo() * ggx_energy::transmission_compensation(wo.z, alpha, eta),
            },
            _ => layer.albedo(),
        };
        Some(LayerAtWo { lobe, albedo, reflect_albedo: reflect_albedo.unwrap_or(albedo), side: s, wo })
    }

    /// [`Layer::sample`] in the stack; `u_choice` is the dielectric lobe's choice between
    /// reflection and refraction.
    pub fn sample(&self, wo: Vec3, u: Vec2, u_choice: f32) -> Option<LayerSample> {
        let at = self.at(wo)?;
        let local_wi = at.lobe.sample(at.wo, u, u_choice)?;
        if !local_wi.is_finite() {
            return None;
        }
        let wi = orient(local_wi, at.side);
        if at.lobe.is_delta() {
            return Some(LayerSample { wi, weight: at.albedo, pdf: 1.0, delta: true });
        }
        // Re-derived from (wo, wi) rather than from the sampled half vector, so it is
        // bit-for-bit what `pdf` returns for this direction, and the weight is f·|cos|/pdf.
        let (f, pdf) = at.eval_pdf(wi);
        let weight = f * local_wi.z.abs() / pdf;
        (pdf > 0.0 && pdf.is_finite() && weight.is_finite()).then_some(LayerSample { wi, weight, pdf, delta: false })
    }
}
