//! Caustic histograms, the paper's Section 5.3: the EDS(S|D)*L paths, i.e. light that reaches
//! a directly gathered diffuse eye vertex after at least one specular bounce. (Eye vertices at
//! the end of specular eye paths are bins too, which gives specular gathering its caustics.)
//!
//! Each pass: the bins are the pass's eye vertices, a sphere of the vertex's `radius` (the
//! ray-differential footprint of half a pixel) around its position. `photons` photons leave
//! the pass's primary VPLs: photon i picks a primary uniformly and samples its emission, with
//! flux Φ_vpl / photons (so the photons' mean flux is the primary set's power estimate). The
//! first hit must continue through a specular layer (`scatter_particle` with
//! `LayerFilter::Specular`; a diffuse layer or absorption chosen ends it: those paths belong
//! to the VPLs). After that, every hit on a material with a diffuse layer deposits into every
//! bin whose sphere contains the hit, and the photon goes on through specular layers only.
//! Russian roulette on the flux relative to the start from the second specular bounce on.
//! Estimator, for vertex v with radius r:
//!
//!   L_v = Σ_{photons k inside v's sphere} f_v(w_in,k) · Φ_k / (π r²)
//!
//! with f_v = `EyeVertex::diffuse_response` (eye throughput × diffuse-layer BSDF): the mean
//! irradiance over the bin's disc, biased only by the bin's size (half a pixel's footprint).
//! The paper deposits into the single closest containing bin instead, so that bins never
//! overlap; but each bin still divides by its whole disc, and measured on the caustic sample
//! scene at 256² (grazing floor, jittered pixels) that kept 0.494 of the caustic
//! (`bench/caustic_bench.sh bench_caustic_bin_overlap_share`, bench/RESULTS.md), so Dial
//! gives every containing bin the photon. `Bins::closest` remains for that measurement.
//! L S+ D E from the sources in `primaries`: the primary VPLs; a caller may add
//! `PrimaryVpl::Reflected` surface VPLs for indirect caustics (the paper's Section 8), which
//! this module treats like any other source.
//!
//! Settings (`CausticSettings`): `photons` per pass (100 000, the paper's), `projection_maps`
//! (on), `max_bounces` (12): photon hits per path as in `vpl::generate`, so a deposit after k
//! specular bounces is a path of k + 1 scattering events, Dial's total bounce count.
//!
//! Projection maps (`projection_map`): per primary VPL with a position, the directions in
//! which specular triangles can be met first; a photon sampled outside them is rejected
//! without a ray but still counts as emitted, which leaves the estimator unchanged: it could
//! only have hit diffuse geometry first and been discarded. Directional primaries (sun,
//! world) have no map and trace every photon.
//!
//! Determinism: photon i's random stream is keyed by i (Purpose::Photon); photons run in
//! fixed chunks of `CHUNK` on rayon and the chunks' deposits are added in chunk order, so a
//! pass is bit-identical whatever the thread count. Rejection draws no random number, so maps
//! on and off give bit-identical results too.
//!
//! Bins are searched with a hash grid of power-of-two radius classes (`BinSearch::HashGrid`);
//! a kd-tree (`BinSearch::KdTree`) is kept for comparison. Measured on the caustic scene at
//! 256² (bench/RESULTS.md): level with the kd-tree on two threads (≈ 3.3 ms build + queries
//! per pass), 35 % faster on one, and half the cost per query (≈ 140 vs 300 ns).
use super::eye_paths::EyeVertex;
use super::projection_map::{self, Coverage, SpecularClusters};
use super::vpl::{scatter_particle, PrimaryVpl};
use crate::material::LayerFilter;
use crate::math::rng::Purpose;
use crate::math::{max_component, Sampler};
use crate::scene::Scene;
use crate::spectral::{self, PathSpectrum};
use glam::{Vec3, Vec4, Vec4Swizzles};
use rayon::prelude::*;
use std::f32::consts::PI;
use std::time::Instant;

/// Photons per parallel work item; fixed so the merge order does not depend on threads.
pub const CHUNK: u32 = 4096;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CausticSettings {
    /// Photons emitted per pass (rejected ones included).
    pub photons: u32,
    pub projection_maps: bool,
    /// Photon hits per path (see the module doc).
    pub max_bounces: u32,
}

impl Default for CausticSettings {
    fn default() -> Self {
        CausticSettings { photons: 100_000, projection_maps: true, max_bounces: 12 }
    }
}

#[derive(Default, Clone, Debug)]
pub struct CausticStats {
    pub photons_emitted: u64,
    /// Photons whose first ray was shot (after projection-map rejection).
    pub photons_traced: u64,
    /// Deposits that landed in a bin.
    pub photons_deposited: u64,
    pub rays: u64,
    pub projection_map_seconds: f64,
    pub bins: u64,
}

/// Returns, per eye vertex (same order as `vertices`), the caustic radiance to add to its pixel.
pub fn gather(
    scene: &Scene,
    vertices: &[EyeVertex],
    primaries: &[PrimaryVpl],
    settings: &CausticSettings,
    seed: u64,
    pass: u64,
) -> (Vec<Vec3>, CausticStats) {
    gather_with(BinSearch::DEFAULT, scene, vertices, primaries, settings, seed, pass)
}

/// [`gather`] with a chosen bin search structure (the results are identical).
pub fn gather_with(
    search: BinSearch,
    scene: &Scene,
    vertices: &[EyeVertex],
    primaries: &[PrimaryVpl],
    settings: &CausticSettings,
    seed: u64,
    pass: u64,
) -> (Vec<Vec3>, CausticStats) {
    let mut out = vec![Vec3::ZERO; vertices.len()];
    let mut stats = CausticStats::default();
    // Without specular geometry no photon can survive its first hit; with fewer than two
    // hits per path none can deposit.
    if scene.specular_prims.is_empty() || vertices.is_empty() || primaries.is_empty() || settings.photons == 0 || settings.max_bounces < 2 {
        return (out, stats);
    }
    // Maps and bins are independent: built side by side (the bins' counting sort is serial).
    let ((coverage, map_seconds), bins) = rayon::join(
        || {
            let start = Instant::now();
            let maps = settings.projection_maps.then(|| {
                let clusters = SpecularClusters::new(scene);
                primaries.par_iter().map(|vpl| projection_map::build(scene, &clusters, vpl)).collect::<Vec<Coverage>>()
            });
            (maps, start.elapsed().as_secs_f64())
        },
        || Bins::build(search, &vertices.iter().map(|v| v.sp.p.extend(v.radius)).collect::<Vec<_>>()),
    );
    if coverage.is_some() {
        stats.projection_map_seconds = map_seconds;
    }
    let tracer = PhotonTracer { scene, primaries, coverage: coverage.as_deref(), settings, seed, pass };
    let chunks: Vec<(Vec<(u32, Vec3)>, PhotonCounts)> = (0..settings.photons.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut deposits = Vec::new();
            let mut counts = PhotonCounts::default();
            let mut deposited = 0;
            let mut containing = Vec::new();
            for i in c * CHUNK..((c + 1) * CHUNK).min(settings.photons) {
                tracer.trace(i, &mut counts, |p, w_in, flux| {
                    // Every bin that contains the photon gets it (see the module doc for why not
                    // only the closest one).
                    bins.containing(p, &mut containing);
                    deposited += !containing.is_empty() as u64;
                    for &b in &containing {
                        let v = &vertices[b as usize];
                        let value = v.diffuse_response(scene, w_in) * flux / (PI * v.radius * v.radius);
                        if value.max_element() > 0.0 {
                            deposits.push((b, value));
                        }
                    }
                });
            }
            counts.deposited = deposited;
            (deposits, counts)
        })
        .collect();
    for (deposits, counts) in chunks {
        for (b, value) in deposits {
            out[b as usize] += value;
        }
        stats.photons_traced += counts.traced;
        stats.photons_deposited += counts.deposited;
        stats.rays += counts.rays;
    }
    stats.photons_emitted = settings.photons as u64;
    stats.bins = vertices.len() as u64;
    (out, stats)
}

#[derive(Default, Clone, Copy, Debug)]
struct PhotonCounts {
    traced: u64,
    deposited: u64,
    rays: u64,
}

/// What every photon of a pass shares.
struct PhotonTracer<'a> {
    scene: &'a Scene,
    primaries: &'a [PrimaryVpl],
    coverage: Option<&'a [Coverage]>,
    settings: &'a CausticSettings,
    seed: u64,
    pass: u64,
}

impl PhotonTracer<'_> {
    /// Traces photon `i`, calling `deposit(point, w_in, flux)` at each diffuse hit after a
    /// specular bounce. Generic rather than `dyn`: it runs once per deposit.
    fn trace(&self, i: u32, counts: &mut PhotonCounts, mut deposit: impl FnMut(Vec3, Vec3, Vec3)) {
        let scene = self.scene;
        let mut s = Sampler::new(self.seed, self.pass, Purpose::Photon, i as u64);
        let n = self.primaries.len();
        let k = ((s.next_f32() * n as f32) as usize).min(n - 1);
        let Some((mut ray, flux)) = self.primaries[k].sample_emission(scene, &mut s) else { return };
        if let Some(maps) = self.coverage {
            if !maps[k].admits(ray.dir) {
                return;
            }
        }
        counts.traced += 1;
        let mut flux = flux / self.settings.photons as f32;
        let start = max_component(flux).max(1e-30);
        let mut spectrum = PathSpectrum::default();
        let max_bounces = self.settings.max_bounces;
        for depth in 1..=max_bounces {
            counts.rays += 1;
            let Some((_, sp)) = scene.intersect(&ray) else { break };
            let w_in = -ray.dir.normalize();
            let material = spectral::resolve(scene.material(&sp), &mut spectrum, &mut flux, s.next_f32());
            let sp = sp.facing(w_in, &material);
            // Depth > 1: the photon has come through at least one specular layer.
            if depth > 1 && material.has_diffuse_layer() {
                deposit(sp.p, w_in, flux);
            }
            if depth == max_bounces {
                break;
            }
            let Some((dir, weight, _)) = scatter_particle(&material, &sp, w_in, LayerFilter::Specular, s.next_f32(), s.next_2d()) else {
                break;
            };
            flux *= weight;
            if depth >= 2 {
                // Relative to the start, as vpl::generate: a clear glass path keeps 0.95.
                let survive = (max_component(flux) / start).min(0.95);
                if s.next_f32() >= survive {
                    break;
                }
                flux /= survive;
            }
            ray = scene.spawn_ray(&sp, dir);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bin search: the closest bin (by distance to its centre) whose sphere contains a point.
// Ties go to the lower index, so every structure returns the same bin.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinSearch {
    /// Hash grid with one level per power-of-two radius class: every bin in at most 8 cells,
    /// a query looks at one cell per level.
    HashGrid,
    /// Balanced kd-tree over the centres, each subtree knowing its largest radius.
    KdTree,
}

impl BinSearch {
    /// Chosen by the measurement in bench/RESULTS.md.
    pub const DEFAULT: BinSearch = BinSearch::HashGrid;
}

pub enum Bins {
    HashGrid(HashGrid),
    KdTree(KdTree),
}

impl Bins {
    /// Bins from (centre, radius); bins of radius ≤ 0 or non-finite catch nothing.
    pub fn build(search: BinSearch, bins: &[Vec4]) -> Bins {
        match search {
            BinSearch::HashGrid => Bins::HashGrid(HashGrid::build(bins)),
            BinSearch::KdTree => Bins::KdTree(KdTree::build(bins)),
        }
    }

    #[inline]
    pub fn closest(&self, q: Vec3) -> Option<u32> {
        match self {
            Bins::HashGrid(g) => g.closest(q),
            Bins::KdTree(t) => t.closest(q),
        }
    }

    /// Every bin whose sphere contains `q`, in ascending index order, each once.
    pub fn containing(&self, q: Vec3, out: &mut Vec<u32>) {
        out.clear();
        match self {
            Bins::HashGrid(g) => g.containing(q, out),
            Bins::KdTree(t) => t.walk(q, 0, t.nodes.len(), Vec3::ZERO, 0.0, out),
        }
        out.sort_unstable();
        out.dedup();
    }
}

fn usable(b: &Vec4) -> bool {
    b.is_finite() && b.w > 0.0
}

/// Best candidate so far: (squared distance, index).
#[derive(Clone, Copy)]
struct Best(f32, u32);

impl Best {
    const NONE: Best = Best(f32::INFINITY, u32::MAX);

    /// `bin` holds (centre, r²).
    #[inline]
    fn offer(&mut self, q: Vec3, bin: Vec4, index: u32) {
        let d2 = (q - bin.xyz()).length_squared();
        if d2 < bin.w && (d2 < self.0 || (d2 == self.0 && index < self.1)) {
            *self = Best(d2, index);
        }
    }

    fn get(self) -> Option<u32> {
        (self.1 != u32::MAX).then_some(self.1)
    }
}

/// Grid levels: level L has cells of 2^L times the smallest bin's diameter, and holds the bins
/// whose diameter fits a cell, so each bin overlaps at most 2 × 2 × 2 cells of its level.
pub struct HashGrid {
    /// (centre, r²) by bin index.
    bins: Vec<Vec4>,
    origin: Vec3,
    /// 1 / cell size per level, and the levels that hold bins.
    inv_cell: Vec<f32>,
    levels: Vec<u32>,
    mask: u64,
    /// Slot s holds entries[starts[s]..starts[s + 1]].
    starts: Vec<u32>,
    entries: Vec<u32>,
}

const MAX_LEVEL: u32 = 40;

#[inline]
fn grid_hash(level: u32, x: i32, y: i32, z: i32) -> u64 {
    let mut h = (x as u32 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u32 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (z as u32 as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ (level as u64).wrapping_mul(0x27D4_EB2F_1656_67C5);
    h ^= h >> 31;
    h
}

impl HashGrid {
    pub fn build(input: &[Vec4]) -> HashGrid {
        let bins: Vec<Vec4> =
            input.iter().map(|b| if usable(b) { b.xyz().extend(b.w * b.w) } else { Vec4::new(0.0, 0.0, 0.0, 0.0) }).collect();
        // Level 0's cells fit the 10th-percentile bin: smaller bins share it (still at most
        // 2 cells per axis), which spares queries the levels of a few tiny grazing bins.
        let mut radii: Vec<f32> = input.iter().filter(|b| usable(b)).map(|b| b.w).collect();
        let r_min = if radii.is_empty() {
            f32::INFINITY
        } else {
            let k = radii.len() / 10;
            *radii.select_nth_unstable_by(k, f32::total_cmp).1
        };
        let mut grid = HashGrid {
            bins,
            origin: Vec3::ZERO,
            inv_cell: Vec::new(),
            levels: Vec::new(),
            mask: 0,
            starts: vec![0, 0],
            entries: Vec::new(),
        };
        if !r_min.is_finite() {
            return grid;
        }
        grid.origin = input.iter().filter(|b| usable(b)).fold(Vec3::splat(f32::INFINITY), |lo, b| lo.min(b.xyz() - b.w));
        let cell0 = 2.0 * r_min;
        let sizes: Vec<f32> = (0..=MAX_LEVEL).map(|l| cell0 * (l as f32).exp2()).collect();
        grid.inv_cell = sizes.iter().map(|c| 1.0 / c).collect();
        // The smallest level whose cells are at least the bin's diameter.
        let level_of = |r: f32| {
            let mut l = ((2.0 * r / cell0).log2().ceil().max(0.0) as u32).min(MAX_LEVEL);
            while l > 0 && sizes[l as usize - 1] >= 2.0 * r {
                l -= 1;
            }
            while l < MAX_LEVEL && sizes[l as usize] < 2.0 * r {
                l += 1;
            }
            l
        };
        let levels: Vec<u32> = input.iter().map(|b| if usable(b) { level_of(b.w) } else { u32::MAX }).collect();
        // (hash, bin) for every cell a bin overlaps at its level (at most 2 per axis below
        // MAX_LEVEL), in fixed chunks so the order is the same on any thread count.
        let (origin, inv) = (grid.origin, &grid.inv_cell);
        let pairs: Vec<(u32, u32)> = input
            .par_chunks(4096)
            .enumerate()
            .flat_map_iter(|(c, chunk)| {
                let mut out = Vec::with_capacity(chunk.len() * 4);
                for (k, b) in chunk.iter().enumerate() {
                    let i = c * 4096 + k;
                    let l = levels[i];
                    if l == u32::MAX {
                        continue;
                    }
                    let inv_l = inv[l as usize];
                    let cell = |x: f32| (x * inv_l).floor() as i32;
                    let (lo, hi) = (b.xyz() - b.w - origin, b.xyz() + b.w - origin);
                    for x in cell(lo.x)..=cell(hi.x) {
                        for y in cell(lo.y)..=cell(hi.y) {
                            for z in cell(lo.z)..=cell(hi.z) {
                                out.push((grid_hash(l, x, y, z) as u32, i as u32));
                            }
                        }
                    }
                }
                out
            })
            .collect();
        let slots = pairs.len().next_power_of_two().max(16);
        let mask = slots as u64 - 1;
        // Counting sort of the pairs by slot.
        let mut starts = vec![0u32; slots + 1];
        for &(h, _) in &pairs {
            starts[(h as u64 & mask) as usize + 1] += 1;
        }
        for s in 0..slots {
            starts[s + 1] += starts[s];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0u32; pairs.len()];
        for &(h, i) in &pairs {
            let s = (h as u64 & mask) as usize;
            entries[fill[s] as usize] = i;
            fill[s] += 1;
        }
        let mut present: Vec<u32> = levels.iter().copied().filter(|&l| l != u32::MAX).collect();
        present.sort_unstable();
        present.dedup();
        grid.levels = present;
        grid.mask = mask;
        grid.starts = starts;
        grid.entries = entries;
        grid
    }

    #[inline]
    pub fn closest(&self, q: Vec3) -> Option<u32> {
        let mut best = Best::NONE;
        let rel = q - self.origin;
        for &l in &self.levels {
            let inv = self.inv_cell[l as usize];
            let c = |x: f32| (x * inv).floor() as i32;
            let s = (grid_hash(l, c(rel.x), c(rel.y), c(rel.z)) as u32 as u64 & self.mask) as usize;
            for &i in &self.entries[self.starts[s] as usize..self.starts[s + 1] as usize] {
                best.offer(q, self.bins[i as usize], i);
            }
        }
        best.get()
    }

    /// Bins containing `q` (a bin can sit in a hash slot twice: the caller dedups).
    fn containing(&self, q: Vec3, out: &mut Vec<u32>) {
        let rel = q - self.origin;
        for &l in &self.levels {
            let inv = self.inv_cell[l as usize];
            let c = |x: f32| (x * inv).floor() as i32;
            let s = (grid_hash(l, c(rel.x), c(rel.y), c(rel.z)) as u32 as u64 & self.mask) as usize;
            for &i in &self.entries[self.starts[s] as usize..self.starts[s + 1] as usize] {
                let b = self.bins[i as usize];
                if (q - b.xyz()).length_squared() < b.w {
                    out.push(i);
                }
            }
        }
    }
}

/// An implicit balanced kd-tree: node of range [lo, hi) sits at (lo + hi) / 2, split on the
/// axis of the range's largest extent; each node knows the largest radius below it, so a
/// subtree farther than that (or than the best so far) is skipped.
pub struct KdTree {
    nodes: Vec<KdNode>,
}

#[derive(Clone, Copy)]
struct KdNode {
    /// Centre and r².
    bin: Vec4,
    index: u32,
    axis: u32,
    /// Largest radius in the subtree rooted here, squared.
    subtree_r2: f32,
}

impl KdTree {
    pub fn build(input: &[Vec4]) -> KdTree {
        let mut nodes: Vec<KdNode> = input
            .iter()
            .enumerate()
            .filter(|(_, b)| usable(b))
            .map(|(i, b)| KdNode { bin: b.xyz().extend(b.w * b.w), index: i as u32, axis: 0, subtree_r2: 0.0 })
            .collect();
        build_subtree(&mut nodes);
        KdTree { nodes }
    }

    #[inline]
    pub fn closest(&self, q: Vec3) -> Option<u32> {
        let mut best = Best::NONE;
        self.walk(q, 0, self.nodes.len(), Vec3::ZERO, 0.0, &mut best);
        best.get()
    }

    /// Visits the nodes whose subtree may hold a bin containing `q` (and, for a closest-bin
    /// query, one nearer than the best so far). `offset`: per-axis distance from q to this
    /// subtree's cell, `cell_d2` its squared length.
    fn walk<V: KdVisitor>(&self, q: Vec3, lo: usize, hi: usize, mut offset: Vec3, cell_d2: f32, visitor: &mut V) {
        if lo >= hi {
            return;
        }
        let mid = (lo + hi) / 2;
        let node = &self.nodes[mid];
        // No bin here can contain q (>= r²), or (closest query) beat the best (> so that ties
        // still compete).
        if cell_d2 >= node.subtree_r2 || cell_d2 > visitor.bound() {
            return;
        }
        visitor.visit(q, node);
        let axis = node.axis as usize;
        let diff = q[axis] - node.bin[axis];
        let (near, far) = if diff < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.walk(q, near.0, near.1, offset, cell_d2, visitor);
        let far_d2 = cell_d2 - offset[axis] * offset[axis] + diff * diff;
        offset[axis] = diff;
        self.walk(q, far.0, far.1, offset, far_d2, visitor);
    }
}

/// What a kd-tree walk collects: the closest containing bin, or every containing bin.
trait KdVisitor {
    fn bound(&self) -> f32;
    fn visit(&mut self, q: Vec3, node: &KdNode);
}

impl KdVisitor for Best {
    fn bound(&self) -> f32 {
        self.0
    }

    fn visit(&mut self, q: Vec3, node: &KdNode) {
        self.offer(q, node.bin, node.index);
    }
}

impl KdVisitor for Vec<u32> {
    fn bound(&self) -> f32 {
        f32::INFINITY
    }

    fn visit(&mut self, q: Vec3, node: &KdNode) {
        if (q - node.bin.xyz()).length_squared() < node.bin.w {
            self.push(node.index);
        }
    }
}

/// Arranges `nodes` as the implicit tree and returns the subtree's largest r².
fn build_subtree(nodes: &mut [KdNode]) -> f32 {
    if nodes.is_empty() {
        return 0.0;
    }
    let (lo, hi) = nodes
        .iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), n| (lo.min(n.bin.xyz()), hi.max(n.bin.xyz())));
    let axis = (hi - lo).max_position();
    let mid = nodes.len() / 2;
    nodes.select_nth_unstable_by(mid, |a, b| a.bin[axis].total_cmp(&b.bin[axis]));
    let (left, rest) = nodes.split_at_mut(mid);
    let (node, right) = rest.split_first_mut().expect("mid < len");
    // Big subtrees in parallel: the tree's shape does not depend on the thread count.
    let (l, r) = if left.len() > 8192 {
        rayon::join(|| build_subtree(left), || build_subtree(right))
    } else {
        (build_subtree(left), build_subtree(right))
    };
    let r2 = l.max(r).max(node.bin.w);
    node.axis = axis as u32;
    node.subtree_r2 = r2;
    r2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraDesc;
    use crate::emitter::{LightDesc, LightShape};
    use crate::integrator::vpl;
    use crate::material::{Component, Layer, LayerKind, Material};
    use crate::math::sampling::uniform_sphere;
    use crate::scene::{spawn_offset, SceneDesc, SurfacePoint};
    use glam::Mat4;

    fn layer(kind: LayerKind, kappa: f32, albedo: f32, fresnel: bool) -> Layer {
        Layer { kind, kappa, color: Vec3::splat(albedo), ior: 1.5, weight: 1.0, fresnel }
    }

    fn material(name: &str, layers: Vec<Layer>, emission: f32) -> Material {
        let components = if layers.is_empty() { Vec::new() } else { vec![Component { weight: 1.0, layers }] };
        Material {
            name: name.into(),
            components,
            emission: Vec3::splat(emission),
            dispersion: 0.0,
            specular_threshold: crate::material::SPECULAR_THRESHOLD,
            camera: Default::default(),
        }
    }

    fn lambert(albedo: f32) -> Material {
        material("diffuse", vec![layer(LayerKind::Reflect, 0.0, albedo, false)], 0.0)
    }

    /// Clear glass as the add-on converts it: Fresnel-weighted mirror over perfect refraction.
    fn glass() -> Material {
        material("glass", vec![layer(LayerKind::Reflect, 1.0, 1.0, true), layer(LayerKind::Transmit, 1.0, 1.0, false)], 0.0)
    }

    fn mirror() -> Material {
        material("mirror", vec![layer(LayerKind::Reflect, 1.0, 1.0, false)], 0.0)
    }

    fn emitter(radiance: f32) -> Material {
        material("light", Vec::new(), radiance)
    }

    #[derive(Default)]
    struct Builder {
        positions: Vec<[f32; 3]>,
        triangles: Vec<[u32; 3]>,
        normals: Vec<[[f32; 3]; 3]>,
        material_ids: Vec<u32>,
        materials: Vec<Material>,
        lights: Vec<LightDesc>,
    }

    impl Builder {
        fn material(&mut self, m: Material) -> u32 {
            self.materials.push(m);
            self.materials.len() as u32 - 1
        }

        /// Returns the triangle's index. Flat: zero corner normals fall back to the face's.
        fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, m: u32) -> u32 {
            let i = self.positions.len() as u32;
            self.positions.extend([a.to_array(), b.to_array(), c.to_array()]);
            self.triangles.push([i, i + 1, i + 2]);
            self.normals.push([[0.0; 3]; 3]);
            self.material_ids.push(m);
            self.triangles.len() as u32 - 1
        }

        fn quad(&mut self, center: Vec3, u: Vec3, v: Vec3, m: u32) -> [u32; 2] {
            let (a, b, c, d) = (center - u - v, center + u - v, center + u + v, center - u + v);
            [self.tri(a, b, c, m), self.tri(a, c, d, m)]
        }

        /// A quad of half-size `half` at `position` whose normal points at `target`.
        fn aimed_quad(&mut self, half: f32, position: Vec3, target: Vec3, m: u32) {
            let frame = crate::math::Frame::from_normal((target - position).normalize());
            self.quad(position, frame.s * half, frame.t * half, m);
        }

        /// An icosphere with smooth shading normals.
        fn icosphere(&mut self, center: Vec3, r: f32, subdiv: u32, m: u32) {
            let t = (1.0 + 5f32.sqrt()) / 2.0;
            let mut v: Vec<Vec3> = [
                [-1.0, t, 0.0],
                [1.0, t, 0.0],
                [-1.0, -t, 0.0],
                [1.0, -t, 0.0],
                [0.0, -1.0, t],
                [0.0, 1.0, t],
                [0.0, -1.0, -t],
                [0.0, 1.0, -t],
                [t, 0.0, -1.0],
                [t, 0.0, 1.0],
                [-t, 0.0, -1.0],
                [-t, 0.0, 1.0],
            ]
            .iter()
            .map(|p| Vec3::from(*p).normalize())
            .collect();
            let mut f: Vec<[usize; 3]> = vec![
                [0, 11, 5],
                [0, 5, 1],
                [0, 1, 7],
                [0, 7, 10],
                [0, 10, 11],
                [1, 5, 9],
                [5, 11, 4],
                [11, 10, 2],
                [10, 7, 6],
                [7, 1, 8],
                [3, 9, 4],
                [3, 4, 2],
                [3, 2, 6],
                [3, 6, 8],
                [3, 8, 9],
                [4, 9, 5],
                [2, 4, 11],
                [6, 2, 10],
                [8, 6, 7],
                [9, 8, 1],
            ];
            for _ in 0..subdiv {
                let mut mid = std::collections::HashMap::new();
                let mut next = Vec::new();
                for [a, b, c] in f {
                    let mut m = |x: usize, y: usize| {
                        *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                            v.push(((v[x] + v[y]) * 0.5).normalize());
                            v.len() - 1
                        })
                    };
                    let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
                    next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
                }
                f = next;
            }
            for [a, b, c] in f {
                self.tri(center + v[a] * r, center + v[b] * r, center + v[c] * r, m);
                *self.normals.last_mut().unwrap() = [v[a].to_array(), v[b].to_array(), v[c].to_array()];
            }
        }

        fn build(self, eye: Vec3, target: Vec3) -> Scene {
            let fwd = (target - eye).normalize();
            let right = fwd.cross(Vec3::Z).try_normalize().unwrap_or(Vec3::X);
            let up = right.cross(fwd);
            let camera = CameraDesc {
                camera_to_world: Mat4::from_cols(right.extend(0.0), up.extend(0.0), (-fwd).extend(0.0), eye.extend(1.0)),
                clip_start: 0.05,
                ..CameraDesc::default()
            };
            let desc = SceneDesc {
                positions: self.positions,
                triangles: self.triangles,
                normals: Some(self.normals),
                material_ids: self.material_ids,
                materials: self.materials,
                lights: self.lights,
                world: None,
                camera,
                specular_threshold: crate::material::SPECULAR_THRESHOLD,
                transparent_background: false,
            };
            Scene::build(desc).expect("valid test scene")
        }
    }

    /// The caustic sample scene (blend_scenes/make_scenes.py): a glass sphere of radius 0.5
    /// on a diffuse plane, a small emissive quad low to the side.
    fn caustic_scene(subdiv: u32) -> Scene {
        let mut b = Builder::default();
        let ground = b.material(lambert(0.8));
        let glass = b.material(glass());
        let light = b.material(emitter(300.0));
        b.quad(Vec3::ZERO, Vec3::X * 5.0, Vec3::Y * 5.0, ground);
        b.icosphere(Vec3::new(0.0, 0.0, 0.5), 0.5, subdiv, glass);
        b.aimed_quad(0.15, Vec3::new(-3.0, 0.0, 2.5), Vec3::new(0.0, 0.0, 0.5), light);
        b.build(Vec3::new(1.2, -3.4, 1.6), Vec3::new(0.45, 0.0, 0.25))
    }

    fn primaries(scene: &Scene, seed: u64, pass: u64, n: u32) -> Vec<PrimaryVpl> {
        (0..n).filter_map(|i| PrimaryVpl::sample(scene, &mut Sampler::new(seed, pass, Purpose::LightPath, i as u64))).collect()
    }

    /// A hand-made eye vertex seen from straight above on a floor triangle at z = 0.
    fn floor_vertex(scene: &Scene, prim: u32, p: Vec3, radius: f32, pixel: u32) -> EyeVertex {
        let material = scene.material_ids[prim as usize];
        let diffuse_mass = scene.materials[material as usize].layer_mass(Vec3::Z, LayerFilter::Diffuse);
        let sp = SurfacePoint { p, ng: Vec3::Z, ns: Vec3::Z, prim, material, offset: spawn_offset(p) };
        EyeVertex {
            pixel,
            sp,
            wo: Vec3::Z,
            throughput: Vec3::ONE / diffuse_mass,
            radius,
            specular: false,
            spectrum: PathSpectrum::default(),
        }
    }

    /// Bins on a grid over the floor around the glass sphere's caustic.
    fn floor_grid(scene: &Scene) -> Vec<EyeVertex> {
        let mut out = Vec::new();
        for j in 0..33 {
            for i in 0..46 {
                let p = Vec3::new(-0.25 + 0.05 * i as f32, -0.8 + 0.05 * j as f32, 0.0);
                out.push(floor_vertex(scene, 0, p, 0.025, out.len() as u32));
            }
        }
        out
    }

    fn total(values: &[Vec3]) -> f64 {
        values.iter().map(|v| v.x as f64).sum()
    }

    fn mean_var(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        (mean, x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0))
    }

    #[test]
    fn caustic_no_specular_geometry_traces_no_photon() {
        let mut b = Builder::default();
        let ground = b.material(lambert(0.8));
        let light = b.material(emitter(50.0));
        b.quad(Vec3::ZERO, Vec3::X * 5.0, Vec3::Y * 5.0, ground);
        b.aimed_quad(0.3, Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, light);
        let scene = b.build(Vec3::new(0.0, -4.0, 2.0), Vec3::ZERO);
        assert!(scene.specular_prims.is_empty());
        let vertices = floor_grid(&scene);
        let vpls = primaries(&scene, 1, 0, 16);
        let (out, stats) = gather(&scene, &vertices, &vpls, &CausticSettings::default(), 1, 0);
        assert_eq!(out.len(), vertices.len());
        assert!(out.iter().all(|v| *v == Vec3::ZERO));
        assert_eq!((stats.photons_emitted, stats.photons_traced, stats.rays, stats.bins, stats.projection_map_seconds), (0, 0, 0, 0, 0.0));

        // No bins or no primaries: nothing traced either, even with glass in the scene.
        let glass_scene = caustic_scene(1);
        let vpls = primaries(&glass_scene, 1, 0, 16);
        let (out, stats) = gather(&glass_scene, &[], &vpls, &CausticSettings::default(), 1, 0);
        assert!(out.is_empty() && stats.rays == 0 && stats.photons_traced == 0);
        let vertices = floor_grid(&glass_scene);
        let (out, stats) = gather(&glass_scene, &vertices, &[], &CausticSettings::default(), 1, 0);
        assert!(out.iter().all(|v| *v == Vec3::ZERO) && stats.rays == 0);
    }

    #[test]
    fn caustic_projection_maps_do_not_change_the_estimate() {
        let scene = caustic_scene(2);
        let vertices = floor_grid(&scene);
        let on = CausticSettings { photons: 40_000, ..CausticSettings::default() };
        let off = CausticSettings { projection_maps: false, ..on };

        // Same seed: rejection draws no random number and only drops photons whose first hit
        // is diffuse, so the images are bit-identical.
        let vpls = primaries(&scene, 3, 0, 16);
        let (a, stats_on) = gather(&scene, &vertices, &vpls, &on, 3, 0);
        let (b, stats_off) = gather(&scene, &vertices, &vpls, &off, 3, 0);
        assert_eq!(a, b);
        assert!(total(&a) > 0.0, "the grid sees the caustic");
        assert_eq!(stats_on.photons_emitted, stats_off.photons_emitted);
        assert_eq!(stats_off.photons_traced, stats_off.photons_emitted);
        assert!(stats_on.photons_traced * 20 < stats_on.photons_emitted, "maps reject most photons: {stats_on:?}");
        assert_eq!(stats_on.photons_deposited, stats_off.photons_deposited);

        // Independent seeds (maps on: seed 10, off: seed 20), 8 passes each: the mean caustic
        // power over the grid agrees within 4 standard errors of the difference,
        // σ = sqrt(s²_on/8 + s²_off/8) from the passes' sample variances.
        let passes = 8;
        let run = |settings: &CausticSettings, seed: u64| -> Vec<f64> {
            (0..passes).map(|pass| total(&gather(&scene, &vertices, &primaries(&scene, seed, pass, 16), settings, seed, pass).0)).collect()
        };
        let (m_on, v_on) = mean_var(&run(&on, 10));
        let (m_off, v_off) = mean_var(&run(&off, 20));
        let sigma = (v_on / passes as f64 + v_off / passes as f64).sqrt();
        assert!((m_on - m_off).abs() < 4.0 * sigma, "maps on {m_on} vs off {m_off}, σ {sigma}");
        assert!(sigma < 0.1 * m_on, "the comparison is tight enough to mean something: σ {sigma}, mean {m_on}");
    }

    /// Every direction from the VPL whose first hit is specular must be admitted; so must
    /// every emission ray that `sample_emission` makes (origins off the VPL position).
    fn assert_conservative(scene: &Scene, vpl: &PrimaryVpl, directions: u32) -> Coverage {
        let coverage = projection_map::build(scene, &SpecularClusters::new(scene), vpl);
        let specular: std::collections::HashSet<u32> = scene.specular_prims.iter().copied().collect();
        let hits_specular = |ray: &crate::accel::Ray| scene.intersect(ray).is_some_and(|(_, sp)| specular.contains(&sp.prim));
        let mut s = Sampler::new(7, 0, Purpose::Photon, 99);
        let mut hits = 0;
        for _ in 0..directions {
            let d = uniform_sphere(s.next_2d());
            let ray = match *vpl {
                PrimaryVpl::Surface { p, n, two_sided, .. } => {
                    let side = if d.dot(n) >= 0.0 {
                        n
                    } else if two_sided {
                        -n
                    } else {
                        continue;
                    };
                    crate::accel::Ray::new(crate::scene::offset_origin(p, side, spawn_offset(p), d), d)
                }
                PrimaryVpl::Point { p, .. } => crate::accel::Ray::new(p, d),
                PrimaryVpl::Reflected { vpl, .. } => scene.spawn_ray(&vpl.sp, d),
                PrimaryVpl::Directional { .. } => unreachable!("directional VPLs have no map"),
            };
            if hits_specular(&ray) {
                hits += 1;
                assert!(coverage.admits(d), "direction {d:?} from {vpl:?} hits specular geometry but its cell is unmarked");
            }
            if let Some((ray, _)) = vpl.sample_emission(scene, &mut s) {
                if hits_specular(&ray) {
                    hits += 1;
                    assert!(coverage.admits(ray.dir), "emission ray {ray:?} from {vpl:?} hits specular geometry but its cell is unmarked");
                }
            }
        }
        assert!(hits > 0, "the test shot at the specular geometry: {vpl:?}");
        coverage
    }

    fn point(p: Vec3, radius: f32) -> PrimaryVpl {
        PrimaryVpl::Point { p, radius, soft: false, intensity: Vec3::ONE, spot: None, light: 0 }
    }

    #[test]
    fn caustic_projection_map_is_conservative() {
        // The glass sphere seen from the emitter, from close by, from inside, from a point
        // light whose sphere nearly touches it.
        let scene = caustic_scene(2);
        for vpl in primaries(&scene, 5, 0, 6) {
            let c = assert_conservative(&scene, &vpl, 200_000);
            assert!(c.solid_angle_fraction() < 0.02, "a tight map from the emitter: {}", c.solid_angle_fraction());
        }
        assert_conservative(&scene, &point(Vec3::new(0.05, 0.0, 1.1), 0.0), 100_000);
        assert_conservative(&scene, &point(Vec3::new(1.0, 0.3, 0.6), 0.05), 100_000);
        assert_conservative(&scene, &point(Vec3::new(0.0, -1.2, 0.5), 0.3), 100_000);
        assert!(matches!(assert_conservative(&scene, &point(Vec3::new(0.1, 0.2, 0.5), 0.0), 20_000), Coverage::Everything));
        assert!(matches!(assert_conservative(&scene, &point(Vec3::new(0.0, -1.2, 0.5), 0.4), 20_000), Coverage::Everything));

        // Single mirror triangles that a box of the projected vertices would miss parts of:
        // around either pole, across φ = ±π, an edge bulging towards the pole, a sliver
        // almost edge-on, a huge plane just under the VPL; and a one-sided emitter.
        let cases: [[Vec3; 3]; 7] = [
            [Vec3::new(1.0, 0.0, 1.0), Vec3::new(-0.5, 0.87, 1.0), Vec3::new(-0.5, -0.87, 1.0)],
            [Vec3::new(0.3, 0.1, -0.5), Vec3::new(-0.2, 0.3, -0.6), Vec3::new(-0.1, -0.4, -0.4)],
            [Vec3::new(-2.0, 0.5, 0.2), Vec3::new(-2.0, -0.5, 0.3), Vec3::new(-2.0, 0.0, -0.4)],
            [Vec3::new(1.0, 0.0, 0.5), Vec3::new(-0.98, 0.17, 0.5), Vec3::new(0.0, 1.2, 0.3)],
            [Vec3::new(1.0, -1.0, 1e-3), Vec3::new(1.0, 1.0, 1e-3), Vec3::new(3.0, 0.0, 2e-3)],
            [Vec3::new(-10.0, -10.0, -0.01), Vec3::new(10.0, -10.0, -0.01), Vec3::new(0.0, 10.0, -0.01)],
            [Vec3::new(0.0, -30.0, 5.0), Vec3::new(0.1, -30.0, 5.0), Vec3::new(0.0, -30.1, 5.2)],
        ];
        for tri in cases {
            let mut b = Builder::default();
            let m = b.material(mirror());
            let floor = b.material(lambert(0.5));
            b.tri(tri[0], tri[1], tri[2], m);
            b.quad(Vec3::new(0.0, 0.0, -50.0), Vec3::X * 100.0, Vec3::Y * 100.0, floor);
            let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
            let c = assert_conservative(&scene, &point(Vec3::ZERO, 0.0), 400_000);
            assert!(!matches!(c, Coverage::Everything), "{tri:?} has a real map");
        }
        // A one-sided emitter facing +Z: triangles wholly behind it cannot be reached.
        let mut b = Builder::default();
        let m = b.material(mirror());
        b.tri(Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 1.0, -1.0), Vec3::new(0.0, -1.0, 0.05), m);
        let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
        let area = PrimaryVpl::Surface { p: Vec3::ZERO, n: Vec3::Z, radiance: Vec3::ONE, area_over_pdf: 1.0, two_sided: false };
        assert_conservative(&scene, &area, 400_000);
        let mut b = Builder::default();
        let m = b.material(mirror());
        b.tri(Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 1.0, -1.0), Vec3::new(0.0, -1.0, -0.05), m);
        let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
        assert!(matches!(projection_map::build(&scene, &SpecularClusters::new(&scene), &area), Coverage::Nothing));
    }

    #[test]
    fn caustic_mirror_image_of_a_point_light() {
        // Floor z = 0 (albedo ρ), a perfect mirror facing down at z = h, a point light of
        // intensity I at z = z_l between them. The caustic on the floor is the light of the
        // mirror image at z = 2h - z_l: L = ρ/π · I · cos θ / d², d the distance to the image.
        let (rho, h, z_l, intensity) = (0.7f32, 2.0f32, 1.0f32, 10.0f32);
        let mut b = Builder::default();
        let floor = b.material(lambert(rho));
        let m = b.material(mirror());
        b.quad(Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, floor);
        b.quad(Vec3::new(0.0, 0.0, h), Vec3::Y * 5.0, Vec3::X * 5.0, m);
        b.lights.push(LightDesc {
            shape: LightShape::Point { radius: 0.0, soft_falloff: false },
            power: Vec3::splat(4.0 * PI * intensity),
            position: Vec3::new(0.0, 0.0, z_l),
            direction: Vec3::NEG_Z,
            axis_u: Vec3::X,
            axis_v: Vec3::Y,
        });
        let scene = b.build(Vec3::new(0.0, -6.0, 1.0), Vec3::ZERO);
        let radius = 0.4f32;
        let xs = [0.0f32, 0.9, 1.8, 2.7];
        let ys = [-0.9f32, 0.9];
        let mut vertices = Vec::new();
        for &x in &xs {
            for &y in &ys {
                vertices.push(floor_vertex(&scene, 0, Vec3::new(x, y, 0.0), radius, vertices.len() as u32));
            }
        }
        let settings = CausticSettings { photons: 250_000, ..CausticSettings::default() };
        let passes = 4;
        let mut sum = vec![0.0f64; vertices.len()];
        for pass in 0..passes {
            let vpls = primaries(&scene, 11, pass, 4);
            assert!(matches!(vpls[0], PrimaryVpl::Point { .. }));
            let (out, _) = gather(&scene, &vertices, &vpls, &settings, 11, pass);
            for (s, v) in sum.iter_mut().zip(&out) {
                *s += v.x as f64 / passes as f64;
            }
        }
        let image = Vec3::new(0.0, 0.0, 2.0 * h - z_l);
        let irradiance = |q: Vec3| {
            let d = image - q;
            intensity as f64 * (d.z / d.length()) as f64 / d.length_squared() as f64
        };
        // One deposit is worth ρ/π · (4π I / photons) / (π r²), so the counts give the noise.
        let per_deposit =
            (rho / PI) as f64 * (4.0 * PI * intensity) as f64 / settings.photons as f64 / (PI * radius * radius) as f64 / passes as f64;
        let (mut all_estimate, mut all_disc, mut all_var) = (0.0, 0.0, 0.0);
        for (v, &estimate) in vertices.iter().zip(&sum) {
            let centre = rho as f64 / std::f64::consts::PI * irradiance(v.sp.p);
            // The bin's mean over its disc (midpoint rule in polar coordinates): the bias.
            let n = 64;
            let mut disc = 0.0;
            for i in 0..n {
                for k in 0..n {
                    let r = radius * (i as f32 + 0.5) / n as f32;
                    let a = 2.0 * PI * (k as f32 + 0.5) / n as f32;
                    disc += irradiance(v.sp.p + Vec3::new(r * a.cos(), r * a.sin(), 0.0)) * r as f64;
                }
            }
            let disc = rho as f64 / std::f64::consts::PI * disc / (n as f64 * n as f64) * 2.0 / radius as f64;
            let count = estimate / per_deposit;
            let sigma = estimate / count.sqrt();
            let bias = (disc - centre).abs();
            assert!(count > 1000.0, "enough deposits: {count}");
            assert!(
                (estimate - centre).abs() < 4.0 * sigma + bias,
                "at {:?}: {estimate} vs closed form {centre} (disc mean {disc}, σ {sigma})",
                v.sp.p
            );
            assert!((estimate - disc).abs() < 4.0 * sigma, "at {:?}: {estimate} vs disc mean {disc} (σ {sigma})", v.sp.p);
            (all_estimate, all_disc, all_var) = (all_estimate + estimate, all_disc + disc, all_var + sigma * sigma);
        }
        // All bins together: about 20 000 deposits, so a 3% error in the estimator shows.
        assert!((all_estimate - all_disc).abs() < 4.0 * all_var.sqrt(), "sum {all_estimate} vs {all_disc} (σ {})", all_var.sqrt());
        assert!(4.0 * all_var.sqrt() < 0.03 * all_disc);
    }

    #[test]
    fn caustic_every_containing_bin_gets_the_photon() {
        // Overlapping bins: a point in the overlap is in both; the structures agree with brute force.
        let bins = [Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(1.2, 0.0, 0.0, 1.0), Vec4::new(5.0, 0.0, 0.0, 0.5)];
        let mut s = Sampler::new(4, 0, Purpose::Photon, 0);
        for search in [BinSearch::HashGrid, BinSearch::KdTree] {
            let b = Bins::build(search, &bins);
            let mut found = Vec::new();
            b.containing(Vec3::new(0.6, 0.0, 0.0), &mut found);
            assert_eq!(found, vec![0, 1], "{search:?}");
            for _ in 0..2000 {
                let q = Vec3::new(s.next_f32() * 7.0 - 1.0, s.next_f32() * 2.0 - 1.0, s.next_f32() * 2.0 - 1.0);
                b.containing(q, &mut found);
                let brute: Vec<u32> = (0..3u32).filter(|&i| (q - bins[i as usize].xyz()).length() < bins[i as usize].w).collect();
                assert_eq!(found, brute, "{search:?} at {q}");
            }
        }
    }

    #[test]
    fn caustic_single_closest_bin() {
        for search in [BinSearch::HashGrid, BinSearch::KdTree] {
            // Two overlapping bins: the overlap goes to the closer centre only.
            let bins = Bins::build(search, &[Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(1.2, 0.0, 0.0, 1.0)]);
            assert_eq!(bins.closest(Vec3::new(0.5, 0.0, 0.0)), Some(0), "{search:?}");
            assert_eq!(bins.closest(Vec3::new(0.7, 0.1, 0.0)), Some(1), "{search:?}");
            assert_eq!(bins.closest(Vec3::new(-0.9, 0.0, 0.0)), Some(0), "{search:?}");
            assert_eq!(bins.closest(Vec3::new(2.1, 0.0, 0.0)), Some(1), "{search:?}");
            assert_eq!(bins.closest(Vec3::new(3.0, 0.0, 0.0)), None, "{search:?}");
            // Nearer a small bin's centre but outside it: the big bin that contains it.
            let bins = Bins::build(search, &[Vec4::new(0.0, 0.0, 0.0, 5.0), Vec4::new(1.0, 0.0, 0.0, 0.1)]);
            assert_eq!(bins.closest(Vec3::new(1.15, 0.0, 0.0)), Some(0), "{search:?}");
            assert_eq!(bins.closest(Vec3::new(1.05, 0.0, 0.0)), Some(1), "{search:?}");
            // Unusable bins catch nothing.
            let bins = Bins::build(search, &[Vec4::new(0.0, 0.0, 0.0, 0.0), Vec4::new(0.0, 0.0, 0.0, f32::NAN)]);
            assert_eq!(bins.closest(Vec3::ZERO), None);
        }
        // Both structures agree with brute force on random bins of very different radii.
        let mut s = Sampler::new(1, 2, Purpose::Photon, 3);
        let input: Vec<Vec4> =
            (0..3000).map(|_| (s.next_2d().extend(s.next_f32()) * 4.0).extend(0.01 + 0.3 * s.next_f32().powi(4))).collect();
        let grid = Bins::build(BinSearch::HashGrid, &input);
        let tree = Bins::build(BinSearch::KdTree, &input);
        let mut found = 0;
        for _ in 0..20_000 {
            let q = s.next_2d().extend(s.next_f32()) * 4.0;
            let mut best = Best::NONE;
            for (i, b) in input.iter().enumerate() {
                best.offer(q, b.xyz().extend(b.w * b.w), i as u32);
            }
            assert_eq!(grid.closest(q), best.get());
            assert_eq!(tree.closest(q), best.get());
            found += best.get().is_some() as u32;
        }
        assert!(found > 1000);
    }

    #[test]
    fn caustic_pass_is_the_same_on_any_thread_count() {
        let scene = caustic_scene(1);
        let vertices = floor_grid(&scene);
        let vpls = primaries(&scene, 4, 2, 16);
        let settings = CausticSettings { photons: 3 * CHUNK + 17, ..CausticSettings::default() };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| gather(&scene, &vertices, &vpls, &settings, 4, 2))
        };
        let (a, sa) = run(1);
        let (b, sb) = run(3);
        assert_eq!(a, b);
        assert_eq!((sa.photons_traced, sa.photons_deposited, sa.rays), (sb.photons_traced, sb.photons_deposited, sb.rays));
        assert!(total(&a) > 0.0);
    }

    // -----------------------------------------------------------------------------------
    // Benchmarks (bench/caustic_bench.sh runs them; figures in bench/RESULTS.md).

    /// The caustic sample scene at 256²: a 5120-triangle smooth glass sphere, the pass's eye
    /// vertices and its 16 primary VPLs (the paper's defaults).
    fn bench_pass(scene: &Scene, pass: u64) -> (Vec<EyeVertex>, Vec<PrimaryVpl>) {
        let ctx = crate::integrator::PassContext { width: 256, height: 256, seed: 1, pass, max_bounces: 12, dial: Default::default() };
        let eye = crate::integrator::eye_paths::trace(scene, &ctx);
        (eye.vertices, vpl::generate(scene, 1, pass, 16, 12).primaries)
    }

    fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
        let mut best = f64::INFINITY;
        let mut out = None;
        for _ in 0..runs {
            let start = Instant::now();
            out = Some(f());
            best = best.min(start.elapsed().as_secs_f64());
        }
        (best, out.expect("runs > 0"))
    }

    #[test]
    #[ignore]
    fn bench_caustic_bin_search() {
        let scene = caustic_scene(4);
        let settings = CausticSettings::default();
        println!("| pass | bins | search | build ms | deposit queries | their ms | all-hits queries | their ms | ns/query | build + deposit queries ms |");
        println!("|---|---|---|---|---|---|---|---|---|---|");
        let mut sums = [[0.0f64; 3]; 2];
        let passes = 4;
        for pass in 0..passes {
            let (vertices, vpls) = bench_pass(&scene, pass);
            // The deposit candidates of a real pass: diffuse hits after a specular bounce.
            let clusters = SpecularClusters::new(&scene);
            let maps: Vec<Coverage> = vpls.iter().map(|v| projection_map::build(&scene, &clusters, v)).collect();
            let tracer = PhotonTracer { scene: &scene, primaries: &vpls, coverage: Some(&maps), settings: &settings, seed: 1, pass };
            let mut deposits = Vec::new();
            let mut counts = PhotonCounts::default();
            for i in 0..settings.photons {
                tracer.trace(i, &mut counts, |p, _, _| deposits.push(p));
            }
            // A query-heavy load on the same bins: the first hit of every photon.
            let all_hits: Vec<Vec3> = (0..settings.photons)
                .filter_map(|i| {
                    let mut s = Sampler::new(1, pass, Purpose::Photon, i as u64);
                    let k = ((s.next_f32() * vpls.len() as f32) as usize).min(vpls.len() - 1);
                    let (ray, _) = vpls[k].sample_emission(&scene, &mut s)?;
                    scene.intersect(&ray).map(|(_, sp)| sp.p)
                })
                .collect();
            let input: Vec<Vec4> = vertices.iter().map(|v| v.sp.p.extend(v.radius)).collect();
            let mut answers = Vec::new();
            for (k, search) in [BinSearch::HashGrid, BinSearch::KdTree].into_iter().enumerate() {
                let (build, bins) = best_of(9, || Bins::build(search, &input));
                let (query, found) = best_of(9, || deposits.iter().map(|&p| bins.closest(p)).collect::<Vec<_>>());
                let (query_all, found_all) = best_of(5, || all_hits.iter().map(|&p| bins.closest(p)).collect::<Vec<_>>());
                answers.push((found, found_all));
                sums[k][0] += build / passes as f64;
                sums[k][1] += query / passes as f64;
                sums[k][2] += query_all / passes as f64;
                println!(
                    "| {pass} | {} | {search:?} | {:.2} | {} | {:.3} | {} | {:.1} | {:.0} | {:.2} |",
                    input.len(),
                    build * 1e3,
                    deposits.len(),
                    query * 1e3,
                    all_hits.len(),
                    query_all * 1e3,
                    query_all * 1e9 / all_hits.len().max(1) as f64,
                    (build + query) * 1e3
                );
            }
            assert!(answers[0] == answers[1], "both structures find the same bins");
        }
        for (k, name) in ["HashGrid", "KdTree"].iter().enumerate() {
            println!(
                "mean {name}: build {:.2} ms, deposit queries {:.3} ms, build + deposit queries {:.2} ms, all-hits queries {:.1} ms",
                sums[k][0] * 1e3,
                sums[k][1] * 1e3,
                (sums[k][0] + sums[k][1]) * 1e3,
                sums[k][2] * 1e3
            );
        }
    }

    #[test]
    #[ignore]
    fn bench_caustic_projection_maps() {
        let scene = caustic_scene(4);
        let on = CausticSettings::default();
        let off = CausticSettings { projection_maps: false, ..on };
        println!("| pass | maps | emitted | traced | traced/emitted | rays | deposited | map ms | gather ms (best of 3) |");
        println!("|---|---|---|---|---|---|---|---|---|");
        let mut sums = [[0.0f64; 4]; 2];
        for pass in 0..8 {
            let (vertices, vpls) = bench_pass(&scene, pass);
            let mut images = Vec::new();
            for (k, settings) in [on, off].iter().enumerate() {
                let (seconds, (image, stats)) = best_of(3, || gather(&scene, &vertices, &vpls, settings, 1, pass));
                let share = stats.photons_traced as f64 / stats.photons_emitted as f64;
                println!(
                    "| {pass} | {} | {} | {} | {:.4} | {} | {} | {:.3} | {:.1} |",
                    if settings.projection_maps { "on" } else { "off" },
                    stats.photons_emitted,
                    stats.photons_traced,
                    share,
                    stats.rays,
                    stats.photons_deposited,
                    stats.projection_map_seconds * 1e3,
                    seconds * 1e3
                );
                sums[k][0] += share;
                sums[k][1] += stats.rays as f64;
                sums[k][2] += stats.projection_map_seconds;
                sums[k][3] += seconds;
                images.push(image);
            }
            assert_eq!(images[0], images[1], "maps leave the image unchanged");
        }
        for (k, name) in ["on", "off"].iter().enumerate() {
            println!(
                "mean maps {name}: traced/emitted {:.4}, rays {:.0}, map {:.3} ms, gather {:.1} ms",
                sums[k][0] / 8.0,
                sums[k][1] / 8.0,
                sums[k][2] * 125.0,
                sums[k][3] * 125.0
            );
        }
    }

    #[test]
    #[ignore]
    fn bench_caustic_map_build() {
        let scene = caustic_scene(4);
        let vpls = primaries(&scene, 1, 0, 16);
        let (t_clusters, clusters) = best_of(5, || SpecularClusters::new(&scene));
        let (t_maps, maps) = best_of(5, || vpls.iter().map(|v| projection_map::build(&scene, &clusters, v)).collect::<Vec<_>>());
        let fraction: f32 = maps.iter().map(|m| m.solid_angle_fraction()).sum::<f32>() / maps.len() as f32;
        println!("clusters {:.3} ms, 16 maps {:.3} ms (1 thread), mean solid-angle fraction {fraction:.4}", t_clusters * 1e3, t_maps * 1e3);
        let settings = CausticSettings::default();
        for coverage in [Some(&maps[..]), None] {
            let tracer = PhotonTracer { scene: &scene, primaries: &vpls, coverage, settings: &settings, seed: 1, pass: 0 };
            let (t, n) = best_of(3, || {
                let mut counts = PhotonCounts::default();
                let mut n = 0;
                for i in 0..settings.photons {
                    tracer.trace(i, &mut counts, |_, _, _| n += 1);
                }
                (n, counts.rays)
            });
            let (t_sample, _) = best_of(3, || {
                let mut acc = 0.0;
                for i in 0..settings.photons {
                    let mut s = Sampler::new(1, 0, Purpose::Photon, i as u64);
                    let k = ((s.next_f32() * vpls.len() as f32) as usize).min(vpls.len() - 1);
                    if let Some((ray, _)) = vpls[k].sample_emission(&scene, &mut s) {
                        acc += ray.dir.x;
                    }
                }
                acc
            });
            println!(
                "photon loop (1 thread, maps {}): {:.2} ms, deposits/rays {n:?}; sampling alone {:.2} ms",
                coverage.is_some(),
                t * 1e3,
                t_sample * 1e3
            );
        }
    }

    /// How much of each bin's disc the single-closest-bin rule leaves it (the rest goes to a
    /// closer overlapping bin): with E smooth, a bin's expected estimate is E times this.
    #[test]
    #[ignore]
    fn bench_caustic_bin_overlap_share() {
        let scene = caustic_scene(4);
        let (vertices, _) = bench_pass(&scene, 0);
        let input: Vec<Vec4> = vertices.iter().map(|v| v.sp.p.extend(v.radius)).collect();
        let bins = Bins::build(BinSearch::HashGrid, &input);
        let mut s = Sampler::new(9, 0, Purpose::Photon, 0);
        let (mut kept, mut total) = (0u64, 0u64);
        for (i, v) in vertices.iter().enumerate() {
            // Points on the bin's disc in the surface's tangent plane, uniform by area.
            let frame = crate::math::Frame::from_normal(v.sp.ng);
            for _ in 0..16 {
                let d = crate::math::sampling::concentric_disk(s.next_2d()) * v.radius * 0.999;
                let q = v.sp.p + frame.s * d.x + frame.t * d.y;
                total += 1;
                kept += (bins.closest(q) == Some(i as u32)) as u64;
            }
        }
        println!("bins {}: share of a bin's disc it keeps under the closest-bin rule {:.4}", vertices.len(), kept as f64 / total as f64);

        // The caustic itself over 8 passes: closest bin only, against every bin containing
        // the hit (whose expectation is the disc mean of the irradiance, without the loss).
        let settings = CausticSettings::default();
        let (mut closest, mut every) = (0.0f64, 0.0f64);
        for pass in 0..8 {
            let (vertices, vpls) = bench_pass(&scene, pass);
            let input: Vec<Vec4> = vertices.iter().map(|v| v.sp.p.extend(v.radius)).collect();
            let bins = Bins::build(BinSearch::HashGrid, &input);
            let mut containing = Vec::new();
            let clusters = SpecularClusters::new(&scene);
            let maps: Vec<Coverage> = vpls.iter().map(|v| projection_map::build(&scene, &clusters, v)).collect();
            let tracer = PhotonTracer { scene: &scene, primaries: &vpls, coverage: Some(&maps), settings: &settings, seed: 1, pass };
            let mut counts = PhotonCounts::default();
            for i in 0..settings.photons {
                tracer.trace(i, &mut counts, |p, w_in, flux| {
                    let value = |b: u32| {
                        let v = &vertices[b as usize];
                        v.diffuse_response(&scene, w_in).x as f64 * flux.x as f64 / (PI * v.radius * v.radius) as f64
                    };
                    if let Some(b) = bins.closest(p) {
                        closest += value(b);
                    }
                    bins.containing(p, &mut containing);
                    every += containing.iter().map(|&b| value(b)).sum::<f64>();
                });
            }
        }
        println!("caustic power over 8 passes: closest bin {closest:.4e}, every containing bin {every:.4e}, ratio {:.4}", closest / every);
    }
}
