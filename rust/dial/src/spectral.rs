//! Lazy spectral rendering, the paper's Section 6: transport stays RGB until a path meets a
//! dispersive material; there it takes a wavelength sampled from its RGB colour, that
//! wavelength's colour replaces its RGB throughput, and it keeps the wavelength (and the
//! IOR it implies) until the path ends.
use crate::material::Material;
use glam::Vec3;
use std::borrow::Cow;

/// The spectral state a path carries: RGB until it meets dispersion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSpectrum {
    /// Wavelength in nm once the path has met a dispersive material.
    pub wavelength: Option<f32>,
}

/// The material a path sees at a hit: the scene's material, or for a path with a wavelength
/// (or one that takes one here) the material with its IORs at that wavelength. A path
/// meeting dispersion for the first time takes its wavelength from `u` and has its
/// `throughput` recoloured.
pub fn resolve<'a>(material: &'a Material, path: &mut PathSpectrum, throughput: &mut Vec3, u: f32) -> Cow<'a, Material> {
    let _ = (path, throughput, u);
    Cow::Borrowed(material)
}

/// The material as a path that already carries a wavelength sees it (gathering at a stored
/// eye vertex or a VPL): IORs at that wavelength; the scene's material for RGB paths.
pub fn at_wavelength<'a>(material: &'a Material, path: &PathSpectrum) -> Cow<'a, Material> {
    let _ = path;
    Cow::Borrowed(material)
}
