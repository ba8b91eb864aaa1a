//! Scene-building helpers shared by the integration tests.
#![allow(dead_code)]
use dial::{CameraDesc, Component, Layer, LayerKind, Material, SceneDesc};
use glam::{Mat4, Vec3};

pub fn lambert(name: &str, albedo: f32, emission: f32) -> Material {
    Material {
        name: name.into(),
        components: vec![Component { weight: 1.0, layers: vec![Layer { kind: LayerKind::Reflect, kappa: 0.0, color: Vec3::splat(albedo), ior: 1.5, weight: 1.0, fresnel: false }] }],
        emission: Vec3::splat(emission),
        dispersion: 0.0,
    }
}

/// An icosphere of `subdiv` subdivisions (20·4^subdiv triangles) of radius `r` at the origin.
pub fn icosphere(subdiv: u32, r: f32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        [-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0], [0.0, -1.0, t], [0.0, 1.0, t],
        [0.0, -1.0, -t], [0.0, 1.0, -t], [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::from(*p).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..subdiv {
        let mut next = Vec::new();
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v.iter().map(|p| (*p * r).to_array()).collect(), f)
}

/// A camera at `eye` looking at `target` with +Z up.
pub fn look_at(eye: Vec3, target: Vec3) -> CameraDesc {
    let fwd = (target - eye).normalize();
    let right = fwd.cross(Vec3::Z).try_normalize().unwrap_or(Vec3::X);
    let up = right.cross(fwd);
    CameraDesc { camera_to_world: Mat4::from_cols(right.extend(0.0), up.extend(0.0), (-fwd).extend(0.0), eye.extend(1.0)), ..CameraDesc::default() }
}

pub fn scene(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>, material_ids: Vec<u32>, materials: Vec<Material>, camera: CameraDesc) -> SceneDesc {
    SceneDesc { positions, triangles, normals: None, material_ids, materials, lights: Vec::new(), world: None, camera }
}
