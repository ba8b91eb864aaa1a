//! obvhs on its own: its BVH (the one Dial builds) with its own Möller–Trumbore triangle test
//! over the triangles in BVH order, the way obvhs' examples query it. The visibility
//! benchmark's yardstick for Dial's occlusion queries.
use dial::accel::Accel;
use dial::ray::Ray;
use obvhs::cwbvh::CwBvh;
use obvhs::triangle::Triangle;

pub struct RawObvhs<'a> {
    bvh: &'a CwBvh,
    tris: Vec<Triangle>,
}

impl RawObvhs<'_> {
    /// obvhs' query over `accel`'s BVH; None for an empty scene.
    pub fn new(accel: &Accel) -> Option<RawObvhs<'_>> {
        let (bvh, verts) = accel.bvh_parts()?;
        let tris = verts.iter().map(|t| Triangle { v0: t.p0.into(), v1: t.p1.into(), v2: t.p2.into() }).collect();
        Some(RawObvhs { bvh, tris })
    }

    pub fn occluded(&self, ray: &Ray) -> bool {
        !self.bvh.ray_traverse_miss(Accel::bvh_ray(ray), |r, id| self.tris[id].intersect(r))
    }
}
