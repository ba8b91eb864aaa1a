//! Test support, built for the core's unit tests and with the `testing` feature (the binding's
//! test build, the benchmark crate); never in a release wheel: hand-built scenes and eye
//! vertices, and fault injection (a panic inside a pass, as a bug would raise it).
use crate::camera::CameraDesc;
use crate::emitter::LightDesc;
use crate::integrator::ppgi::eye_paths::EyeVertex;
use crate::material::{Component, Layer, LayerFilter, LayerKind, Material};
use crate::ray::spawn_offset;
use crate::scene::{Scene, SceneDesc, SurfacePoint};
use crate::spectral::PathSpectrum;
use glam::{Mat4, Vec3};

pub fn layer(kind: LayerKind, kappa: f32, albedo: f32, fresnel: bool) -> Layer {
    Layer { kind, kappa, color: Vec3::splat(albedo), ior: 1.5, weight: 1.0, fresnel }
}

pub fn material(name: &str, layers: Vec<Layer>, emission: f32) -> Material {
    let components = if layers.is_empty() { Vec::new() } else { vec![Component { weight: 1.0, layers }] };
    Material {
        name: name.into(),
        components,
        emission: Vec3::splat(emission),
        dispersion: 0.0,
        specular_threshold: crate::material::SPECULAR_THRESHOLD,
        camera: Default::default(),
        transparency: 0.0,
        textures: None,
    }
}

pub fn lambert(albedo: f32) -> Material {
    material("diffuse", vec![layer(LayerKind::Reflect, 0.0, albedo, false)], 0.0)
}

/// Clear glass as the add-on converts it: Fresnel-weighted mirror over perfect refraction.
pub fn glass() -> Material {
    material("glass", vec![layer(LayerKind::Reflect, 1.0, 1.0, true), layer(LayerKind::Transmit, 1.0, 1.0, false)], 0.0)
}

pub fn mirror() -> Material {
    material("mirror", vec![layer(LayerKind::Reflect, 1.0, 1.0, false)], 0.0)
}

pub fn emitter(radiance: f32) -> Material {
    material("light", Vec::new(), radiance)
}

#[derive(Default)]
pub struct Builder {
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub normals: Vec<[[f32; 3]; 3]>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
    pub lights: Vec<LightDesc>,
}

impl Builder {
    pub fn material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        self.materials.len() as u32 - 1
    }

    /// Returns the triangle's index. Flat: zero corner normals fall back to the face's.
    pub fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, m: u32) -> u32 {
        let i = self.positions.len() as u32;
        self.positions.extend([a.to_array(), b.to_array(), c.to_array()]);
        self.triangles.push([i, i + 1, i + 2]);
        self.normals.push([[0.0; 3]; 3]);
        self.material_ids.push(m);
        self.triangles.len() as u32 - 1
    }

    pub fn quad(&mut self, center: Vec3, u: Vec3, v: Vec3, m: u32) -> [u32; 2] {
        let (a, b, c, d) = (center - u - v, center + u - v, center + u + v, center - u + v);
        [self.tri(a, b, c, m), self.tri(a, c, d, m)]
    }

    /// A quad of half-size `half` at `position` whose normal points at `target`.
    pub fn aimed_quad(&mut self, half: f32, position: Vec3, target: Vec3, m: u32) {
        let frame = crate::math::Frame::from_normal((target - position).normalize());
        self.quad(position, frame.s * half, frame.t * half, m);
    }

    /// An icosphere with smooth shading normals.
    pub fn icosphere(&mut self, center: Vec3, r: f32, subdiv: u32, m: u32) {
        let (v, f) = unit_icosphere(subdiv);
        for [a, b, c] in f {
            let [a, b, c] = [a as usize, b as usize, c as usize];
            self.tri(center + v[a] * r, center + v[b] * r, center + v[c] * r, m);
            *self.normals.last_mut().unwrap() = [v[a].to_array(), v[b].to_array(), v[c].to_array()];
        }
    }

    pub fn build(self, eye: Vec3, target: Vec3) -> Scene {
        let camera = CameraDesc { clip_start: 0.05, ..look_at(eye, target) };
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
            textures: Default::default(),
            environment: None,
            instanced_meshes: Vec::new(),
        };
        Scene::build(desc).expect("valid test scene")
    }
}

/// The corners and triangles of an icosphere of radius 1 at the origin after `subdiv`
/// subdivisions (20·4^subdiv triangles); a corner's position is also its normal.
pub fn unit_icosphere(subdiv: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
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
    let mut f: Vec<[u32; 3]> = vec![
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
            let mut m = |x: u32, y: u32| {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    v.push(((v[x as usize] + v[y as usize]) * 0.5).normalize());
                    v.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

/// A camera at `eye` looking at `target` with +Z up.
pub fn look_at(eye: Vec3, target: Vec3) -> CameraDesc {
    let fwd = (target - eye).normalize();
    let right = fwd.cross(Vec3::Z).try_normalize().unwrap_or(Vec3::X);
    let up = right.cross(fwd);
    CameraDesc {
        camera_to_world: Mat4::from_cols(right.extend(0.0), up.extend(0.0), (-fwd).extend(0.0), eye.extend(1.0)),
        ..CameraDesc::default()
    }
}

/// The caustic sample scene (blend_scenes/make_scenes.py): a glass sphere of radius 0.5
/// on a diffuse plane, a small emissive quad low to the side.
pub fn caustic_scene(subdiv: u32) -> Scene {
    let mut b = Builder::default();
    let ground = b.material(lambert(0.8));
    let glass = b.material(glass());
    let light = b.material(emitter(300.0));
    b.quad(Vec3::ZERO, Vec3::X * 5.0, Vec3::Y * 5.0, ground);
    b.icosphere(Vec3::new(0.0, 0.0, 0.5), 0.5, subdiv, glass);
    b.aimed_quad(0.15, Vec3::new(-3.0, 0.0, 2.5), Vec3::new(0.0, 0.0, 0.5), light);
    b.build(Vec3::new(1.2, -3.4, 1.6), Vec3::new(0.45, 0.0, 0.25))
}

/// A hand-made eye vertex seen from straight above on a floor triangle at z = 0.
pub fn floor_vertex(scene: &Scene, prim: u32, p: Vec3, radius: f32, pixel: u32) -> EyeVertex {
    let material = scene.material_of(prim);
    let diffuse_mass = scene.materials[material as usize].layer_mass(Vec3::Z, LayerFilter::Diffuse);
    let sp = SurfacePoint { p, ng: Vec3::Z, ns: Vec3::Z, prim, material, offset: spawn_offset(p), b1: 0.0, b2: 0.0 };
    EyeVertex {
        pixel,
        sp,
        wo: Vec3::Z,
        throughput: Vec3::ONE / diffuse_mass,
        radius,
        specular: false,
        spectrum: PathSpectrum::default(),
        footprint: Default::default(),
    }
}

/// Bins on a grid over the floor around the glass sphere's caustic.
pub fn floor_grid(scene: &Scene) -> Vec<EyeVertex> {
    let mut out = Vec::new();
    for j in 0..33 {
        for i in 0..46 {
            let p = Vec3::new(-0.25 + 0.05 * i as f32, -0.8 + 0.05 * j as f32, 0.0);
            out.push(floor_vertex(scene, 0, p, 0.025, out.len() as u32));
        }
    }
    out
}

/// The session's `panic_at_pass` hook: a panic inside a rayon job, as a bug in a pass would raise it.
pub fn inject_worker_panic(pass: u32) {
    use rayon::prelude::*;
    (0..1024u32).into_par_iter().for_each(|i| {
        if i == 1000 {
            let thread = std::thread::current().name().unwrap_or("unnamed").to_string();
            panic!("injected fault at pass {pass} in thread {thread}");
        }
    });
}
