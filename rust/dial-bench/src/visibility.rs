//! How close Dial's VPL gathering comes to the BVH's own speed: the benchmark behind the
//! target "visibility-ray throughput during VPL evaluation ≥ 70 % of obvhs' occlusion rate".
//!
//! One pass of the scene is set up as `dial` does it (eye paths, VPL paths, culling), then
//! the same work is timed three ways on the same threads:
//! - gathering: every eye vertex against every VPL, BSDFs, geometry term and visibility, as
//!   a render pass does it; its rate is visibility rays per second of gathering;
//! - gathering's connections alone (`connect_run`: BSDFs, geometry terms, no rays), so that
//!   gathering's time splits into working out what each VPL brings and its visibility stage
//!   (making the rays, casting them, adding up what gets through): the difference;
//! - Dial's occlusion query (`Accel::occluded`, watertight test) alone on the visibility
//!   segments of that pass, ray by ray, and as gathering casts them: in packets
//!   (`Accel::occluded_packet`, one VPL's rays from a run of eye vertices);
//! - obvhs alone (`RawObvhs`: its traversal and its own triangle test) on the same segments.
//!
//! The segments are exactly the visibility rays gathering casts with the shadow roulette off:
//! one per connection of an eye vertex to a VPL (primary or surface) with a nonzero value,
//! pushed off both surfaces.
//! Each timing is the best of `repeats`, the five taking turns.
use crate::raw_obvhs::RawObvhs;
use dial::accel::PacketScratch;
use dial::integrator::ppgi::gathering::{connect_run, gather_all, Packet, GATHER_RUN};
use dial::integrator::ppgi::{culling_probes, eye_paths, vpl, DialSettings};
use dial::integrator::PassContext;
use dial::ray::Ray;
use dial::Scene;
use rayon::prelude::*;
use std::time::Instant;

#[derive(Clone, Copy, Debug, Default)]
pub struct VisibilityBenchmark {
    pub eye_vertices: usize,
    pub vpls: usize,
    /// Visibility rays one gathering cast.
    pub gather_rays: u64,
    pub gather_seconds: f64,
    /// Gathering's connections without their visibility rays.
    pub connect_seconds: f64,
    /// Segments timed with the bare queries (see the module doc).
    pub segments: usize,
    pub dial_occlusion_seconds: f64,
    pub packet_occlusion_seconds: f64,
    pub obvhs_occlusion_seconds: f64,
    /// Share of the segments found occluded (both queries must agree on nearly all).
    pub occluded_share: f64,
    pub disagreements: usize,
}

impl VisibilityBenchmark {
    pub fn gather_rays_per_second(&self) -> f64 {
        self.gather_rays as f64 / self.gather_seconds.max(1e-12)
    }
    /// Rays per second of gathering's visibility stage (gathering less its connections).
    pub fn visibility_stage_rays_per_second(&self) -> f64 {
        self.gather_rays as f64 / (self.gather_seconds - self.connect_seconds).max(1e-12)
    }
    pub fn dial_occlusion_rays_per_second(&self) -> f64 {
        self.segments as f64 / self.dial_occlusion_seconds.max(1e-12)
    }
    pub fn packet_occlusion_rays_per_second(&self) -> f64 {
        self.segments as f64 / self.packet_occlusion_seconds.max(1e-12)
    }
    pub fn obvhs_occlusion_rays_per_second(&self) -> f64 {
        self.segments as f64 / self.obvhs_occlusion_seconds.max(1e-12)
    }
}

/// [`run`] on a pool of `threads` threads (0: all cores), like a render session.
pub fn run_on_threads(
    scene: &Scene,
    ctx: &PassContext,
    dial: &DialSettings,
    repeats: u32,
    threads: usize,
) -> dial::error::Result<Option<VisibilityBenchmark>> {
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| dial::DialError::Internal(format!("thread pool: {e}")))?;
    Ok(pool.install(|| run(scene, ctx, dial, repeats)))
}

/// Runs the benchmark on the calling thread's rayon pool; `None` for an empty scene.
pub fn run(scene: &Scene, ctx: &PassContext, dial: &DialSettings, repeats: u32) -> Option<VisibilityBenchmark> {
    let raw = RawObvhs::new(&scene.accel)?;
    let (eye, vpls) = setup(scene, ctx, dial);
    let g_bound = vpl::geometry_bound(scene, dial.clamp_distance);
    let mut out =
        VisibilityBenchmark { eye_vertices: eye.vertices.len(), vpls: vpls.surface.len() + vpls.primaries.len(), ..Default::default() };

    let packets = packets(scene, ctx, dial, &eye.vertices, &vpls);
    let segments: Vec<Ray> = packets.concat();
    out.segments = segments.len();
    let prepared = vpl::prepare(scene, &vpls);
    let connect_all = || {
        eye.vertices.par_chunks(GATHER_RUN).map(|run| connect_run(scene, run, &vpls, &prepared, g_bound, ctx).primaries.len() as u64).sum()
    };
    // The five timings take turns, repeat by repeat, so a change of the machine's speed
    // (seen here: phases of seconds ~1.5× slower) hits them alike; each keeps its best.
    let mut best = [f64::INFINITY; 5];
    let (mut dial_hits, mut packet_hits) = (0, 0);
    for _ in 0..repeats.max(1) {
        let (seconds, rays) = timed(|| gather_all(scene, &eye.vertices, &vpls, g_bound, ctx, dial.shadow_roulette).1);
        (best[0], out.gather_rays) = (best[0].min(seconds), rays);
        let (seconds, hits) = timed(|| segments.par_iter().map(|r| scene.accel.occluded(r) as u64).sum());
        (best[1], dial_hits) = (best[1].min(seconds), hits);
        let (seconds, _) = timed(|| segments.par_iter().map(|r| raw.occluded(r) as u64).sum());
        best[2] = best[2].min(seconds);
        let (seconds, hits) = timed(|| {
            packets
                .par_iter()
                .map_init(PacketScratch::default, |scratch, p| scene.accel.occluded_packet(p, scratch).count_ones() as u64)
                .sum()
        });
        (best[3], packet_hits) = (best[3].min(seconds), hits);
        best[4] = best[4].min(timed(connect_all).0);
    }
    [out.gather_seconds, out.dial_occlusion_seconds, out.obvhs_occlusion_seconds, out.packet_occlusion_seconds, out.connect_seconds] = best;
    assert_eq!(dial_hits, packet_hits, "the packet and single-ray queries disagree");
    out.occluded_share = dial_hits as f64 / segments.len().max(1) as f64;
    out.disagreements = segments.par_iter().filter(|r| scene.accel.occluded(r) != raw.occluded(r)).count();
    Some(out)
}

/// The segments [`run`] times (for tests).
pub fn segments_of_pass(scene: &Scene, ctx: &PassContext, dial: &DialSettings) -> Vec<Ray> {
    let (eye, vpls) = setup(scene, ctx, dial);
    packets(scene, ctx, dial, &eye.vertices, &vpls).concat()
}

/// A pass's eye vertices and culled VPLs, as `dial` makes them.
fn setup(scene: &Scene, ctx: &PassContext, dial: &DialSettings) -> (eye_paths::EyePaths, vpl::Vpls) {
    let eye = eye_paths::trace(scene, ctx);
    let mut vpls = vpl::generate(scene, ctx, dial.vpl_paths);
    if dial.culling {
        let probes = culling_probes(&eye.vertices, ctx, dial.culling_probes);
        vpl::cull(scene, &mut vpls, &probes, dial.min_acceptance, ctx.seed, ctx.pass);
    }
    (eye, vpls)
}

/// Every visibility ray of the pass's connections: the rays gathering casts with the shadow
/// roulette off, in its order and in its packets.
fn packets(scene: &Scene, ctx: &PassContext, dial: &DialSettings, vertices: &[eye_paths::EyeVertex], vpls: &vpl::Vpls) -> Vec<Vec<Ray>> {
    let prepared = vpl::prepare(scene, vpls);
    let g_bound = vpl::geometry_bound(scene, dial.clamp_distance);
    vertices
        .par_chunks(GATHER_RUN)
        .flat_map_iter(|run| {
            let mut packets = Vec::new();
            connect_run(scene, run, vpls, &prepared, g_bound, ctx)
                .cast_packets(run, vpls, &prepared, 0.0, &mut Packet::default(), |p| packets.push(p.rays().to_vec()));
            packets
        })
        .collect()
}

fn timed(f: impl FnOnce() -> u64) -> (f64, u64) {
    let start = Instant::now();
    let value = f();
    (start.elapsed().as_secs_f64(), value)
}
