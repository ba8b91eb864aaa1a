//! Cut-outs (alpha): the share of a surface that light crosses unchanged, as Principled's Alpha
//! and a white Transparent BSDF mixed into a material make it (leaves, fences, decals).
//!
//! Rays do not stop at the transparent share. Every ray query (camera and path rays, shadow
//! rays, VPL and photon paths, gathering's packets) takes a triangle of a cut-out material as
//! a hit only with probability opacity = 1 − transparency at the point it crosses, and walks
//! on through it otherwise (`crate::accel::HitFilter`). A shadow ray's expected visibility is
//! then the product of the transparencies it crosses (Cycles' transparent shadows), and light
//! reaches a floor through a fence by next-event estimation and VPLs, not as a caustic. A ray
//! that stops shades the opaque part alone ([`opaque_part`]: weights and emission divided by
//! the opacity), so the surface's expected response is Blender's mix of the two.
//!
//! The choice is made by a hash of the ray and the triangle ([`crossing_u`]), not a sampler
//! stream: the same ray cast twice (a VPL's visibility in two places) gets the same answer,
//! every image is the same for a seed, and different rays choose independently. Opacity a ray
//! meets is read at mip level 0 (rays carry no footprint in the traversal), which keeps a
//! cut-out's edge as sharp as its image.
use super::Material;
use crate::ray::Ray;

/// How much of a material's surface stops rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Opacity {
    /// Every ray stops.
    Opaque,
    /// The share of rays that stop, the same over the surface, in [0, 1).
    Constant(f32),
    /// Read from the material's texture program where the ray crosses.
    Textured,
}

impl Opacity {
    pub fn of(material: &Material) -> Opacity {
        if material.textures.as_ref().is_some_and(|t| t.transparency().is_some()) {
            Opacity::Textured
        } else if material.transparency > 0.0 {
            Opacity::Constant(1.0 - material.transparency.min(1.0))
        } else {
            Opacity::Opaque
        }
    }
}

/// Least opacity the opaque part is divided by: a ray stops on a surface of opacity α with
/// probability α, so below this it (almost) never does, and the weights stay finite.
const LEAST_OPACITY: f32 = 1e-6;

/// `material` as a ray that stopped on it shades it: its components' weights and its
/// emission divided by the opacity (the probability of stopping), transparency 0. Weights
/// are held to a sum of 1 where textured weights and transparency overlap.
pub fn opaque_part(material: &Material) -> Material {
    let opacity = (1.0 - material.transparency.clamp(0.0, 1.0)).max(LEAST_OPACITY);
    let total: f32 = material.components.iter().map(|c| c.weight).sum();
    let scale = 1.0 / opacity.max(total);
    let mut out = material.clone();
    for c in &mut out.components {
        c.weight *= scale;
    }
    out.emission = material.emission / opacity;
    out.transparency = 0.0;
    out
}

/// A uniform number in [0, 1) for `ray` crossing triangle `prim`: a hash of the ray's origin,
/// direction and the triangle, so a ray decides the same way at the same crossing each time.
#[inline]
pub fn crossing_u(ray: &Ray, prim: u32) -> f32 {
    let bits = |v: glam::Vec3| (v.x.to_bits() as u64) | (v.y.to_bits() as u64) << 32;
    let z = (ray.origin.z.to_bits() as u64) | (ray.dir.z.to_bits() as u64) << 32;
    let h = crate::math::mix64(bits(ray.origin) ^ crate::math::mix64(bits(ray.dir) ^ crate::math::mix64(z ^ prim as u64)));
    (h >> 40) as f32 * (1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Component, Layer, LayerKind};
    use glam::Vec3;

    #[test]
    fn the_opaque_part_times_the_opacity_is_the_material() {
        let mut m = Material::diffuse("leaf", Vec3::splat(0.5));
        m.components = vec![
            Component { weight: 0.3, layers: m.components[0].layers.clone() },
            Component { weight: 0.1, layers: vec![Layer { kind: LayerKind::Reflect, kappa: 0.5, ..m.components[0].layers[0] }] },
        ];
        m.emission = Vec3::new(0.2, 0.4, 0.0);
        m.transparency = 0.6;
        let opaque = opaque_part(&m);
        assert_eq!(opaque.transparency, 0.0);
        for (a, b) in opaque.components.iter().zip(&m.components) {
            assert!((a.weight * 0.4 - b.weight).abs() < 1e-6, "{} × 0.4 vs {}", a.weight, b.weight);
        }
        assert!((opaque.emission * 0.4 - m.emission).abs().max_element() < 1e-6);
        assert!(matches!(Opacity::of(&m), Opacity::Constant(a) if (a - 0.4).abs() < 1e-6));
        assert_eq!(Opacity::of(&opaque), Opacity::Opaque);
    }

    #[test]
    fn overlapping_weights_are_held_to_one() {
        // Textured weights and transparency are clamped one by one, so they may add past 1.
        let mut m = Material::diffuse("leaf", Vec3::ONE);
        m.transparency = 0.5;
        assert!((opaque_part(&m).components[0].weight - 1.0).abs() < 1e-6);
        m.transparency = 1.0;
        assert!(opaque_part(&m).components[0].weight.is_finite());
    }

    #[test]
    fn crossing_numbers_are_uniform_and_differ_between_rays() {
        // 20 000 rays through one triangle: a χ² test of 20 bins (19 degrees of freedom; the
        // 0.999 quantile is 43.8), and the same ray always gets the same number.
        let mut bins = [0u32; 20];
        let n = 20_000;
        for k in 0..n {
            let origin = Vec3::new(k as f32 * 1e-3, 0.25, -1.0);
            let ray = Ray::new(origin, Vec3::new(0.0, 0.01 * (k % 7) as f32, 1.0));
            let u = crossing_u(&ray, 7);
            assert!((0.0..1.0).contains(&u));
            assert_eq!(u, crossing_u(&ray, 7));
            bins[(u * 20.0) as usize] += 1;
        }
        let expected = n as f32 / 20.0;
        let chi2: f32 = bins.iter().map(|&b| (b as f32 - expected).powi(2) / expected).sum();
        assert!(chi2 < 43.8, "χ² = {chi2}: {bins:?}");
    }
}
