//! The paper's renderer's settings: their defaults (the paper's where it gives one) and limits.
/// Most light paths per pass, photons per pass and culling probes accepted (absurd already).
pub const MAX_VPL_PATHS: u32 = 1 << 20;
pub const MAX_PHOTONS: u32 = 1 << 28;
pub const MAX_CULLING_PROBES: u32 = 1 << 16;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DialSettings {
    pub vpl_paths: u32,
    pub photons: u32,
    /// Geometry-term clamp: G ≤ 1/(clamp_distance · scene radius)².
    pub clamp_distance: f32,
    pub bias_compensation: bool,
    pub culling: bool,
    pub culling_probes: u32,
    pub min_acceptance: f32,
    pub projection_maps: bool,
    /// Indirect caustics (EDS+D+L): photons also from the surface VPLs of light depth up to
    /// this; 0 turns them off (the paper's default: they add much variance for little light).
    pub indirect_caustic_depth: u32,
    /// Russian roulette on gathering's visibility rays below this share of a vertex's
    /// unoccluded light (see `shadow_roulette`); 0 casts every ray.
    pub shadow_roulette: f32,
}

impl Default for DialSettings {
    fn default() -> Self {
        DialSettings {
            vpl_paths: 16,
            photons: 100_000,
            clamp_distance: 0.1,
            bias_compensation: false,
            culling: true,
            culling_probes: 256,
            min_acceptance: 1.0 / 16.0,
            projection_maps: true,
            shadow_roulette: 0.2,
            indirect_caustic_depth: 0,
        }
    }
}

impl DialSettings {
    pub fn validate(&self) -> crate::error::Result<()> {
        let bad = |m: String| Err(crate::error::DialError::InvalidSettings(m));
        if self.vpl_paths > MAX_VPL_PATHS || self.photons > MAX_PHOTONS || self.culling_probes > MAX_CULLING_PROBES {
            return bad(format!(
                "VPL paths {}, photons {} or culling probes {} is absurdly large",
                self.vpl_paths, self.photons, self.culling_probes
            ));
        }
        if !(self.clamp_distance.is_finite() && self.clamp_distance >= 0.0) {
            return bad(format!("clamp distance {} must be ≥ 0", self.clamp_distance));
        }
        if !(self.shadow_roulette >= 0.0 && self.shadow_roulette < 1.0) {
            return bad(format!("shadow roulette share {} must be in [0, 1)", self.shadow_roulette));
        }
        if !(self.min_acceptance > 0.0 && self.min_acceptance <= 1.0) {
            return bad(format!("culling acceptance floor {} must be in (0, 1]", self.min_acceptance));
        }
        Ok(())
    }
}
