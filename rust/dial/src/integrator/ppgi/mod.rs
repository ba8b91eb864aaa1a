//! The paper's renderer: "Progressive Point-Light-Based Global Illumination" (Dammertz, Keller,
//! Lensch), the integrator users know as "dial". One pass, in the order of its Figure 3:
//! 1. eye paths (Section 3.1, `eye_paths`): one per pixel, through specular layers to the first
//!    diffuse vertex; ES*L is added on the way (`Technique::Direct`);
//! 2. VPLs (Section 5.1, `vpl`): light paths (`particle_walk`), then stochastic culling against
//!    Halton-chosen eye vertices; with interleaved VPL sets (`vpl_sets`, Dial's, not the
//!    paper's), several independent sets, each pixel gathering from one;
//! 3. gathering (`gathering`) at every stored eye vertex from every VPL, one visibility ray each
//!    (EDL, EDD(S|D)*L: `Technique::Vpl`; at the end of specular eye paths, the specular
//!    gathering of Section 5.2: `Technique::SpecularGathering`), with Kollig and Keller's
//!    compensation of the clamped geometry term (`compensation`, on by default) and, where the
//!    scene has emitters of some area or solid angle, one BSDF sample of direct light per
//!    vertex combined with the primary VPLs by MIS (`direct_mis`, Dial's, not the paper's);
//! 4. caustic histograms (Section 5.3, `caustic_histogram`, its bins in `caustic_bins` and its
//!    photons aimed by `projection_map`): photons from the primary VPLs (and, for indirect
//!    caustics, on by default, from the surface VPLs) into bins at the eye
//!    vertices (EDS(S|D)*L: `Technique::Caustic`, or SpecularGathering behind specular eye
//!    paths). Skipped when the scene has no specular layer.
//!
//! `pass` composes them; `settings` holds their settings, defaults and limits.
pub mod caustic_bins;
pub mod caustic_histogram;
mod compensation;
pub mod direct_mis;
pub mod eye_paths;
pub mod gathering;
pub mod next_event;
pub mod particle_walk;
mod pass;
pub mod projection_map;
pub mod settings;
pub mod vpl;
pub mod vpl_sets;

pub use pass::{culling_probes, render_pass};
pub use settings::DialSettings;

/// The paper's techniques, each a disjoint part of path space; their sum is the image. A pass
/// image's parts are these, in `ALL`'s order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// ES*L: emitters seen directly or through specular bounces only.
    Direct = 0,
    /// EDL, EDD(S|D)*L at directly visible vertices: the VPLs.
    Vpl = 1,
    /// ES+D(S|D)*L: VPLs and caustics gathered at the end of specular eye paths.
    SpecularGathering = 2,
    /// EDS(S|D)*L at directly visible vertices: the caustic histogram.
    Caustic = 3,
}

impl Technique {
    pub const ALL: [Technique; 4] = [Technique::Direct, Technique::Vpl, Technique::SpecularGathering, Technique::Caustic];

    pub fn name(self) -> &'static str {
        match self {
            Technique::Direct => "direct",
            Technique::Vpl => "vpl",
            Technique::SpecularGathering => "specular",
            Technique::Caustic => "caustic",
        }
    }

    /// This technique's index among a pass image's parts.
    pub fn part(self) -> usize {
        self as usize
    }
}

/// What the paper's techniques did in a pass: which ran, their time, their VPLs and photons.
#[derive(Clone, Copy, Debug, Default)]
pub struct TechniqueStats {
    /// Seconds spent on eye paths, VPLs (generation, culling, gathering), caustics, bias compensation.
    pub eye_seconds: f64,
    pub vpl_seconds: f64,
    /// The part of `vpl_seconds` spent gathering (every eye vertex against every VPL).
    pub gather_seconds: f64,
    pub caustic_seconds: f64,
    pub compensation_seconds: f64,
    pub vpls_stored: u64,
    pub vpls_kept: u64,
    pub photons_emitted: u64,
    pub photons_traced: u64,
    /// Photon deposits that landed in a caustic bin (a photon may land in several).
    pub photons_stored: u64,
    pub caustics_ran: bool,
    pub spectral_ran: bool,
    pub compensation_ran: bool,
}

impl TechniqueStats {
    /// Sums `pass` into these totals.
    pub fn accumulate(&mut self, pass: &TechniqueStats) {
        self.eye_seconds += pass.eye_seconds;
        self.vpl_seconds += pass.vpl_seconds;
        self.gather_seconds += pass.gather_seconds;
        self.caustic_seconds += pass.caustic_seconds;
        self.compensation_seconds += pass.compensation_seconds;
        self.vpls_stored += pass.vpls_stored;
        self.vpls_kept += pass.vpls_kept;
        self.photons_emitted += pass.photons_emitted;
        self.photons_traced += pass.photons_traced;
        self.photons_stored += pass.photons_stored;
        self.caustics_ran |= pass.caustics_ran;
        self.spectral_ran |= pass.spectral_ran;
        self.compensation_ran |= pass.compensation_ran;
    }
}
