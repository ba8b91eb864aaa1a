//! Projection maps, the paper's Section 5.3: per primary VPL, the directions in which a
//! caustic photon can meet specular geometry first.
//!
//! A map is 128 × 256 cells over the sphere of directions around the VPL: row i covers polar
//! angle θ ∈ [iπ/128, (i+1)π/128) from +Z, column j azimuth φ = atan2(y, x) ∈ [2πj/256,
//! 2π(j+1)/256) taken modulo 2π. Every triangle of `Scene::specular_prims` marks the cells of
//! the (θ, φ) bounding box of its projection, made conservative:
//! - θ: the extremes of the three vertices *and* of the edges, because a great-circle arc
//!   bulges towards a pole beyond its end points; a triangle around a pole reaches it;
//! - φ: the vertices' azimuths unwrapped edge by edge (each projected edge is shorter than π,
//!   so it runs the short way round and monotonically), which handles the wrap at φ = ±π; a
//!   triangle whose boundary winds around the Z axis contains a pole and gets every column;
//! - the box is widened by the angle under which the emission origin can differ from the VPL
//!   position (a point light's sphere radius, a surface VPL's spawn offset), plus a float
//!   slack; in φ the widening is divided by sin θ, and a box reaching a pole takes all columns;
//! - a triangle closer to the VPL than twice that origin radius (or touching it) makes the
//!   whole sphere admissible: the map is dropped and every photon is traced.
//!
//! Groups of triangles that look smaller than `CAP_CELLS` cells from the VPL are marked at once
//! as the cone around their bounding sphere (`SpecularClusters`, a sphere tree over the triangles'
//! Morton order), so a finely tessellated object costs a few hundred caps per VPL. The
//! per-photon lookup uses polynomial acos/atan2 whose error is a small part of the slack.
//!
//! A missed cell would bias the caustic (a photon that could have reached glass is never
//! traced); an extra cell only costs a ray, so every approximation errs on the generous side.
//! One-sided surface VPLs (area lights) skip triangles wholly behind their emitting side;
//! reflected VPLs (surface VPLs as indirect-caustic sources) keep both sides.
//! Directional primaries (sun, world) have no position: they get no map and trace every photon.
use super::vpl::PrimaryVpl;
use crate::accel::TriangleVerts;
use crate::emitter::EmissionPoint;
use crate::ray::spawn_offset;
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::PI;

pub const THETA_CELLS: usize = 128;
pub const PHI_CELLS: usize = 256;
const WORDS_PER_ROW: usize = PHI_CELLS / 64;
const D_THETA: f32 = PI / THETA_CELLS as f32;
const D_PHI: f32 = 2.0 * PI / PHI_CELLS as f32;
/// Angular slack for the rounding of normalisation, acos and atan2, radians: acos loses up
/// to ~5e-4 rad next to ±1 in f32, so this is four times that and still a twelfth of a cell.
const SLACK: f32 = 2e-3;
/// Largest angular radius, in cells, of a sphere-tree node marked as one cap instead of its
/// triangles. A cap marks more cells than the triangles inside it (extra photons traced, the
/// estimate unchanged) but costs one row sweep instead of a projection per triangle: from 1 to
/// 6 cells, maps of the glass and mirror rooms went from ~1.4 ms to ~0.2 ms each while the
/// photons traced rose from 14 % to 23 % of those emitted (docs/benchmarks.md, "Projection
/// maps and photons per pass").
const CAP_CELLS: f32 = 6.0;

/// A bitmap of the cells marked for one VPL (4 KiB).
#[derive(Clone)]
pub struct ProjectionMap {
    bits: Box<[u64; THETA_CELLS * WORDS_PER_ROW]>,
}

/// Which emission directions of a VPL are worth a ray.
#[derive(Clone)]
pub enum Coverage {
    /// Every direction: no position (directional VPL) or specular geometry all around it.
    Everything,
    /// No direction: no specular triangle can be reached (no map is allocated).
    Nothing,
    Cells(ProjectionMap),
}

/// The cell (row, column) of a direction (need not be unit length). Runs once per photon, so
/// it uses polynomial acos/atan2 whose errors (< 1e-4 rad, see the tests) are far inside the
/// SLACK every marked box carries.
#[inline]
pub fn cell_of(dir: Vec3) -> (usize, usize) {
    let theta = fast_acos(dir.z / dir.length());
    let row = ((theta / D_THETA) as usize).min(THETA_CELLS - 1);
    let col = ((fast_atan2(dir.y, dir.x) / D_PHI).floor() as i32).rem_euclid(PHI_CELLS as i32) as usize;
    (row, col)
}

/// acos to within 7e-5 rad (Abramowitz & Stegun 4.4.45).
#[inline]
fn fast_acos(x: f32) -> f32 {
    let a = x.abs().min(1.0);
    let r = (1.0 - a).sqrt() * (1.570_728_8 + a * (-0.212_114_4 + a * (0.074_261 - 0.018_729_3 * a)));
    if x < 0.0 {
        PI - r
    } else {
        r
    }
}

/// atan2 to within 2e-6 rad (a degree-11 odd minimax polynomial for atan on [0, 1]), in [-π, π].
#[inline]
fn fast_atan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    if hi == 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    let s = a * a;
    let mut r = a * (0.999_977_26 + s * (-0.332_623_47 + s * (0.193_543_46 + s * (-0.116_432_87 + s * (0.052_653_32 - 0.011_721_2 * s)))));
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

impl ProjectionMap {
    fn empty() -> ProjectionMap {
        ProjectionMap { bits: Box::new([0; THETA_CELLS * WORDS_PER_ROW]) }
    }

    #[inline]
    pub fn is_marked(&self, row: usize, col: usize) -> bool {
        self.bits[row * WORDS_PER_ROW + col / 64] >> (col % 64) & 1 == 1
    }

    /// Marks rows `rows` (inclusive) × columns `cols` (inclusive, may run past either end:
    /// taken modulo PHI_CELLS; `None`: every column).
    fn mark(&mut self, rows: (usize, usize), cols: Option<(i32, i32)>) {
        for row in rows.0..=rows.1 {
            let words = &mut self.bits[row * WORDS_PER_ROW..(row + 1) * WORDS_PER_ROW];
            match cols {
                None => words.fill(!0),
                Some((c0, c1)) => {
                    // At most one wrap: a run of fewer than PHI_CELLS columns from c0.
                    let first = c0.rem_euclid(PHI_CELLS as i32) as usize;
                    let count = ((c1 - c0 + 1).max(0) as usize).min(PHI_CELLS);
                    let to_end = count.min(PHI_CELLS - first);
                    mark_run(words, first, to_end);
                    mark_run(words, 0, count - to_end);
                }
            }
        }
    }

    pub fn marked_cells(&self) -> u32 {
        self.bits.iter().map(|w| w.count_ones()).sum()
    }

    /// Share of the sphere's solid angle that the marked cells cover.
    pub fn solid_angle_fraction(&self) -> f32 {
        let mut total = 0.0;
        for row in 0..THETA_CELLS {
            let n: u32 = self.bits[row * WORDS_PER_ROW..(row + 1) * WORDS_PER_ROW].iter().map(|w| w.count_ones()).sum();
            let band = (row as f32 * D_THETA).cos() - ((row + 1) as f32 * D_THETA).cos();
            total += n as f32 * D_PHI * band;
        }
        total / (4.0 * PI)
    }
}

/// Sets bits [first, first + count) of a row's words (first + count ≤ PHI_CELLS), a word at a time.
fn mark_run(words: &mut [u64], first: usize, count: usize) {
    let (mut c, end) = (first, first + count);
    while c < end {
        let bit = c % 64;
        let n = (64 - bit).min(end - c);
        let mask = if n == 64 { !0 } else { ((1u64 << n) - 1) << bit };
        words[c / 64] |= mask;
        c += n;
    }
}

impl Coverage {
    #[inline]
    pub fn admits(&self, dir: Vec3) -> bool {
        match self {
            Coverage::Everything => true,
            Coverage::Nothing => false,
            Coverage::Cells(map) => {
                let (row, col) = cell_of(dir);
                map.is_marked(row, col)
            }
        }
    }

    /// Share of the sphere of directions admitted.
    pub fn solid_angle_fraction(&self) -> f32 {
        match self {
            Coverage::Everything => 1.0,
            Coverage::Nothing => 0.0,
            Coverage::Cells(map) => map.solid_angle_fraction(),
        }
    }
}

/// What one triangle contributes to a map.
enum Footprint {
    /// Cannot be reached (behind a one-sided emitter).
    Unreachable,
    /// Too close to the VPL for a box to be trusted: admit every direction.
    Everything,
    /// Rows (inclusive) and columns (inclusive, unwrapped; `None`: all).
    Cells((usize, usize), Option<(i32, i32)>),
}

/// The specular triangles in a tree of bounding spheres over their Morton order (centroids):
/// a subtree that looks smaller than `CAP_CELLS` cells from the VPL is marked as its bounding cone in
/// one go, so a finely tessellated object costs a few hundred caps per VPL rather than one
/// projection per triangle.
pub struct SpecularClusters {
    prims: Vec<u32>,
    /// Pre-order: a node's first child follows it, `skip` is the node after its subtree.
    nodes: Vec<SphereNode>,
}

struct SphereNode {
    center: Vec3,
    radius: f32,
    start: u32,
    end: u32,
    skip: u32,
}

/// Triangles per leaf.
const LEAF: usize = 2;

impl SpecularClusters {
    pub fn new(scene: &Scene) -> SpecularClusters {
        let centroid = |prim: u32| {
            let t = scene.triangle(prim);
            (t.p0 + t.p1 + t.p2) / 3.0
        };
        let (lo, hi) = scene
            .specular_prims
            .iter()
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), &p| (lo.min(centroid(p)), hi.max(centroid(p))));
        let extent = (hi - lo).max(Vec3::splat(1e-30));
        let mut keyed: Vec<(u64, u32)> = scene
            .specular_prims
            .iter()
            .map(|&p| {
                let q = ((centroid(p) - lo) / extent * 1023.0).clamp(Vec3::ZERO, Vec3::splat(1023.0));
                (morton3(q.x as u32) | morton3(q.y as u32) << 1 | morton3(q.z as u32) << 2, p)
            })
            .collect();
        keyed.sort_unstable();
        let mut out = SpecularClusters { prims: keyed.into_iter().map(|(_, p)| p).collect(), nodes: Vec::new() };
        if !out.prims.is_empty() {
            out.subtree(scene, 0, out.prims.len());
        }
        out
    }

    /// Appends the subtree over prims[start..end] and returns its bounding sphere.
    fn subtree(&mut self, scene: &crate::scene::SceneShared, start: usize, end: usize) -> (Vec3, f32) {
        let index = self.nodes.len();
        self.nodes.push(SphereNode { center: Vec3::ZERO, radius: 0.0, start: start as u32, end: end as u32, skip: 0 });
        let (center, radius) = if end - start <= LEAF {
            let verts = || {
                self.prims[start..end].iter().flat_map(|&p| {
                    let t = scene.triangle(p);
                    [t.p0, t.p1, t.p2]
                })
            };
            let (lo, hi) = verts().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let center = (lo + hi) * 0.5;
            (center, verts().map(|v| (v - center).length()).fold(0.0, f32::max))
        } else {
            let mid = (start + end) / 2;
            let (a, b) = (self.subtree(scene, start, mid), self.subtree(scene, mid, end));
            enclose(a, b)
        };
        // Rounding of the radius must not shrink the sphere below its contents.
        let node = &mut self.nodes[index];
        (node.center, node.radius) = (center, radius * (1.0 + 1e-5) + 1e-7 * center.abs().max_element());
        let sphere = (node.center, node.radius);
        self.nodes[index].skip = self.nodes.len() as u32;
        sphere
    }
}

/// The smallest sphere holding two spheres.
fn enclose((ca, ra): (Vec3, f32), (cb, rb): (Vec3, f32)) -> (Vec3, f32) {
    let d = (cb - ca).length();
    if d + rb <= ra {
        return (ca, ra);
    }
    if d + ra <= rb {
        return (cb, rb);
    }
    let r = 0.5 * (d + ra + rb);
    (ca + (cb - ca) * ((r - ra) / d), r)
}

/// Spreads the low 10 bits of `x` to every third bit.
fn morton3(x: u32) -> u64 {
    let mut x = (x & 0x3ff) as u64;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    x = (x | x << 2) & 0x0924_9249;
    x
}

/// Builds the coverage of one primary VPL over the scene's specular triangles.
pub fn build(scene: &Scene, clusters: &SpecularClusters, vpl: &PrimaryVpl) -> Coverage {
    let (p, origin_radius, one_sided) = match *vpl {
        // Emission starts at p moved off the emitter by the spawn offset (vpl.rs).
        PrimaryVpl::Emitter(EmissionPoint::Surface { p, n, two_sided, .. }) => (p, 2.0 * spawn_offset(p), (!two_sided).then_some(n)),
        // Emission starts anywhere on the light's sphere.
        PrimaryVpl::Emitter(EmissionPoint::Point { p, radius, .. }) => (p, radius * 1.001 + spawn_offset(p), None),
        // A surface VPL re-emitting diffusely: rays leave from its point offset by sp.offset
        // along ±ng (Scene::spawn_ray). Both hemispheres are kept (its diffuse layers may
        // transmit), which is conservative for opaque ones.
        PrimaryVpl::Reflected { vpl, .. } => (vpl.sp.p, 2.0 * vpl.sp.offset, None),
        PrimaryVpl::Emitter(EmissionPoint::Directional { .. }) => return Coverage::Everything,
    };
    let mut map: Option<ProjectionMap> = None;
    let nodes = &clusters.nodes;
    let mut i = 0;
    while i < nodes.len() {
        let node = &nodes[i];
        let to_center = node.center - p;
        let d = to_center.length();
        if one_sided.is_some_and(|n| to_center.dot(n) + node.radius < 0.0) {
            i = node.skip as usize; // the whole subtree lies behind the emitting side
            continue;
        }
        // Seen under less than CAP_CELLS cells (and far enough for the origin slack): one cap.
        let reach = node.radius + origin_radius;
        if d > 2.0 * reach && reach / d < CAP_CELLS * D_THETA {
            let alpha = (reach / d).asin() + SLACK;
            let (rows, cols) = cap_cells(to_center / d, alpha);
            map.get_or_insert_with(ProjectionMap::empty).mark(rows, cols);
            i = node.skip as usize;
            continue;
        }
        if node.end - node.start > LEAF as u32 {
            i += 1;
            continue;
        }
        for &prim in &clusters.prims[node.start as usize..node.end as usize] {
            match footprint(&scene.triangle(prim), p, origin_radius, one_sided) {
                Footprint::Unreachable => {}
                Footprint::Everything => return Coverage::Everything,
                Footprint::Cells(rows, cols) => map.get_or_insert_with(ProjectionMap::empty).mark(rows, cols),
            }
        }
        i = node.skip as usize;
    }
    match map {
        None => Coverage::Nothing,
        // A full map (a VPL inside glass) only costs a lookup per photon.
        Some(map) if map.marked_cells() as usize == THETA_CELLS * PHI_CELLS => Coverage::Everything,
        Some(map) => Coverage::Cells(map),
    }
}

/// Cells of the cap of angular radius `alpha` around unit `w` (alpha includes any slack).
fn cap_cells(w: Vec3, alpha: f32) -> ((usize, usize), Option<(i32, i32)>) {
    let theta = w.z.clamp(-1.0, 1.0).acos();
    let (theta_lo, theta_hi) = (theta - alpha, theta + alpha);
    let rows = (row_of(theta_lo), row_of(theta_hi));
    if theta_lo <= 0.0 || theta_hi >= PI {
        return (rows, None);
    }
    // The widest azimuth of a cap not holding a pole: sin Δφ = sin α / sin θ.
    let beta = (alpha.sin() / theta.sin()).min(1.0).asin();
    let phi = w.y.atan2(w.x);
    (rows, columns(phi - beta, phi + beta))
}

fn row_of(theta: f32) -> usize {
    ((theta / D_THETA).floor().max(0.0) as usize).min(THETA_CELLS - 1)
}

/// Columns of azimuths [lo, hi] (unwrapped), `None` when they go all round.
fn columns(lo: f32, hi: f32) -> Option<(i32, i32)> {
    (hi - lo < 2.0 * PI - D_PHI).then(|| ((lo / D_PHI).floor() as i32, (hi / D_PHI).floor() as i32))
}

fn footprint(t: &TriangleVerts, p: Vec3, origin_radius: f32, one_sided: Option<Vec3>) -> Footprint {
    let v = [t.p0 - p, t.p1 - p, t.p2 - p];
    if let Some(n) = one_sided {
        // Rays leave into the hemisphere of n from p + n·offset: nothing with (x - p)·n < 0.
        if v.iter().all(|x| x.dot(n) < 0.0) {
            return Footprint::Unreachable;
        }
    }
    let scale = v[0].length().max(v[1].length()).max(v[2].length());
    let d_min = (closest_point_on_triangle(Vec3::ZERO, v[0], v[1], v[2])).length();
    // NaN (a degenerate triangle) is as good as touching.
    if d_min.is_nan() || d_min <= 2.0 * origin_radius + 1e-5 * scale {
        return Footprint::Everything;
    }
    // Angle under which a ray from anywhere within origin_radius of p can look past the
    // projection seen from p itself.
    let alpha = (origin_radius / d_min).min(1.0).asin() + SLACK;
    let u = v.map(|x| x / x.length());

    let mut z_max = u[0].z.max(u[1].z).max(u[2].z);
    let mut z_min = u[0].z.min(u[1].z).min(u[2].z);
    for k in 0..3 {
        let (a, b) = (u[k], u[(k + 1) % 3]);
        let n = a.cross(b);
        let len = n.length();
        if len < 1e-12 {
            continue;
        }
        let nn = n / len;
        // The highest point of the edge's great circle is Z projected onto its plane.
        let c = Vec3::Z - nn * nn.z;
        if c.length_squared() < 1e-12 {
            continue; // the great circle is the equator: the end points bound it
        }
        let c = c.normalize();
        let on_arc = |w: Vec3| a.cross(w).dot(n) >= 0.0 && w.cross(b).dot(n) >= 0.0;
        if on_arc(c) {
            z_max = z_max.max(c.z);
        }
        if on_arc(-c) {
            z_min = z_min.min(-c.z);
        }
    }
    // A triangle around a pole reaches it. Generous tolerance: an extra pole costs little.
    let edges = [u[0].cross(u[1]), u[1].cross(u[2]), u[2].cross(u[0])];
    let side = u[0].dot(edges[1]).signum();
    let around = |pole: Vec3| edges.iter().all(|e| side * e.dot(pole) >= -1e-6);
    if around(Vec3::Z) {
        z_max = 1.0;
    }
    if around(Vec3::NEG_Z) {
        z_min = -1.0;
    }
    let theta_lo = z_max.clamp(-1.0, 1.0).acos() - alpha;
    let theta_hi = z_min.clamp(-1.0, 1.0).acos() + alpha;
    let rows = (row_of(theta_lo), row_of(theta_hi));
    if theta_lo <= 0.0 || theta_hi >= PI {
        return Footprint::Cells(rows, None);
    }

    // Azimuths unwrapped along the edges; a boundary that does not close winds round a pole.
    let phi = u.map(|w| w.y.atan2(w.x));
    let wrap = |d: f32| {
        let d = d.rem_euclid(2.0 * PI);
        if d > PI {
            d - 2.0 * PI
        } else {
            d
        }
    };
    let p0 = phi[0];
    let p1 = p0 + wrap(phi[1] - phi[0]);
    let p2 = p1 + wrap(phi[2] - phi[1]);
    let back = p2 + wrap(phi[0] - phi[2]);
    if (back - p0).abs() > PI {
        return Footprint::Cells(rows, None);
    }
    let sin_min = theta_lo.sin().min(theta_hi.sin());
    let ratio = alpha.sin() / sin_min;
    if ratio.is_nan() || ratio >= 1.0 {
        return Footprint::Cells(rows, None);
    }
    let beta = ratio.asin() + SLACK / sin_min;
    Footprint::Cells(rows, columns(p0.min(p1).min(p2) - beta, p0.max(p1).max(p2) + beta))
}

/// Closest point to `q` on triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
fn closest_point_on_triangle(q: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, aq) = (b - a, c - a, q - a);
    let (d1, d2) = (ab.dot(aq), ac.dot(aq));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bq = q - b;
    let (d3, d4) = (ab.dot(bq), ac.dot(bq));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cq = q - c;
    let (d5, d6) = (ab.dot(cq), ac.dot(cq));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    let closest = a + ab * v + ac * w;
    // A degenerate triangle (zero area) gives NaN here; its vertices still bound the distance.
    if closest.is_finite() {
        closest
    } else {
        [a, b, c].into_iter().min_by(|x, y| x.length_squared().total_cmp(&y.length_squared())).unwrap_or(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caustic_map_marks_exactly_the_cells_of_a_run_of_columns() {
        // Word-at-a-time marking against one bit per cell, for runs that start and end inside
        // and on word edges, wrap past φ = 2π, start below 0 and cover every column.
        let runs = [(0, 0), (3, 70), (63, 64), (64, 127), (200, 300), (-5, 5), (-300, -250), (0, 255), (10, 265), (-1, 300)];
        for (rows, cols) in [((2, 4), None), ((0, 0), Some((1, 1)))].into_iter().chain(runs.iter().map(|&c| ((5, 6), Some(c)))) {
            let mut fast = ProjectionMap::empty();
            fast.mark(rows, cols);
            for row in 0..THETA_CELLS {
                for col in 0..PHI_CELLS {
                    let in_rows = (rows.0..=rows.1).contains(&row);
                    let in_cols = match cols {
                        None => true,
                        Some((c0, c1)) => (c0..=c1).any(|c| c.rem_euclid(PHI_CELLS as i32) as usize == col),
                    };
                    assert_eq!(fast.is_marked(row, col), in_rows && in_cols, "rows {rows:?} cols {cols:?} at ({row}, {col})");
                }
            }
        }
    }

    #[test]
    fn caustic_map_lookup_trig_is_within_the_slack() {
        let (mut acos_err, mut atan_err) = (0.0f64, 0.0f64);
        for i in 0..=200_000 {
            let x = -1.0 + 2.0 * i as f32 / 200_000.0;
            acos_err = acos_err.max((fast_acos(x) as f64 - (x as f64).acos()).abs());
            let a = 2.0 * PI * i as f32 / 200_000.0;
            let (y, x) = (a.sin() * 3.0, a.cos() * 3.0);
            atan_err = atan_err.max((fast_atan2(y, x) as f64 - (y as f64).atan2(x as f64)).abs());
        }
        assert!(acos_err < 1e-4 && atan_err < 1e-4, "acos {acos_err:e}, atan2 {atan_err:e}");
        assert!(acos_err < SLACK as f64 / 20.0 && atan_err < SLACK as f64 / 20.0);
    }
}
