//! Gathering (the evaluation of Section 5.1): every stored eye vertex takes the light of every
//! VPL of its set (`vpl_sets`; the pass's one set in the paper), primary and surface, with one
//! visibility ray each, in parallel and deterministic.
//!
//! Vertices are taken in runs of `GATHER_RUN` consecutive ones (neighbouring pixels of a
//! scanline, which need no sort) and each VPL is gathered by
//! the whole run before the next: a VPL's visibility rays from the run share an end and
//! nearly share a start, so they go through the BVH together as one packet
//! (`Accel::occluded_packet`), which fetches and decodes each node once for all of them and
//! finds a shared blocker once. Each vertex keeps its own random stream and order of sums, so
//! the result is the same as vertex by vertex.
//!
//! A run first works out all its connections (their value if nothing is in between), so each
//! vertex knows its unoccluded total before it spends rays on the shadow roulette
//! (`DialSettings::shadow_roulette`). Connections to surface VPLs are the bulk of the work;
//! where the eye vertex's and the VPL's diffuse BSDFs do not depend on direction (every
//! Lambertian material), they are computed across the run's vertices at once in arrays, a
//! loop the compiler vectorises, and otherwise one by one with `vpl::connect_surface`.
//! Connections to emitter samples, point and spot lights take the same arrays at vertices
//! with such BSDFs (`vpl::connect_primary` elsewhere, and for suns and the world).
// A run is a struct of arrays indexed by lane: loops over the lane index that read and write
// several arrays at once are the form that vectorises, so they stay indexed.
#![allow(clippy::needless_range_loop)]
use super::direct_mis;
use super::eye_paths::{EyeVertex, VertexShading};
use super::vpl::{self, Connection, PreparedVpl, PrimaryVpl, ShadowTarget, Vpls};
use crate::accel::{PacketScratch, PACKET};
use crate::emitter::point::Spot;
use crate::emitter::EmissionPoint;
use crate::integrator::PassContext;
use crate::material::{ggx, GlossyForm};
use crate::math::rng::Purpose;
use crate::math::Sampler;
use crate::ray::Ray;
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Eye vertices gathered together.
pub const GATHER_RUN: usize = 64;

/// The light of every VPL at every eye vertex (in vertex order) and the visibility rays cast.
pub fn gather_all(scene: &Scene, vertices: &[EyeVertex], vpls: &Vpls, g_bound: f32, ctx: &PassContext, roulette: f32) -> (Vec<Vec3>, u64) {
    let prepared = vpl::prepare(scene, vpls);
    let mut out = vec![Vec3::ZERO; vertices.len()];
    let rays = out
        .par_chunks_mut(GATHER_RUN)
        .zip(vertices.par_chunks(GATHER_RUN))
        .map(|(total, run)| gather_run(scene, run, vpls, &prepared, g_bound, ctx, roulette, total))
        .sum();
    (out, rays)
}

/// A run's connections before their visibility rays, each set VPL-major (`[j * run + i]` for
/// VPL j and vertex i), with each vertex's random stream where it stands after them.
pub struct RunConnections {
    /// To the primary VPLs (their shadow rays vary: a sphere light's is aimed at a random
    /// point of its disc).
    pub primaries: Vec<Option<Connection>>,
    /// The values of the connections to the surface VPLs, one block of the run's vertices
    /// (x, y, z apart, as the arrays compute them) per VPL, zero for none; their shadow rays
    /// are `surface_ray`'s.
    surface: Vec<Values>,
    samplers: Vec<Sampler>,
}

impl RunConnections {
    /// The value of vertex `i`'s connection to surface VPL `j`, zero for none.
    pub fn surface_value(&self, j: usize, i: usize) -> Vec3 {
        value_at(&self.surface[j], i)
    }

    /// Makes the run's visibility rays, one packet per VPL in the order gathering casts them,
    /// and hands each to `cast`, with what each ray brings its vertex if nothing is in the
    /// way: every connection's with `shadow_roulette` 0 (the visibility benchmark's segments),
    /// otherwise the survivors of the roulette, weighted.
    pub fn cast_packets(
        self,
        run: &[EyeVertex],
        vpls: &Vpls,
        prepared: &[PreparedVpl],
        shadow_roulette: f32,
        packet: &mut Packet,
        mut cast: impl FnMut(&Packet),
    ) {
        let n = run.len();
        let RunConnections { primaries, surface, mut samplers } = self;
        let mut threshold = vec![0.0f32; n];
        if shadow_roulette > 0.0 {
            for row in primaries.chunks_exact(n) {
                for (t, c) in threshold.iter_mut().zip(row) {
                    *t += c.map_or(0.0, |c| c.value.max_element());
                }
            }
            for values in &surface {
                for (i, t) in threshold.iter_mut().enumerate() {
                    *t += values[0][i].max(values[1][i]).max(values[2][i]);
                }
            }
            // The unoccluded total's share.
            threshold.iter_mut().for_each(|t| *t *= shadow_roulette);
        }

        for (row, primary) in primaries.chunks_exact(n).zip(&vpls.primaries) {
            // Point, spot, sun and world samples keep their rays: their connections are exact
            // (a sun's sixteen are equal), so roulette would only trade clean shadows for noise.
            // A sample of an emitter's area is one of many estimates of the same area integral.
            let exact = !matches!(primary, PrimaryVpl::Emitter(EmissionPoint::Surface { .. }));
            packet.len = 0;
            for (i, c) in row.iter().enumerate() {
                let Some(c) = c else { continue };
                let weight = if exact { Some(1.0) } else { roulette(c.value.max_element(), threshold[i], &mut samplers[i]) };
                let Some(weight) = weight else { continue };
                packet.push(c.shadow_ray(&run[i]), c.value * weight, i);
            }
            if packet.len > 0 {
                cast(packet);
            }
        }
        let starts: Vec<RayStart> = run.iter().map(RayStart::of).collect();
        for (values, vpl) in surface.iter().zip(prepared) {
            packet.len = 0;
            for i in 0..n {
                let value = value_at(values, i);
                if value == Vec3::ZERO {
                    continue;
                }
                let Some(weight) = roulette(value.max_element(), threshold[i], &mut samplers[i]) else { continue };
                packet.push(surface_ray(&starts[i], vpl), value * weight, i);
            }
            if packet.len > 0 {
                cast(packet);
            }
        }
    }
}

/// One VPL's visibility rays from a run (at most one per vertex), cast together, and what
/// each brings its vertex if nothing is in the way. Fixed arrays, written in place and reused
/// from VPL to VPL, so that no ray is assembled on the stack and copied (the copy stalls on
/// store-to-load forwarding; docs/benchmarks.md).
pub struct Packet {
    rays: [Ray; PACKET],
    values: [Vec3; PACKET],
    vertices: [u8; PACKET],
    len: usize,
}

const _: () = assert!(GATHER_RUN <= PACKET && GATHER_RUN <= 256, "a run's rays to one VPL must fit one packet, indexed by u8");

impl Default for Packet {
    fn default() -> Packet {
        let ray = Ray { origin: Vec3::ZERO, dir: Vec3::ZERO, tmin: 0.0, tmax: 0.0 };
        Packet { rays: [ray; PACKET], values: [Vec3::ZERO; PACKET], vertices: [0; PACKET], len: 0 }
    }
}

impl Packet {
    #[inline]
    fn push(&mut self, ray: Ray, value: Vec3, vertex: usize) {
        let k = self.len;
        // Field by field, so the ray is not assembled on the stack first (see `Packet`).
        let slot = &mut self.rays[k];
        (slot.origin, slot.dir, slot.tmin, slot.tmax) = (ray.origin, ray.dir, ray.tmin, ray.tmax);
        (self.values[k], self.vertices[k]) = (value, vertex as u8);
        self.len = k + 1;
    }

    pub fn rays(&self) -> &[Ray] {
        &self.rays[..self.len]
    }

    /// Each ray's value and the index in the run of its vertex.
    pub fn values(&self) -> impl Iterator<Item = (Vec3, usize)> + '_ {
        self.values[..self.len].iter().zip(&self.vertices[..self.len]).map(|(&v, &i)| (v, i as usize))
    }
}

pub fn connect_run(
    scene: &Scene,
    run: &[EyeVertex],
    vpls: &Vpls,
    prepared: &[PreparedVpl],
    g_bound: f32,
    ctx: &PassContext,
) -> RunConnections {
    let shadings: Vec<_> = run.iter().map(|v| v.shading(scene)).collect();
    let mut samplers: Vec<_> = run.iter().map(|v| gather_sampler(ctx, v)).collect();
    let per_primary = 1.0 / vpls.paths.max(1) as f32;
    let receivers = ConstantReceivers::new(&shadings);
    let mis = direct_mis::applies(scene);
    let mut values: Values = [[0.0; GATHER_RUN]; 3];
    let mut primaries = Vec::with_capacity(run.len() * vpls.primaries.len());
    for primary in &vpls.primaries {
        let start = primaries.len();
        // A connection one by one, for the vertices the arrays do not cover.
        let connect_one =
            |i: usize, u: Vec2| vpl::connect_primary(&shadings[i], primary, u).map(|c| Connection { value: c.value * per_primary, ..c });
        match *primary {
            PrimaryVpl::Emitter(EmissionPoint::Surface { p, n, radiance, area_over_pdf, two_sided, .. }) => {
                let light = radiance * (area_over_pdf * per_primary);
                receivers.constant_values(p, n, n, [light, if two_sided { light } else { Vec3::ZERO }], f32::INFINITY, &mut values);
                primaries.extend((0..run.len()).map(|i| connection_at(&values, i, || ShadowTarget::Point { p, n })));
                for &i in &receivers.general {
                    primaries[start + i] = connect_one(i, Vec2::ZERO);
                }
            }
            PrimaryVpl::Emitter(EmissionPoint::Point { p, radius, soft, intensity, spot, .. }) => {
                // Only a sphere light's disc needs the random point.
                let mut u = [Vec2::ZERO; GATHER_RUN];
                if radius > 0.0 {
                    u.iter_mut().zip(&mut samplers).for_each(|(u, s)| *u = s.next_2d());
                }
                let soft_radius2 = if soft { radius * radius } else { 0.0 };
                receivers.point_light_values(p, soft_radius2, spot, intensity, per_primary, &mut values);
                // A true point's rays all end at its centre.
                let targets = (radius > 0.0).then(|| receivers.disc_points(p, radius, &u));
                let target = |i| targets.as_ref().map_or(p, |t| value_at(t, i));
                primaries.extend((0..run.len()).map(|i| connection_at(&values, i, || ShadowTarget::Point { p: target(i), n: Vec3::ZERO })));
                for &i in &receivers.general {
                    primaries[start + i] = connect_one(i, u[i]);
                }
            }
            PrimaryVpl::Emitter(EmissionPoint::Directional { to_light, irradiance, .. }) => {
                receivers.directional_values(to_light, irradiance, per_primary, &mut values);
                primaries.extend((0..run.len()).map(|i| connection_at(&values, i, || ShadowTarget::Direction(to_light))));
                for &i in &receivers.general {
                    primaries[start + i] = connect_one(i, Vec2::ZERO);
                }
            }
            PrimaryVpl::Reflected { .. } => primaries.extend((0..run.len()).map(|i| connect_one(i, Vec2::ZERO))),
        }
        if mis {
            for (c, shading) in primaries[start..].iter_mut().zip(&shadings) {
                if let Some(c) = c {
                    c.value *= direct_mis::primary_weight(shading, primary, vpls.paths);
                }
            }
        }
    }
    let surface = prepared.iter().map(|vpl| receivers.connect(&shadings, vpl, g_bound)).collect();
    RunConnections { primaries, surface, samplers }
}

/// Where an eye vertex's visibility rays to surface VPLs start: its point pushed off its
/// surface along +ng and -ng (as `Scene::shadow_ray` pushes it), worked out once for all VPLs.
struct RayStart {
    p: Vec3,
    ng: Vec3,
    starts: [Vec3; 2],
}

impl RayStart {
    fn of(v: &EyeVertex) -> RayStart {
        let offset = v.sp.ng * v.sp.offset;
        RayStart { p: v.sp.p, ng: v.sp.ng, starts: [v.sp.p + offset, v.sp.p - offset] }
    }
}

/// The visibility ray from an eye vertex to a surface VPL, both ends pushed off their
/// surfaces on the side facing the other, t in (0, 1).
#[inline]
fn surface_ray(start: &RayStart, vpl: &PreparedVpl) -> Ray {
    let d = vpl.vpl.sp.p - start.p;
    let origin = start.starts[(d.dot(start.ng) < 0.0) as usize];
    Ray { origin, dir: vpl.shadow_end(d) - origin, tmin: 0.0, tmax: 1.0 }
}

/// Adds the light of every VPL to each vertex of the run (`total`); returns the rays cast.
// gather_all's inputs passed through to one private call: bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
fn gather_run(
    scene: &Scene,
    run: &[EyeVertex],
    vpls: &Vpls,
    prepared: &[PreparedVpl],
    g_bound: f32,
    ctx: &PassContext,
    roulette: f32,
    total: &mut [Vec3],
) -> u64 {
    let (mut packet, mut scratch, mut rays) = (Packet::default(), PacketScratch::default(), 0);
    connect_run(scene, run, vpls, prepared, g_bound, ctx).cast_packets(run, vpls, prepared, roulette, &mut packet, |packet| {
        let blocked = scene.packet_occluded(packet.rays(), &mut scratch);
        for (k, (value, i)) in packet.values().enumerate() {
            if blocked >> k & 1 == 0 {
                total[i] += value;
            }
        }
        rays += packet.len as u64;
    });
    rays
}

/// Russian roulette on a visibility ray: a connection worth less than `threshold` (a share
/// of the vertex's unoccluded total) casts its ray with probability value/threshold and is
/// weighted by the inverse. Unbiased; per pass it adds at most `shadow_roulette` × the
/// square of the vertex's total to its variance (Σ c²/p ≤ threshold · Σ c), and it saves the
/// rays of the many VPLs that light a vertex only faintly. Returns the weight, or None.
fn roulette(value: f32, threshold: f32, s: &mut Sampler) -> Option<f32> {
    if value >= threshold {
        return Some(1.0);
    }
    // u < value / threshold, without the division for the connections that lose.
    (s.next_f32() * threshold < value).then(|| threshold / value)
}

/// The random stream of a vertex's gathering (stream 1 of the per-vertex streams in dial.rs).
fn gather_sampler(ctx: &PassContext, v: &EyeVertex) -> Sampler {
    Sampler::new(ctx.seed, ctx.pass, Purpose::ShadowRoulette, v.pixel as u64)
}

/// A run's eye vertices as arrays (x, y, z apart), for connections to surface VPLs and light
/// samples with direction-free BSDFs, computed across the run at once. For a direction-free
/// BSDF at the vertex only the signs of the two shading cosines pick the responses, and a
/// connection is a few multiply-adds, a square root and selects; a vertex whose BSDF is one
/// GGX lobe over a Lambertian part (`GlossyForm`: paint, rough metal) is evaluated in
/// the same loop (`GlossyReceivers`).
struct ConstantReceivers {
    p: [[f32; GATHER_RUN]; 3],
    ns: [[f32; GATHER_RUN]; 3],
    ng: [[f32; GATHER_RUN]; 3],
    /// Throughput × BSDF for light from the shading normal's side (`above`) and from below.
    above: [[f32; GATHER_RUN]; 3],
    below: [[f32; GATHER_RUN]; 3],
    /// The run's glossy-form vertices, if it has any.
    glossy: Option<Box<GlossyReceivers>>,
    /// Vertices with any other direction-dependent BSDF (computed one by one by
    /// `vpl::connect_surface` and `vpl::connect_primary`).
    general: Vec<usize>,
}

/// The glossy-form vertices of a run ([`GlossyForm`]), zero elsewhere: f(wi) = glossy ×
/// `ggx::lobe_world` + lambertian for wi on wo's side.
struct GlossyReceivers {
    is: [bool; GATHER_RUN],
    /// Unit direction to the eye (world) and its cosine to the shading normal on its side.
    wo: [[f32; GATHER_RUN]; 3],
    cos_o: [f32; GATHER_RUN],
    /// ±1: which side of the shading normal wo is on.
    side: [f32; GATHER_RUN],
    /// The lobe's α² and wo's masking root (`ggx::masking_root`).
    alpha2: [f32; GATHER_RUN],
    a_o: [f32; GATHER_RUN],
    /// Throughput × the form's glossy and Lambertian weights.
    glossy: [[f32; GATHER_RUN]; 3],
    lambertian: [[f32; GATHER_RUN]; 3],
}

impl GlossyReceivers {
    fn new() -> Box<GlossyReceivers> {
        let (zero, zero3) = ([0.0; GATHER_RUN], [[0.0; GATHER_RUN]; 3]);
        Box::new(GlossyReceivers {
            is: [false; GATHER_RUN],
            wo: zero3,
            cos_o: zero,
            side: zero,
            alpha2: zero,
            a_o: zero,
            glossy: zero3,
            lambertian: zero3,
        })
    }

    fn set(&mut self, i: usize, shading: &VertexShading, form: GlossyForm) {
        let v = shading.vertex;
        let t = v.throughput;
        self.is[i] = true;
        let cos_o = v.wo.dot(v.sp.ns) * form.side;
        (self.cos_o[i], self.side[i], self.alpha2[i]) = (cos_o, form.side, form.alpha * form.alpha);
        self.a_o[i] = ggx::masking_root(cos_o.max(0.0), form.alpha);
        for a in 0..3 {
            (self.wo[a][i], self.glossy[a][i], self.lambertian[a][i]) = (v.wo[a], t[a] * form.glossy[a], t[a] * form.lambertian[a]);
        }
    }

    /// The lobe's value for vertex i (per unit glossy weight) for light from unit world
    /// direction `w` at cosine `cos_x` to the shading normal `ns`; 0 where it has none.
    #[inline(always)]
    fn lobe(&self, i: usize, w: [f32; 3], ns: [f32; 3], cos_x: f32) -> f32 {
        let wo = [self.wo[0][i], self.wo[1][i], self.wo[2][i]];
        let at = ggx::WorldLobe { side: self.side[i], cos_o: self.cos_o[i], a_o: self.a_o[i], a2: self.alpha2[i] };
        ggx::lobe_world(wo, w, ns, at, cos_x)
    }

    /// Replaces the glossy-form vertices' values in `out` by their BSDF × `lanes`' light.
    fn overwrite(&self, ns: &[[f32; GATHER_RUN]; 3], lanes: &Lanes, out: &mut Values) {
        let mut lobe = [0.0; GATHER_RUN];
        for (i, lobe) in lobe.iter_mut().enumerate() {
            *lobe = self.lobe(i, [lanes.w[0][i], lanes.w[1][i], lanes.w[2][i]], [ns[0][i], ns[1][i], ns[2][i]], lanes.cos_x[i]);
        }
        for i in 0..GATHER_RUN {
            let lit = if lanes.cos_x[i] * self.side[i] > 0.0 { 1.0 } else { 0.0 };
            for a in 0..3 {
                let f = self.glossy[a][i] * lobe[i] + self.lambertian[a][i] * lit;
                out[a][i] = if self.is[i] { f * lanes.light[a][i] } else { out[a][i] };
            }
        }
    }
}

impl ConstantReceivers {
    fn new(shadings: &[VertexShading]) -> ConstantReceivers {
        let zero = [[0.0; GATHER_RUN]; 3];
        let mut r = ConstantReceivers { p: zero, ns: zero, ng: zero, above: zero, below: zero, glossy: None, general: Vec::new() };
        for (i, shading) in shadings.iter().enumerate() {
            let sp = &shading.vertex.sp;
            for a in 0..3 {
                (r.p[a][i], r.ns[a][i], r.ng[a][i]) = (sp.p[a], sp.ns[a], sp.ng[a]);
            }
            match shading.constant_by_side() {
                Some([above, below]) => {
                    for a in 0..3 {
                        (r.above[a][i], r.below[a][i]) = (above[a], below[a]);
                    }
                }
                None => match shading.glossy_form() {
                    Some(form) => r.glossy.get_or_insert_with(GlossyReceivers::new).set(i, shading, form),
                    None => r.general.push(i),
                },
            }
        }
        r
    }

    /// Vertex i's throughput × direction-free BSDF for light at cosine `cos_x` to its shading
    /// normal (by side).
    #[inline(always)]
    fn by_side(&self, i: usize, cos_x: f32) -> [f32; 3] {
        let side = if cos_x > 0.0 { &self.above } else { &self.below };
        [side[0][i], side[1][i], side[2][i]]
    }

    /// The run's connection values to `vpl`, zero for none.
    fn connect(&self, shadings: &[VertexShading], vpl: &PreparedVpl, g_bound: f32) -> Values {
        let mut values: Values = [[0.0; GATHER_RUN]; 3];
        match vpl.constant_by_side() {
            Some(sides) => {
                let flux = vpl.vpl.flux;
                self.constant_values(vpl.vpl.sp.p, vpl.vpl.sp.ns, vpl.vpl.sp.ng, sides.map(|f| f * flux), g_bound, &mut values);
                for &i in &self.general {
                    set_value_at(&mut values, i, value_of(vpl::connect_surface(&shadings[i], vpl, g_bound)));
                }
            }
            None => {
                for (i, shading) in shadings.iter().enumerate() {
                    set_value_at(&mut values, i, value_of(vpl::connect_surface(shading, vpl, g_bound)));
                }
            }
        }
        values
    }

    /// The connections of every vertex to a point light source at `q` with normals `qns`,
    /// `qng`, whose light towards its shading normal's side and below is `sides` (a surface
    /// VPL: BSDF × flux; an emitter sample: radiance × area / pdf), geometry term bounded by
    /// `g_bound`: `vpl::connect_surface` and `vpl::connect_primary` for a whole run. Zero where
    /// there is no connection, and for the vertices in `general` (the caller's to fill).
    fn constant_values(&self, q: Vec3, qns: Vec3, qng: Vec3, sides: [Vec3; 2], g_bound: f32, out: &mut Values) {
        let light = [0, 1, 2].map(|a| [sides[0][a], sides[1][a]]);
        self.fill(out, |i| {
            let (dx, dy, dz) = (q.x - self.p[0][i], q.y - self.p[1][i], q.z - self.p[2][i]);
            let dist2 = dx * dx + dy * dy + dz * dz;
            let inv = 1.0 / dist2.sqrt();
            // Shading cosines at the vertex (towards the VPL) and at the VPL (towards the
            // vertex), and the geometric sides they must agree with.
            let cos_x = (dx * self.ns[0][i] + dy * self.ns[1][i] + dz * self.ns[2][i]) * inv;
            let side_x = dx * self.ng[0][i] + dy * self.ng[1][i] + dz * self.ng[2][i];
            let cos_y = -(dx * qns.x + dy * qns.y + dz * qns.z) * inv;
            let side_y = -(dx * qng.x + dy * qng.y + dz * qng.z);
            // `&`, not `&&`: no branches, so the loop vectorises.
            let ok =
                (dist2 > 0.0) & ((cos_x > 0.0) == (side_x > 0.0)) & (cos_x != 0.0) & ((cos_y > 0.0) == (side_y > 0.0)) & (cos_y != 0.0);
            // The light leaves with the geometric cosine at the source (`particle_walk`'s
            // module doc; an emitter's normals are one).
            let g = ((cos_x * side_y * inv).abs() / dist2).min(g_bound);
            let side = if cos_y > 0.0 { 0 } else { 1 };
            Lane {
                w: [dx * inv, dy * inv, dz * inv],
                cos_x,
                light: [light[0][side], light[1][side], light[2][side]],
                scales: [if ok { g } else { 0.0 }, 1.0],
            }
        });
    }

    /// The connections of every vertex to a point or spot light at `q` of `intensity` (over
    /// its pick probability), scaled by `per_primary`, its falloff distance² + `soft_radius2`:
    /// `vpl::connect_primary` for a whole run. Zero where there is no connection, and for
    /// the vertices in `general` (the caller's to fill).
    fn point_light_values(&self, q: Vec3, soft_radius2: f32, spot: Option<Spot>, intensity: Vec3, per_primary: f32, out: &mut Values) {
        // Without a spot the cone test always passes and the mask is 1.
        let spot = spot.unwrap_or(Spot { axis: Vec3::Z, cos_half_angle: -2.0, smooth: 0.0 });
        let (axis, cos_half_angle) = (spot.axis, spot.cos_half_angle);
        self.fill(out, |i| {
            let (dx, dy, dz) = (q.x - self.p[0][i], q.y - self.p[1][i], q.z - self.p[2][i]);
            let dist2 = dx * dx + dy * dy + dz * dz;
            // In `connect_primary`'s order of operations, so the values are the same to the
            // bit: the mask's smoothstep near the cone's edge would magnify any difference.
            let len = dist2.sqrt();
            let (wx, wy, wz) = (dx / len, dy / len, dz / len);
            let cos_x = wx * self.ns[0][i] + wy * self.ns[1][i] + wz * self.ns[2][i];
            let side_x = wx * self.ng[0][i] + wy * self.ng[1][i] + wz * self.ng[2][i];
            // `Spot::mask` of the direction from the light to the vertex.
            let cos_axis = -wx * axis.x + -wy * axis.y + -wz * axis.z;
            let mask = spot.edge(cos_axis);
            let ok = (dist2 > 0.0) & ((cos_x > 0.0) == (side_x > 0.0)) & (cos_x != 0.0) & (cos_axis > cos_half_angle);
            let g = mask * (cos_x.abs() / (dist2 + soft_radius2));
            Lane { w: [wx, wy, wz], cos_x, light: intensity.to_array(), scales: [if ok { g } else { 0.0 }, per_primary] }
        });
    }

    /// Where each vertex's shadow ray to a sphere light at `q` of `radius` ends: the disc
    /// point `u[i]` picks (`vpl::disc_point`, as `vpl::point_light_target`), for the whole run
    /// in a loop that vectorises.
    fn disc_points(&self, q: Vec3, radius: f32, u: &[Vec2; GATHER_RUN]) -> Values {
        let mut out: Values = [[0.0; GATHER_RUN]; 3];
        for i in 0..GATHER_RUN {
            let wi = (q - Vec3::new(self.p[0][i], self.p[1][i], self.p[2][i])).normalize();
            set_value_at(&mut out, i, vpl::disc_point(q, radius, wi, u[i]));
        }
        out
    }

    /// The connections of every vertex to a sun's or the world's sample: light from unit
    /// `to_light` of `irradiance` (over its pick probability), scaled by `per_primary`:
    /// `vpl::connect_primary` for a whole run. Zero where there is no connection, and for the
    /// vertices in `general` (the caller's to fill).
    fn directional_values(&self, w: Vec3, irradiance: Vec3, per_primary: f32, out: &mut Values) {
        self.fill(out, |i| {
            let cos_x = w.x * self.ns[0][i] + w.y * self.ns[1][i] + w.z * self.ns[2][i];
            let side_x = w.x * self.ng[0][i] + w.y * self.ng[1][i] + w.z * self.ng[2][i];
            let ok = ((cos_x > 0.0) == (side_x > 0.0)) & (cos_x != 0.0);
            // `connect_primary`'s order: f × irradiance × |cos|, then the path share.
            Lane { w: w.to_array(), cos_x, light: irradiance.to_array(), scales: [if ok { cos_x.abs() } else { 0.0 }, per_primary] }
        });
    }

    /// Every vertex's value, (f_x × light × scales[0]) × scales[1] with f_x its BSDF's response
    /// to `lane(i)`'s light: by side in one vectorised loop, then, for a run with glossy-form
    /// vertices, their lobes in loops of their own (kept apart, the lobe's loop vectorises too).
    #[inline(always)]
    fn fill(&self, out: &mut Values, lane: impl Fn(usize) -> Lane) {
        let Some(glossy) = self.glossy.as_deref() else {
            for i in 0..GATHER_RUN {
                let l = lane(i);
                let f_x = self.by_side(i, l.cos_x);
                for a in 0..3 {
                    out[a][i] = f_x[a] * l.light[a] * l.scales[0] * l.scales[1];
                }
            }
            return;
        };
        let mut lanes = Lanes { w: [[0.0; GATHER_RUN]; 3], cos_x: [0.0; GATHER_RUN], light: [[0.0; GATHER_RUN]; 3] };
        for i in 0..GATHER_RUN {
            let l = lane(i);
            let f_x = self.by_side(i, l.cos_x);
            lanes.cos_x[i] = l.cos_x;
            for a in 0..3 {
                out[a][i] = f_x[a] * l.light[a] * l.scales[0] * l.scales[1];
                (lanes.w[a][i], lanes.light[a][i]) = (l.w[a], l.light[a] * l.scales[0] * l.scales[1]);
            }
        }
        glossy.overwrite(&self.ns, &lanes, out);
    }
}

/// What `ConstantReceivers::fill` needs of one vertex's connection besides its BSDF: the unit
/// direction to the light (world), its cosine to the shading normal, and the light it brings,
/// (light × scales[0]) × scales[1] (zero where there is no connection).
struct Lane {
    w: [f32; 3],
    cos_x: f32,
    light: [f32; 3],
    scales: [f32; 2],
}

/// A run's `Lane`s as arrays, their light's scales applied.
struct Lanes {
    w: [[f32; GATHER_RUN]; 3],
    cos_x: [f32; GATHER_RUN],
    light: [[f32; GATHER_RUN]; 3],
}

/// Connection values of a run, x, y and z apart.
type Values = [[f32; GATHER_RUN]; 3];

/// Vertex `i`'s value in a run's arrays.
#[inline]
fn value_at(values: &Values, i: usize) -> Vec3 {
    Vec3::new(values[0][i], values[1][i], values[2][i])
}

#[inline]
fn set_value_at(values: &mut Values, i: usize, value: Vec3) {
    (values[0][i], values[1][i], values[2][i]) = (value.x, value.y, value.z);
}

/// Vertex `i`'s connection from the arrays, None where its value is zero.
#[inline]
fn connection_at(values: &Values, i: usize, target: impl FnOnce() -> ShadowTarget) -> Option<Connection> {
    let value = value_at(values, i);
    (value != Vec3::ZERO).then(|| Connection { value, target: target() })
}

fn value_of(c: Option<Connection>) -> Vec3 {
    c.map_or(Vec3::ZERO, |c| c.value)
}
