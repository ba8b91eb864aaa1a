//! The paper's renderer's settings: their defaults (the paper's where it gives one) and limits.
/// Most light paths per pass, photons per pass and culling probes accepted (absurd already).
pub const MAX_VPL_PATHS: u32 = 1 << 20;
pub const MAX_PHOTONS: u32 = 1 << 28;
/// Most caustic photons per pixel accepted (absurd already; a pass shoots at most MAX_PHOTONS).
pub const MAX_PHOTONS_PER_PIXEL: f32 = 65_536.0;
pub const MAX_CULLING_PROBES: u32 = 1 << 16;
/// Most interleaved VPL sets accepted (absurd already: each costs a set of light paths a pass).
pub const MAX_VPL_SETS: u32 = 1 << 12;

/// The paper's renderer's settings. Their defaults are set in `Default` only, the paper's where
/// it gives one; `crate::settings` names the user-facing ones and reports them with their limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DialSettings {
    /// Light paths per pass that place VPLs (the paper's 16), in each VPL set.
    pub vpl_paths: u32,
    /// Interleaved VPL sets (`vpl_sets`, Dial's, not the paper's): each pass traces `vpl_paths`
    /// light paths per set and each pixel gathers from one set; 1 is the paper's one set for all
    /// pixels. 16: at 128², against one set, 4.6–7.9× faster to a given error on 4×4-pixel box
    /// means on the Cornell box and lights_room, 1.2–1.6× on cornell_spheres and closed_room,
    /// level per pixel, 6–20 % more time per pass; 64 was no faster (docs/benchmarks.md,
    /// "Interleaved VPL sets").
    pub vpl_sets: u32,
    /// Caustic photons per pass per pixel of the image (`photons_per_pass`); only scenes with
    /// specular layers shoot any, and 0 shoots none. The paper shoots a fixed 100 000 a pass at
    /// 0.26 to 1 megapixel. A pass's eye paths, and so the bins the photons land in, grow with
    /// the pixels; so, to keep the caustic's share of a pass's noise and time whatever the
    /// resolution, do the photons. 1.5 is the fastest to a given error of those measured on the
    /// glass and mirror sample scenes at 64², 128² and 256² (docs/benchmarks.md, "Projection maps
    /// and photons per pass"), and gives 98 304 at 256², about the paper's 100 000.
    pub photons_per_pixel: f32,
    /// Progressive photon mapping's α for the caustic bins (`caustic_radius_scale`): pass n
    /// (from 1) gathers photons in a bin of radius² r₀² · n^(α−1), r₀ the ray footprint of half
    /// a pixel, so the caustic's blur vanishes as passes grow (consistency) at a cost in noise:
    /// the bins shrink, and fewer photons land in each. 1 keeps r₀ (the paper's fixed bins).
    /// Knaus and Zwicker's schedule has the same exponent. 0.95 (at 64², against 1): level on
    /// the caustic scene to 256 passes and 1.4× less error at 1024; 12–21 % more on lamp_in_glass
    /// from 64 to 1024 passes, whose blur had not shown by then (docs/benchmarks.md, "Caustic
    /// bins that shrink").
    pub caustic_radius_alpha: f32,
    /// Geometry-term clamp of reflected VPLs: G ≤ 1/(clamp_distance · scene radius)². The paper
    /// names no value. With the compensation on, a wider clamp moves noise from VPL splotches
    /// to the compensation's per-pixel samples; 0.2 was 1.5–1.9× faster to a given error than
    /// 0.1 on lights_room, 2.5× on floor_contact with `dial`, level to 6 % slower on the glass
    /// and mirror scenes (docs/benchmarks.md, "Clamp distance 0.2, adopted").
    pub clamp_distance: f32,
    /// Kollig and Keller's compensation of the clamp (`compensation`): on, so that the default
    /// image converges to the unclamped one (Dial's default; the paper has it as an option). It
    /// costs 15-30 % of a pass's time on the sample scenes (docs/benchmarks.md).
    pub bias_compensation: bool,
    /// Stochastic VPL culling (`vpl::cull`) against `culling_probes` Halton-chosen eye
    /// vertices, keeping unseen VPLs with probability `min_acceptance`.
    pub culling: bool,
    pub culling_probes: u32,
    pub min_acceptance: f32,
    /// Aim caustic photons at the specular surfaces (`projection_map`).
    pub projection_maps: bool,
    /// Indirect caustics (EDS+D+L): photons also from the surface VPLs of light depth up to
    /// this; 0 turns them off (the paper's default). On to the default bounce limit (12), so that
    /// a room lit through glass or mirrors converges to its light (Dial's default); only scenes
    /// with specular layers shoot photons, and projection maps keep them to VPLs that see those.
    pub indirect_caustic_depth: u32,
    /// Direct light at eye vertices by next-event estimation per pixel (`next_event`) instead of
    /// from the pass's primary VPLs (the paper's, with a BSDF sample by MIS: `direct_mis`). On
    /// (Dial's default): faster to a given error on eight of the nine sample scenes measured,
    /// slower on closed_room (docs/benchmarks.md, "Direct light per pixel, and `auto`").
    pub next_event_direct: bool,
    /// Russian roulette on gathering's visibility rays of connections worth less than this share
    /// of a vertex's unoccluded light, except those to point, spot, sun and world light; 0 casts
    /// every ray. Dial's, not the paper's: it trades a little noise for much time (docs/benchmarks.md).
    pub shadow_roulette: f32,
}

impl Default for DialSettings {
    fn default() -> Self {
        DialSettings {
            vpl_paths: 16,
            vpl_sets: 16,
            photons_per_pixel: 1.5,
            caustic_radius_alpha: 0.95,
            clamp_distance: 0.2,
            bias_compensation: true,
            culling: true,
            culling_probes: 256,
            min_acceptance: 1.0 / 16.0,
            projection_maps: true,
            shadow_roulette: 0.2,
            indirect_caustic_depth: 12,
            next_event_direct: true,
        }
    }
}

impl DialSettings {
    /// Caustic photons shot per pass for an image of `pixels` pixels: `photons_per_pixel` of
    /// them per pixel, rounded, at most MAX_PHOTONS; at least one unless the setting is 0.
    pub fn photons_per_pass(&self, pixels: u64) -> u32 {
        if self.photons_per_pixel <= 0.0 {
            return 0;
        }
        (self.photons_per_pixel as f64 * pixels as f64).round().clamp(1.0, MAX_PHOTONS as f64) as u32
    }

    /// The caustic bins' radius in pass `pass` (from 0) over the first pass's: n^((α−1)/2) for
    /// n = pass + 1.
    pub fn caustic_radius_scale(&self, pass: u64) -> f32 {
        ((pass + 1) as f64).powf((self.caustic_radius_alpha as f64 - 1.0) / 2.0) as f32
    }

    pub fn validate(&self) -> crate::error::Result<()> {
        let bad = |m: String| Err(crate::error::DialError::InvalidSettings(m));
        if self.vpl_paths > MAX_VPL_PATHS || self.culling_probes > MAX_CULLING_PROBES {
            return bad(format!("VPL paths {} or culling probes {} is absurdly large", self.vpl_paths, self.culling_probes));
        }
        if !(1..=MAX_VPL_SETS).contains(&self.vpl_sets) {
            return bad(format!("VPL sets {} must be in [1, {MAX_VPL_SETS}]", self.vpl_sets));
        }
        if self.vpl_paths as u64 * self.vpl_sets as u64 > MAX_VPL_PATHS as u64 {
            let total = self.vpl_paths as u64 * self.vpl_sets as u64;
            return bad(format!("VPL paths × VPL sets ({total}) is absurdly large: at most {MAX_VPL_PATHS} light paths a pass"));
        }
        if !(self.photons_per_pixel >= 0.0 && self.photons_per_pixel <= MAX_PHOTONS_PER_PIXEL) {
            return bad(format!("photons per pixel {} must be in [0, {MAX_PHOTONS_PER_PIXEL}]", self.photons_per_pixel));
        }
        if !(self.caustic_radius_alpha > 0.0 && self.caustic_radius_alpha <= 1.0) {
            return bad(format!("caustic radius α {} must be in (0, 1]", self.caustic_radius_alpha));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn photons_per_pass_scale_with_the_pixels_round_and_stay_within_their_limits() {
        let at =
            |per_pixel: f32, pixels: u64| DialSettings { photons_per_pixel: per_pixel, ..DialSettings::default() }.photons_per_pass(pixels);
        assert_eq!(at(1.5, 256 * 256), 98_304);
        assert_eq!(at(1.5, 64 * 64), 6_144);
        assert_eq!(at(0.0, 1 << 20), 0, "0 turns the caustics off");
        assert_eq!(at(0.05, 1), 1, "a positive density shoots at least one photon");
        assert_eq!(at(0.3, 5), 2, "rounded: 1.5 → 2");
        assert_eq!(at(MAX_PHOTONS_PER_PIXEL, 1 << 30), MAX_PHOTONS, "at most MAX_PHOTONS a pass");
    }

    #[test]
    fn vpl_sets_are_at_least_one_and_their_light_paths_stay_within_the_limit() {
        let with = |vpl_paths, vpl_sets| DialSettings { vpl_paths, vpl_sets, ..DialSettings::default() }.validate();
        assert!(with(16, 16).is_ok());
        assert!(with(0, 16).is_ok(), "no light path in any set: direct light only");
        assert!(with(16, 0).is_err(), "no set for the pixels to gather from");
        assert!(with(1, MAX_VPL_SETS + 1).is_err());
        assert!(with(MAX_VPL_PATHS, 1).is_ok());
        let err = with(MAX_VPL_PATHS, 2).unwrap_err().to_string();
        assert!(err.contains("VPL paths × VPL sets"), "{err}");
    }

    #[test]
    fn the_caustic_radius_shrinks_as_pass_to_the_half_of_alpha_minus_one() {
        let scale =
            |alpha: f32, pass: u64| DialSettings { caustic_radius_alpha: alpha, ..DialSettings::default() }.caustic_radius_scale(pass);
        assert_eq!(scale(0.5, 0), 1.0, "the first pass gathers with the footprint's radius");
        assert!((scale(0.5, 15) - 0.5).abs() < 1e-6, "pass 16 at α = 0.5: r² = 16^-0.5 = 1/4");
        assert!((scale(2.0 / 3.0, 7) - 8f32.powf(-1.0 / 6.0)).abs() < 1e-6);
        assert_eq!(scale(1.0, 1 << 40), 1.0, "α = 1 keeps the radius");
        assert!(scale(0.01, u64::MAX) > 0.0, "positive after any number of passes");
        for bad in [0.0, -0.5, 1.5, f32::NAN] {
            assert!(DialSettings { caustic_radius_alpha: bad, ..DialSettings::default() }.validate().is_err(), "α {bad}");
        }
    }
}
