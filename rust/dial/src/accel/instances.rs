//! Two-level BVH for instanced meshes: one BVH per mesh over its object-space triangles (the
//! bottom level), and one over the instances' world-space bounds (the top level). A ray that
//! reaches an instance is carried into the mesh's object space by the inverse of the instance
//! transform, direction unnormalised, so distances along it are the world ray's.
//!
//! Triangles are named by one scene-wide index: instance i's triangles are
//! `first_prim(i) .. first_prim(i) + the mesh's triangle count`, after the scene's own.
use super::{Accel, Hit, HitFilter, TriangleVerts};
use crate::ray::Ray;
use glam::{Affine3A, Mat3, Vec3, Vec3A};
use obvhs::{cwbvh::builder::build_cwbvh, cwbvh::CwBvh, BvhBuildParams};

/// One placement of a mesh: 56 bytes.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    /// Object to world, column-major: the images of the x, y and z axes, then the translation.
    pub to_world: [f32; 12],
    pub mesh: u32,
    /// Scene-wide index of the instance's first triangle.
    pub first_prim: u32,
}

impl Instance {
    pub fn affine(&self) -> Affine3A {
        Affine3A::from_cols_array(&self.to_world)
    }

    /// The linear part (axes), which carries tangents to world space.
    pub fn linear(&self) -> Mat3 {
        Mat3::from_cols_slice(&self.to_world[..9])
    }

    /// World to object space. The linear part is inverted at unit scale and scaled back, so
    /// that a determinant beyond f32's range (a scale past about 7e12) does not spoil it.
    #[inline]
    pub fn to_local(&self) -> Affine3A {
        let (unit_inverse, scale) = inverse_at_unit_scale(self.linear());
        let inverse = unit_inverse * (1.0 / scale);
        let translation = -(inverse * Vec3::from_slice(&self.to_world[9..]));
        Affine3A::from_mat3_translation(inverse, translation)
    }

    /// Whether rays can be carried into object space: a finite, non-singular inverse.
    pub fn invertible(&self) -> bool {
        let scale = inverse_at_unit_scale(self.linear()).1;
        (self.linear() * (1.0 / scale)).determinant() != 0.0 && self.to_local().to_cols_array().iter().all(|x| x.is_finite())
    }

    /// `ray` (up to `tmax`) in the mesh's object space, and the object-space length of its
    /// direction, which object-space distances are divided by to be the world ray's. The
    /// direction is made unit length: obvhs takes direction components below f32's epsilon
    /// for zero, which a small ray of a large instance would have.
    #[inline]
    fn local_ray(&self, ray: &Ray, tmax: f32) -> (Ray, f32) {
        let to_local = self.to_local();
        let dir = to_local.transform_vector3(ray.dir);
        let length = dir.length();
        let origin = to_local.transform_point3(ray.origin);
        (Ray { origin, dir: dir / length, tmin: ray.tmin * length, tmax: tmax * length }, length)
    }
}

/// The inverse of `linear` divided by its largest entry, and that entry: `inverse / scale`
/// is `linear`'s inverse, and the unit-scale one alone (up to a positive factor) is what
/// directions, such as normals through its transpose, need.
pub fn inverse_at_unit_scale(linear: Mat3) -> (Mat3, f32) {
    let scale = linear.abs().to_cols_array().into_iter().fold(0.0f32, f32::max);
    ((linear * (1.0 / scale)).inverse(), scale)
}

/// The instances and the meshes they place. Without instances every ray misses.
pub struct InstancedAccel {
    meshes: Vec<Accel>,
    instances: Vec<Instance>,
    top: Option<CwBvh>,
    build_seconds: f64,
}

/// A filter on object-space triangle indices that asks the scene's filter with the world ray
/// and the scene-wide index, so a cut-out decides the same as for the scene's own triangles.
struct Placed<'a, S> {
    stops: &'a S,
    world_ray: &'a Ray,
    first_prim: u32,
}

impl<S: HitFilter> HitFilter for Placed<'_, S> {
    const EVERY_HIT: bool = S::EVERY_HIT;
    #[inline(always)]
    fn stops(&self, _local: &Ray, prim: u32, b1: f32, b2: f32) -> bool {
        self.stops.stops(self.world_ray, self.first_prim + prim, b1, b2)
    }
}

impl InstancedAccel {
    pub fn empty() -> InstancedAccel {
        InstancedAccel { meshes: Vec::new(), instances: Vec::new(), top: None, build_seconds: 0.0 }
    }

    /// `meshes` in object space, none empty; each instance's `mesh` indexes them, its
    /// transform is invertible and its `first_prim`s increase in the order given.
    pub fn build(meshes: Vec<Vec<TriangleVerts>>, instances: Vec<Instance>) -> InstancedAccel {
        let start = std::time::Instant::now();
        let meshes: Vec<Accel> = meshes.into_iter().map(Accel::build).collect();
        let local_bounds: Vec<(Vec3, Vec3)> = meshes.iter().map(|m| m.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO))).collect();
        let aabbs: Vec<obvhs::aabb::Aabb> = instances
            .iter()
            .map(|inst| {
                let (lo, hi) = local_bounds[inst.mesh as usize];
                world_bounds(&inst.affine(), lo, hi)
            })
            .collect();
        let top = (!instances.is_empty()).then(|| build_cwbvh(&aabbs, BvhBuildParams::medium_build(), &mut std::time::Duration::default()));
        InstancedAccel { meshes, instances, top, build_seconds: start.elapsed().as_secs_f64() }
    }

    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The instance whose triangles include scene-wide index `prim` (at least the first's).
    pub fn instance_of(&self, prim: u32) -> usize {
        self.instances.partition_point(|i| i.first_prim <= prim).saturating_sub(1)
    }

    /// Triangle `local` of instance `instance`'s mesh, in world space.
    pub fn triangle(&self, instance: usize, local: u32) -> TriangleVerts {
        let m = self.instances[instance].affine();
        let t = self.meshes[self.instances[instance].mesh as usize].triangle(local);
        TriangleVerts { p0: m.transform_point3(t.p0), p1: m.transform_point3(t.p1), p2: m.transform_point3(t.p2) }
    }

    /// Wall time of the build (both levels), seconds.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held by the meshes' BVHs and triangles, and by the instances and their BVH.
    pub fn bytes(&self) -> (usize, usize) {
        let meshes = self.meshes.iter().map(|m| m.bytes().0 + m.bytes().1).sum();
        let top = self
            .top
            .as_ref()
            .map_or(0, |b| b.nodes.len() * std::mem::size_of_val(&b.nodes[0]) + b.primitive_indices.len() * std::mem::size_of::<u32>());
        (meshes, top + self.instances.len() * std::mem::size_of::<Instance>())
    }

    /// Closest hit within (tmin, tmax) where `stops` says the ray stops; `prim` scene-wide.
    pub fn intersect_filtered(&self, ray: &Ray, stops: &impl HitFilter) -> Option<Hit> {
        let top = self.top.as_ref()?;
        let mut best: Option<Hit> = None;
        let mut tmax = ray.tmax;
        let mut hit = obvhs::ray::RayHit::none();
        top.ray_traverse(Accel::bvh_ray(ray), &mut hit, |_r, slot| {
            let inst = &self.instances[top.primitive_indices[slot] as usize];
            let placed = Placed { stops, world_ray: ray, first_prim: inst.first_prim };
            let (local, length) = inst.local_ray(ray, tmax);
            match self.meshes[inst.mesh as usize].intersect_filtered(&local, placed) {
                // The world distance, no further than the bound the local ray had.
                Some(h) => {
                    let t = (h.t / length).min(tmax);
                    tmax = t;
                    best = Some(Hit { t, prim: inst.first_prim + h.prim, ..h });
                    t
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether something the ray stops at lies on it within (tmin, tmax).
    pub fn occluded_filtered(&self, ray: &Ray, stops: &impl HitFilter) -> bool {
        let Some(top) = self.top.as_ref() else { return false };
        let mut blocked = false;
        top.ray_traverse_miss(Accel::bvh_ray(ray), |_r, slot| {
            let inst = &self.instances[top.primitive_indices[slot] as usize];
            let placed = Placed { stops, world_ray: ray, first_prim: inst.first_prim };
            if self.meshes[inst.mesh as usize].occluded_filtered(&inst.local_ray(ray, ray.tmax).0, placed) {
                blocked = true;
                0.0
            } else {
                f32::INFINITY
            }
        });
        blocked
    }
}

/// The world-space box around an object-space box [lo, hi] under `m`, widened by a few units
/// in the last place of its magnitude: rays meet the mesh in object space, where the world
/// corners' rounding does not apply.
pub fn world_bounds(m: &Affine3A, lo: Vec3, hi: Vec3) -> obvhs::aabb::Aabb {
    let corner = |k: u32| {
        Vec3::new(if k & 1 == 0 { lo.x } else { hi.x }, if k & 2 == 0 { lo.y } else { hi.y }, if k & 4 == 0 { lo.z } else { hi.z })
    };
    let (mut wlo, mut whi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for k in 0..8 {
        let p = m.transform_point3(corner(k));
        (wlo, whi) = (wlo.min(p), whi.max(p));
    }
    let pad = Vec3::splat(wlo.abs().max(whi.abs()).max_element() * 4.0 * f32::EPSILON);
    obvhs::aabb::Aabb::new(Vec3A::from(wlo - pad), Vec3A::from(whi + pad))
}
